cmake_minimum_required(VERSION 3.25)
project(curio VERSION 0.1.0 LANGUAGES CXX)

# build options
option(CURIO_NATIVE "compile curio's own targets with -march=native" ON)
option(CURIO_SANITIZE "build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
option(CURIO_TSAN "build with ThreadSanitizer" OFF)
option(CURIO_BUILD_TESTS "build the doctest suite" ON)
option(CURIO_FUZZ "build the libFuzzer targets of tests/fuzz (clang; ASan + UBSan)" OFF)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "build type" FORCE)
endif()

# dependencies: Debian 12 packages only
find_package(mujoco REQUIRED)
find_package(TBB REQUIRED)
find_package(Threads REQUIRED)

# private compile settings of curio's own targets. -march=native is applied PRIVATE here and never
# through an INTERFACE target, so code that links curio is not silently built for this CPU.
# No fast-math flags anywhere: NaN checks must keep working.
function(curio_target_defaults target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wno-unused-parameter)
  if(CURIO_NATIVE)
    target_compile_options(${target} PRIVATE -march=native)
  endif()
  if(CURIO_SANITIZE)
    target_compile_options(${target} PRIVATE -fsanitize=address,undefined -fno-omit-frame-pointer
                                             -fno-sanitize-recover=undefined)
    target_link_options(${target} PRIVATE -fsanitize=address,undefined)
  endif()
  if(CURIO_TSAN)
    target_compile_options(${target} PRIVATE -fsanitize=thread -fno-omit-frame-pointer)
    target_link_options(${target} PRIVATE -fsanitize=thread)
  endif()
  if(CURIO_FUZZ)
    target_compile_options(${target} PRIVATE -fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer
                                             -fno-sanitize-recover=undefined)
    target_link_options(${target} PRIVATE -fsanitize=address,undefined)
  endif()
endfunction()

# the module dependency rule (docs/architecture.md, "Modules"): before `target` compiles, every
# include of curio's own headers under `dir` must start with an ALLOW prefix and no DENY prefix
# (scripts/check_includes.cmake), so a module that includes what it may not fails to build
function(curio_check_includes target dir)
  cmake_parse_arguments(C "" "SKIP" "ALLOW;DENY" ${ARGN})
  file(GLOB_RECURSE _sources CONFIGURE_DEPENDS "${dir}/*.cpp" "${dir}/*.hpp")
  string(REPLACE ";" "|" _allow "${C_ALLOW}")
  string(REPLACE ";" "|" _deny "${C_DENY}")
  set(_stamp "${CMAKE_CURRENT_BINARY_DIR}/${target}.includes-checked")
  add_custom_command(OUTPUT "${_stamp}"
    COMMAND ${CMAKE_COMMAND} "-DDIR=${dir}" "-DNAME=${target}" "-DALLOW=${_allow}" "-DDENY=${_deny}" "-DSKIP=${C_SKIP}"
            "-DSTAMP=${_stamp}" -P "${PROJECT_SOURCE_DIR}/scripts/check_includes.cmake"
    DEPENDS ${_sources} "${PROJECT_SOURCE_DIR}/scripts/check_includes.cmake"
    COMMENT "Checking the includes of ${target} against the module rule" VERBATIM)
  add_custom_target(${target}_includes DEPENDS "${_stamp}")
  add_dependencies(${target} ${target}_includes)
endfunction()

# flags string reported by the benchmarks: the build type's flags (CMAKE_CXX_FLAGS_RELEASE: the
# variable's suffix is upper case, whatever CMAKE_BUILD_TYPE's spelling) and curio's own
string(TOUPPER "${CMAKE_BUILD_TYPE}" _curio_build_type)
set(CURIO_BUILD_FLAGS "${CMAKE_BUILD_TYPE} ${CMAKE_CXX_FLAGS} ${CMAKE_CXX_FLAGS_${_curio_build_type}}")
if(CURIO_NATIVE)
  string(APPEND CURIO_BUILD_FLAGS " -march=native")
endif()
if(CURIO_SANITIZE)
  string(APPEND CURIO_BUILD_FLAGS " -fsanitize=address,undefined")
endif()
if(CURIO_TSAN)
  string(APPEND CURIO_BUILD_FLAGS " -fsanitize=thread")
endif()
string(STRIP "${CURIO_BUILD_FLAGS}" CURIO_BUILD_FLAGS)

add_subdirectory(engine)
add_subdirectory(envs)
add_subdirectory(algorithms)
add_subdirectory(io)
add_subdirectory(bench)

# the curio executable: the composition root (the commands of io/cli/, which call bench/)
add_executable(curio io/cli/main.cpp)
target_link_libraries(curio PRIVATE curio::cli)
curio_target_defaults(curio)

if(CURIO_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
