// libFuzzer target: the checkpoint loader (io/files/checkpoint.cpp read_checkpoint) on arbitrary bytes:
// the seal (size and SHA-256 before libhdf5 opens anything) is what mutated inputs meet first.
#include "fuzz_support.hpp"
#include "io/files/checkpoint.hpp"
#include "run_files.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  auto& run = curio::fuzz::run_fixture();
  const std::string path = curio::fuzz::input_file(data, size, "-ckpt.h5");
  curio::fuzz::expect_named_errors([&] { (void)curio::read_checkpoint(path, *run.trainer, run.config_text); });
  return 0;
}
