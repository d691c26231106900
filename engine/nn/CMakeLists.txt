# nn: the generic batched network kernels (GEMM, MLP, policy heads, losses, Adam, Polyak, threads) on Eigen
# and curio's AVX-512 sgemm, data-parallel over fixed units on a spinning worker pool (OpenMP as the
# alternative backend, CURIO_NN_BACKEND=openmp; engine/nn/threads.cpp says why). See
# engine/nn/eigen.hpp for why each Eigen setting is chosen.
find_package(Eigen3 3.4 REQUIRED NO_MODULE GLOBAL)
find_package(OpenMP REQUIRED GLOBAL)

# the Eigen configuration every translation unit that sees curio's kernels must share (ODR): it is
# an INTERFACE target so the alloc test can compile the kernel sources itself with the same settings
add_library(curio_nn_config INTERFACE)
target_link_libraries(curio_nn_config INTERFACE Eigen3::Eigen)
target_compile_definitions(curio_nn_config INTERFACE
  EIGEN_DONT_PARALLELIZE                 # one scheduler only: engine/nn's own parallel units
  EIGEN_STACK_ALLOCATION_LIMIT=1048576)  # GEMM blocking buffers on the stack (eigen.hpp)
# GCC 12 reports false 'may be used uninitialized' warnings inside avx512fintrin.h for Eigen's
# AVX-512 packet code; they drown real warnings
target_compile_options(curio_nn_config INTERFACE $<$<CXX_COMPILER_ID:GNU>:-Wno-maybe-uninitialized>)

set(CURIO_NN_SOURCES gemm.cpp heads.cpp losses.cpp mlp.cpp optim.cpp threads.cpp)
add_library(curio_nn STATIC ${CURIO_NN_SOURCES})
add_library(curio::nn ALIAS curio_nn)
target_link_libraries(curio_nn PUBLIC curio::engine curio_nn_config PRIVATE OpenMP::OpenMP_CXX)
curio_target_defaults(curio_nn)
curio_check_includes(curio_nn ${CMAKE_CURRENT_SOURCE_DIR} ALLOW engine/)
