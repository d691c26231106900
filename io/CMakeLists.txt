# io: the outside world — command-line commands, CSV, (later) HDF5, TOML config, progress, curves.
add_library(curio_io STATIC commands.cpp csv.cpp)
add_library(curio::io ALIAS curio_io)
target_link_libraries(curio_io PUBLIC curio::envs curio::engine)
curio_target_defaults(curio_io)
