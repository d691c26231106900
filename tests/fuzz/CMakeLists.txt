# libFuzzer targets of every loader (README.md here). Each target's source also builds, in every
# build, into a corpus replay (replay_main.cpp) that the unit suite runs over corpus/<target>/, so an
# input that once crashed a loader fails CI if the crash comes back. With CURIO_FUZZ (the fuzz
# preset: clang, ASan + UBSan + libFuzzer) the fuzzers themselves are built: `fuzz_all`.
set(CURIO_FUZZ_TARGETS study_file train_config actions_csv checkpoint checkpoint_hdf5 policy curves replay_snapshot)
if(CURIO_FUZZ)
  add_custom_target(fuzz_all)
endif()
foreach(t IN LISTS CURIO_FUZZ_TARGETS)
  add_executable(fuzz_replay_${t} ${t}.cpp replay_main.cpp)
  target_link_libraries(fuzz_replay_${t} PRIVATE curio::io)
  target_compile_definitions(fuzz_replay_${t} PRIVATE CURIO_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  curio_target_defaults(fuzz_replay_${t})
  add_test(NAME fuzz_corpus_${t} COMMAND fuzz_replay_${t} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${t})
  # inputs that once made libhdf5 loop end after 2 s in the read's child process; libhdf5's own
  # leaks on malformed files are not curio's (tests/lsan.supp; a sanitizer build reads it)
  set_tests_properties(fuzz_corpus_${t} PROPERTIES LABELS unit ENVIRONMENT
    "CURIO_HDF5_CHILD_SECONDS=2;LSAN_OPTIONS=suppressions=${PROJECT_SOURCE_DIR}/tests/lsan.supp")
  if(CURIO_FUZZ)
    add_executable(fuzz_${t} ${t}.cpp)
    target_link_libraries(fuzz_${t} PRIVATE curio::io)
    target_compile_definitions(fuzz_${t} PRIVATE CURIO_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
    curio_target_defaults(fuzz_${t})
    target_link_options(fuzz_${t} PRIVATE -fsanitize=fuzzer)
    add_dependencies(fuzz_all fuzz_${t})
  endif()
endforeach()
