# doctest suite, mirroring the source tree. Labels:
#   unit    fast tests, also run under the dev preset (ASan + UBSan)
#   threads thread-count independence (run under the tsan preset too)
#   alloc   zero-allocation proofs (interpose malloc; release build only)
#   cli     the curio executable end to end
#   slow    long learning checks, not run by default
find_package(doctest REQUIRED)

add_library(curio_test_main STATIC test_main.cpp)
target_link_libraries(curio_test_main PUBLIC doctest::doctest)
curio_target_defaults(curio_test_main)

function(curio_add_test name)
  cmake_parse_arguments(T "" "" "SOURCES;LABELS;LIBS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE curio_test_main ${T_LIBS})
  target_compile_definitions(${name} PRIVATE CURIO_BINARY="$<TARGET_FILE:curio>"
                                             CURIO_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests)
  curio_target_defaults(${name})
  add_test(NAME ${name} COMMAND ${name})
  set_tests_properties(${name} PROPERTIES LABELS "${T_LABELS}")
endfunction()

curio_add_test(engine_rng_test SOURCES engine/rng_test.cpp LABELS unit LIBS curio::engine)
curio_add_test(engine_params_test SOURCES engine/params_test.cpp LABELS unit LIBS curio::engine)
curio_add_test(engine_replay_test SOURCES engine/replay_test.cpp LABELS unit LIBS curio::envs)
curio_add_test(engine_mujoco_support_test SOURCES engine/mujoco_support_test.cpp LABELS unit LIBS curio::envs)
curio_add_test(engine_env_pool_test SOURCES engine/env_pool_test.cpp LABELS "unit;threads" LIBS curio::envs)
if(NOT CURIO_SANITIZE AND NOT CURIO_TSAN)
  curio_add_test(engine_env_pool_alloc_test SOURCES engine/env_pool_alloc_test.cpp LABELS alloc LIBS curio::envs)
endif()
curio_add_test(envs_classic_test SOURCES envs/classic_control_test.cpp LABELS unit LIBS curio::envs)
curio_add_test(envs_mujoco_test SOURCES envs/half_cheetah_test.cpp envs/registry_test.cpp LABELS unit LIBS curio::envs)
curio_add_test(envs_planar_test SOURCES envs/hopper_test.cpp envs/walker2d_test.cpp envs/swimmer_test.cpp LABELS unit LIBS curio::envs)
curio_add_test(envs_ant_humanoid_test SOURCES envs/ant_test.cpp envs/humanoid_test.cpp LABELS unit LIBS curio::envs)
curio_add_test(envs_small_test SOURCES envs/inverted_pendulum_test.cpp envs/inverted_double_pendulum_test.cpp envs/reacher_test.cpp envs/pusher_test.cpp LABELS unit LIBS curio::envs)
curio_add_test(envs_dmc_test SOURCES envs/dmc_test.cpp LABELS "unit;threads" LIBS curio::envs)
curio_add_test(envs_conformance_test SOURCES envs/conformance_test.cpp envs/facts_test.cpp LABELS "unit;threads" LIBS curio::envs)
if(NOT CURIO_SANITIZE AND NOT CURIO_TSAN)
  curio_add_test(envs_alloc_test SOURCES envs/alloc_test.cpp LABELS alloc LIBS curio::envs)
endif()
curio_add_test(algorithms_trainer_test SOURCES algorithms/trainer_test.cpp LABELS unit LIBS curio::algorithms curio::envs)
# its thread-count case and the asynchronous pool's training loop alone, so that the tsan preset
# runs every algorithm's kernels on 1 and 2 threads, and the loop beside the pool's workers,
# without the whole smoke suite
add_test(NAME algorithms_trainer_threads_test
         COMMAND algorithms_trainer_test "--test-case=a run is a function of its seed*,the asynchronous pool in training*")
set_tests_properties(algorithms_trainer_threads_test PROPERTIES LABELS threads)
curio_add_test(algorithms_agents_test SOURCES algorithms/agents_test.cpp algorithms/statistics_test.cpp LABELS unit LIBS curio::algorithms)
if(NOT CURIO_SANITIZE AND NOT CURIO_TSAN)
  curio_add_test(algorithms_agent_alloc_test SOURCES algorithms/agent_alloc_test.cpp LABELS alloc LIBS curio::algorithms)
endif()
curio_add_test(algorithms_convergence_test SOURCES algorithms/convergence_test.cpp LABELS slow LIBS curio::algorithms curio::envs)
curio_add_test(io_cli_test SOURCES io/cli_test.cpp LABELS "unit;cli" LIBS curio::engine)
add_dependencies(io_cli_test curio)
curio_add_test(io_train_cli_test SOURCES io/train_cli_test.cpp LABELS "unit;cli" LIBS curio::engine)
add_dependencies(io_train_cli_test curio)
curio_add_test(io_cli_options_test SOURCES io/cli_options_test.cpp LABELS cli LIBS curio::engine)
add_dependencies(io_cli_options_test curio)
curio_add_test(io_checkpoint_test SOURCES io/checkpoint_test.cpp LABELS unit LIBS curio::io)
curio_add_test(io_sac_reference_test SOURCES io/sac_reference_test.cpp LABELS unit LIBS curio::io)
curio_add_test(io_resume_test SOURCES io/resume_test.cpp LABELS cli LIBS curio::engine)
add_dependencies(io_resume_test curio)
curio_add_test(io_study_test SOURCES io/study_test.cpp LABELS cli LIBS curio::io)
add_dependencies(io_study_test curio)
if(CURIO_MPIEXEC)  # the study's MPI scale-out, 3 ranks on localhost
  target_compile_definitions(io_study_test PRIVATE CURIO_MPIEXEC="${CURIO_MPIEXEC}")
endif()

# engine/nn: the generic batched network kernels
curio_add_test(engine_nn_test SOURCES engine/nn/mlp_test.cpp engine/nn/heads_test.cpp engine/nn/losses_test.cpp engine/nn/optim_test.cpp
               engine/nn/noise_ahead_test.cpp LABELS unit LIBS curio::nn)

# algorithms' update kernels: gradients against finite differences, thread independence, no allocation
curio_add_test(algorithms_update_test SOURCES algorithms/update_test.cpp algorithms/intrinsic_test.cpp algorithms/oac_test.cpp
               LABELS "unit;threads" LIBS curio::algorithms)
if(NOT CURIO_SANITIZE AND NOT CURIO_TSAN)
  # compiles the generic kernels and the update kernels itself, with EIGEN_RUNTIME_NO_MALLOC and
  # Eigen's assertions on
  get_target_property(_nn_sources curio_nn SOURCES)
  get_target_property(_nn_dir curio_nn SOURCE_DIR)
  list(TRANSFORM _nn_sources PREPEND "${_nn_dir}/")
  curio_add_test(algorithms_update_alloc_test SOURCES algorithms/update_alloc_test.cpp ${_nn_sources} ${CURIO_KERNEL_SOURCES}
                 LABELS alloc LIBS curio::engine curio_nn_config OpenMP::OpenMP_CXX)
  target_compile_definitions(algorithms_update_alloc_test PRIVATE EIGEN_RUNTIME_NO_MALLOC)
  target_compile_options(algorithms_update_alloc_test PRIVATE -UNDEBUG -Wno-uninitialized)  # GCC 12 false positive in avx512fintrin.h
endif()

# io: configuration, HDF5 wrappers, curves.h5, progress.csv
curio_add_test(io_files_test SOURCES io/config_test.cpp io/hdf5_test.cpp io/curves_test.cpp io/progress_test.cpp io/replay_file_test.cpp LABELS unit LIBS curio::io)
curio_add_test(engine_nn_gemm_test SOURCES engine/nn/gemm_test.cpp LABELS unit LIBS curio::nn)
# sgemm built for the instruction sets -march=native does not pick here, so that every build
# tests every kernel: AVX2 + FMA (-march=haswell; its cases are skipped on a CPU without them)
# and the portable vectors (-march=x86-64). Each links its own copy of gemm.cpp, not curio::nn.
if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64")
  foreach(variant IN ITEMS avx2 portable)
    add_library(curio_gemm_${variant} OBJECT ${PROJECT_SOURCE_DIR}/engine/nn/gemm.cpp)
    target_link_libraries(curio_gemm_${variant} PRIVATE curio::engine curio_nn_config)
    curio_target_defaults(curio_gemm_${variant})  # its -march=native is overridden by the later one
    target_compile_options(curio_gemm_${variant} PRIVATE $<IF:$<STREQUAL:${variant},avx2>,-march=haswell,-march=x86-64>)
    curio_add_test(engine_nn_gemm_${variant}_test SOURCES engine/nn/gemm_test.cpp
                   $<TARGET_OBJECTS:curio_gemm_${variant}> LABELS unit LIBS curio::engine curio_nn_config)
  endforeach()
  target_compile_definitions(engine_nn_gemm_avx2_test PRIVATE CURIO_GEMM_NEEDS_AVX2=1)
endif()

# libFuzzer targets of the loaders and their corpus replays (tests/fuzz/README.md)
add_subdirectory(fuzz)

# the module rule that every library's build checks (scripts/check_includes.cmake) names each
# include a module may not have, and only those
add_test(NAME build_include_rule_test
         COMMAND ${CMAKE_COMMAND} -DDIR=${CMAKE_CURRENT_SOURCE_DIR}/support/include_rule -DNAME=engine -DALLOW=engine/
                 -DDENY=engine/nn/ -DSTAMP=${CMAKE_CURRENT_BINARY_DIR}/include_rule.stamp
                 -P ${PROJECT_SOURCE_DIR}/scripts/check_includes.cmake)
set_tests_properties(build_include_rule_test PROPERTIES LABELS unit
  PASS_REGULAR_EXPRESSION "engine may include engine/ \\(not engine/nn/\\).*bad.cpp includes \"engine/nn/gemm.hpp\".*bad.cpp includes \"io/files/hdf5.hpp\""
  FAIL_REGULAR_EXPRESSION "ok.cpp")
