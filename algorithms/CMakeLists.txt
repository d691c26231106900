# algorithms: SAC, TD3 (agents on the engine's nn kernels) and the training loop as a state object
add_library(curio_algorithms STATIC cae.cpp intrinsic.cpp oac.cpp registry.cpp sac.cpp sac_bonus.cpp statistics.cpp td3.cpp trainer.cpp visitation.cpp)
add_library(curio::algorithms ALIAS curio_algorithms)
target_link_libraries(curio_algorithms PUBLIC curio::nn curio::engine)
curio_target_defaults(curio_algorithms)
