# engine: the substrate (env pool, batch, RNG streams, threading); no learning logic, no file formats
add_library(curio_engine STATIC
  env_pool.cpp mujoco_support.cpp params.cpp parallel.cpp replay.cpp rng.cpp settings.cpp task.cpp)
add_library(curio::engine ALIAS curio_engine)
target_include_directories(curio_engine PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(curio_engine PUBLIC mujoco::mujoco TBB::tbb Threads::Threads)
curio_target_defaults(curio_engine)

# nn: the batched learning kernels (a library of its own: Eigen + OpenMP)
add_subdirectory(nn)
curio_check_includes(curio_engine ${CMAKE_CURRENT_SOURCE_DIR} SKIP ${CMAKE_CURRENT_SOURCE_DIR}/nn ALLOW engine/ DENY engine/nn/)
