// libFuzzer target: the curves.h5 reader (io/files/curves.cpp read_curves). curves.h5 is appended to while
// a run lives, so it carries no seal: libhdf5 parses these bytes directly.
#include "fuzz_support.hpp"
#include "io/files/curves.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = curio::fuzz::input_file(data, size, "-curves.h5");
  curio::fuzz::expect_named_errors([&] { (void)curio::read_curves(path); });
  return 0;
}
