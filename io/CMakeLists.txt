# io: the outside world — command-line commands, CSV, HDF5, TOML config, progress, curves.
add_library(curio_io STATIC commands.cpp csv.cpp config.cpp hdf5.cpp curves.cpp progress.cpp
  agent_file.cpp train_config.cpp train_command.cpp checksum.cpp checkpoint.cpp replay_file.cpp info_command.cpp atomic_file.cpp run_lock.cpp study.cpp study_command.cpp study_mpi.cpp)
add_library(curio::io ALIAS curio_io)
target_link_libraries(curio_io PUBLIC curio::algorithms curio::envs curio::engine)
curio_target_defaults(curio_io)

# HDF5 (C API) and toml++ are private to io/: no other module sees hdf5.h or toml++ headers.
# FindHDF5's C component test-compiles a C file, so the C language is enabled here (no C sources).
enable_language(C)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(tomlplusplus REQUIRED)
target_link_libraries(curio_io PRIVATE hdf5::hdf5 tomlplusplus::tomlplusplus)
# SHA-256 of checkpoints (io/checksum.cpp) from OpenSSL's libcrypto (Debian's libssl-dev)
find_package(OpenSSL REQUIRED COMPONENTS Crypto)
target_link_libraries(curio_io PRIVATE OpenSSL::Crypto TBB::tbb)
target_compile_definitions(curio_io PRIVATE CURIO_VERSION="${PROJECT_VERSION}" CURIO_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# MPI (Open MPI from Debian: libopenmpi-dev, openmpi-bin) for `mpirun -np K curio study`: optional,
# on when found (CURIO_WITH_MPI=AUTO), required with ON, skipped with OFF
set(CURIO_WITH_MPI AUTO CACHE STRING "build curio study's MPI scale-out: AUTO, ON or OFF")
if(NOT CURIO_WITH_MPI STREQUAL "OFF")
  if(CURIO_WITH_MPI STREQUAL "ON")
    find_package(MPI REQUIRED COMPONENTS C)
  else()
    find_package(MPI COMPONENTS C)
  endif()
  if(MPI_C_FOUND)
    target_link_libraries(curio_io PRIVATE MPI::MPI_C)
    target_compile_definitions(curio_io PRIVATE CURIO_HAVE_MPI)
    set(CURIO_MPIEXEC "${MPIEXEC_EXECUTABLE}" PARENT_SCOPE)
    message(STATUS "curio: MPI scale-out of studies on (${MPIEXEC_EXECUTABLE})")
  else()
    message(STATUS "curio: MPI not found; studies run on one machine (install libopenmpi-dev openmpi-bin)")
  endif()
endif()
