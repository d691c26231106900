# io: the outside world, by job —
#   files/   the file formats (HDF5 wrappers, checkpoints, policy files, curves, replay snapshots,
#            progress.csv, CSV, seals and atomic publishing, run-directory locks)
#   config/  TOML configuration: the run's schema (train_config) and the parser
#   study/   the study runner: study files, run bookkeeping, archives, the report, MPI transport
#   cli/     main() and one file per command: the only code that includes bench/ (target curio_cli)
add_library(curio_io STATIC
  files/agent_file.cpp files/atomic_file.cpp files/checkpoint.cpp files/checkpoint_parts.cpp files/checkpoint_state.cpp files/checksum.cpp files/csv.cpp
  files/curves.cpp files/hdf5.cpp files/hdf5_objects.cpp files/hdf5_dataset.cpp files/child_read.cpp files/progress.cpp files/replay_file.cpp files/run_lock.cpp
  config/config.cpp config/config_text.cpp config/train_config.cpp
  study/study.cpp study/report.cpp study/mpi.cpp)
add_library(curio::io ALIAS curio_io)
target_link_libraries(curio_io PUBLIC curio::algorithms curio::envs curio::engine)
curio_target_defaults(curio_io)
curio_check_includes(curio_io ${CMAKE_CURRENT_SOURCE_DIR} SKIP ${CMAKE_CURRENT_SOURCE_DIR}/cli ALLOW io/ algorithms/ envs/ engine/ DENY io/cli/)

# HDF5 (C API) and toml++ are private to io/: no other module sees hdf5.h or toml++ headers.
# FindHDF5's C component test-compiles a C file, so the C language is enabled here (no C sources).
enable_language(C)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(tomlplusplus REQUIRED)
target_link_libraries(curio_io PRIVATE hdf5::hdf5 tomlplusplus::tomlplusplus)
# SHA-256 of checkpoints (io/files/checksum.cpp) from OpenSSL's libcrypto (Debian's libssl-dev)
find_package(OpenSSL REQUIRED COMPONENTS Crypto)
target_link_libraries(curio_io PRIVATE OpenSSL::Crypto TBB::tbb)
target_compile_definitions(curio_io PRIVATE CURIO_VERSION="${PROJECT_VERSION}")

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

# the commands (cli/): built after bench/ (bench links curio::io; the commands call the benchmarks)
add_library(curio_cli STATIC cli/task_commands.cpp cli/train_command.cpp cli/info_command.cpp cli/study_command.cpp)
add_library(curio::cli ALIAS curio_cli)
target_link_libraries(curio_cli PUBLIC curio::io curio::bench)
target_compile_definitions(curio_cli PRIVATE CURIO_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
curio_target_defaults(curio_cli)
curio_check_includes(curio_cli ${CMAKE_CURRENT_SOURCE_DIR}/cli ALLOW io/ bench/ algorithms/ envs/ engine/)
