// libFuzzer target: the policy loader (io/files/agent_file.cpp load_agent) on arbitrary bytes, and the
// same bytes sealed afresh (the HDF5 structure behind the seal).
#include "fuzz_support.hpp"
#include "io/files/agent_file.hpp"
#include "io/files/checksum.hpp"
#include "run_files.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  auto& run = curio::fuzz::run_fixture();
  const std::string path = curio::fuzz::input_file(data, size, "-policy.h5");
  curio::fuzz::expect_named_errors([&] { curio::load_agent(run.trainer->agent(), path, run.setup.env()); });
  curio::fuzz::expect_named_errors([&] {
    curio::seal_file(path);
    curio::load_agent(run.trainer->agent(), path, run.setup.env());
  });
  return 0;
}
