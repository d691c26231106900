// libFuzzer target: the study file loader (io/study/study.cpp load_study: TOML, then every variant's
// configuration resolved with the run's schema, task and memory estimate).
#include "fuzz_support.hpp"
#include "io/study/study.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = curio::fuzz::input_file(data, size, "-study.toml");
  curio::fuzz::expect_named_errors([&] { (void)curio::load_study(path); });
  return 0;
}
