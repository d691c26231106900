# bench: benchmark programs, reached as `curio bench ...`; one JSON object per line, always with
# the baseline measured in the same run
add_library(curio_bench STATIC bench.cpp env_bench.cpp train_bench.cpp update_bench.cpp checkpoint_bench.cpp)
add_library(curio::bench ALIAS curio_bench)
target_link_libraries(curio_bench PUBLIC curio::io curio::algorithms curio::envs curio::engine curio::nn)
target_compile_definitions(curio_bench PRIVATE CURIO_BUILD_FLAGS="${CURIO_BUILD_FLAGS}")
curio_target_defaults(curio_bench)
curio_check_includes(curio_bench ${CMAKE_CURRENT_SOURCE_DIR} ALLOW bench/ io/ algorithms/ envs/ engine/ DENY io/cli/)
