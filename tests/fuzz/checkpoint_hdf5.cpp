// libFuzzer target: the checkpoint loader behind the seal — each input is sealed afresh (as if a
// writer had produced it), so the loader's HDF5 structure checks (format, schema, every dataset's
// dtype and shape, finiteness, invariants, the probe) and libhdf5 itself see the mutated bytes.
#include "fuzz_support.hpp"
#include "io/files/checkpoint.hpp"
#include "io/files/checksum.hpp"
#include "run_files.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  auto& run = curio::fuzz::run_fixture();
  const std::string path = curio::fuzz::input_file(data, size, "-ckpt-sealed.h5");
  curio::fuzz::expect_named_errors([&] {
    curio::seal_file(path);
    (void)curio::read_checkpoint(path, *run.trainer, run.config_text);
  });
  return 0;
}
