# envs: one file per task, its MJCF under assets/, one explicit registry list (registry.cpp)
set(CURIO_TASK_SOURCES
  registry.cpp
  pendulum.cpp
  mountain_car.cpp
  half_cheetah.cpp
  hopper.cpp
  walker2d.cpp
  ant.cpp
  humanoid.cpp
  inverted_pendulum.cpp
  inverted_double_pendulum.cpp
  reacher.cpp
  swimmer.cpp
  pusher.cpp
  dmc.cpp
  dmc_pendulum.cpp
  dmc_cartpole.cpp
  dmc_acrobot.cpp
  dmc_ball_in_cup.cpp
  dmc_reacher.cpp
)
# MJCF models compiled into the binary (assets/<name>.xml -> curio::assets::<name>_xml())
set(CURIO_ASSETS half_cheetah hopper walker2d ant humanoid inverted_pendulum inverted_double_pendulum reacher swimmer pusher
  dmc_pendulum dmc_cartpole dmc_acrobot dmc_ball_in_cup dmc_reacher)

set(asset_sources)
foreach(asset IN LISTS CURIO_ASSETS)
  set(in ${CMAKE_CURRENT_SOURCE_DIR}/assets/${asset}.xml)
  set(out ${CMAKE_CURRENT_BINARY_DIR}/assets/${asset}_xml.cpp)
  add_custom_command(OUTPUT ${out}
    COMMAND ${CMAKE_COMMAND} -DIN=${in} -DOUT=${out} -DSYMBOL=${asset}_xml -P ${PROJECT_SOURCE_DIR}/scripts/embed_asset.cmake
    DEPENDS ${in} ${PROJECT_SOURCE_DIR}/scripts/embed_asset.cmake
    COMMENT "embedding MJCF ${asset}.xml")
  list(APPEND asset_sources ${out})
endforeach()

add_library(curio_envs STATIC ${CURIO_TASK_SOURCES} ${asset_sources})
add_library(curio::envs ALIAS curio_envs)
target_link_libraries(curio_envs PUBLIC curio::engine)
curio_target_defaults(curio_envs)
curio_check_includes(curio_envs ${CMAKE_CURRENT_SOURCE_DIR} ALLOW engine/ envs/ DENY engine/nn/)
