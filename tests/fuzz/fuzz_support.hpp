#pragma once
// Shared by the libFuzzer targets of tests/fuzz/ (one per loader; README.md there says how to run
// them): the input as a file, and the rule every target checks — bad input is answered by a
// curio::Error (a named error, exit 2 on the command line); any other exception would be an
// "internal error" (exit 3) and aborts, so the fuzzer records the input. Crashes and sanitizer
// reports are found by the fuzzer itself.
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>

#include "engine/error.hpp"

namespace curio::fuzz {

// the input written to a file of this process with the given suffix (rewritten on every call)
inline std::string input_file(const std::uint8_t* data, std::size_t size, const char* suffix) {
  const std::string path = "/tmp/curio-fuzz-" + std::to_string(::getpid()) + suffix;
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) std::abort();
  if (size > 0 && std::fwrite(data, 1, size, f) != size) std::abort();
  std::fclose(f);
  return path;
}

template <class F>
void expect_named_errors(F&& f) {
  try {
    f();
  } catch (const curio::Error& e) {
    // the expected answer to bad input (CURIO_FUZZ_VERBOSE=1 prints it: is a seed accepted?)
    static const bool verbose = std::getenv("CURIO_FUZZ_VERBOSE") != nullptr;
    if (verbose) std::fprintf(stderr, "named error: %s\n", e.what());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "curio fuzz: an exception other than curio::Error (an internal error): %s\n", e.what());
    std::abort();
  }
}

}  // namespace curio::fuzz
