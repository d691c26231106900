# algorithms: the agents, each in its own folder with its update kernel (sac/, td3/, oac/,
# intrinsic/, cae/), and the framework they plug into (agent.hpp, registry, trainer, statistics,
# visitation). Built on engine/ and engine/nn's generic kernels, never on envs/ or io/.
set(CURIO_KERNEL_SOURCES sac/update.cpp td3/update.cpp oac/explore.cpp intrinsic/networks.cpp)
add_library(curio_algorithms STATIC ${CURIO_KERNEL_SOURCES}
  cae/agent.cpp cae/explorer.cpp intrinsic/model.cpp intrinsic/sac_bonus.cpp oac/agent.cpp sac/agent.cpp td3/agent.cpp
  registry.cpp statistics.cpp trainer.cpp visitation.cpp)
add_library(curio::algorithms ALIAS curio_algorithms)
target_link_libraries(curio_algorithms PUBLIC curio::nn curio::engine)
curio_target_defaults(curio_algorithms)
# the update kernels' sources, for the test that compiles them itself with EIGEN_RUNTIME_NO_MALLOC
list(TRANSFORM CURIO_KERNEL_SOURCES PREPEND "${CMAKE_CURRENT_SOURCE_DIR}/")
set(CURIO_KERNEL_SOURCES ${CURIO_KERNEL_SOURCES} PARENT_SCOPE)
curio_check_includes(curio_algorithms ${CMAKE_CURRENT_SOURCE_DIR} ALLOW algorithms/ engine/)
