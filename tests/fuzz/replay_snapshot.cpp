// libFuzzer target: the replay snapshot reader (io/files/replay_file.cpp read_replay_snapshot_summary).
// Snapshots carry no seal (D4RL-style files, Fletcher32 on their chunks): libhdf5 parses these
// bytes directly.
#include "fuzz_support.hpp"
#include "io/files/replay_file.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = curio::fuzz::input_file(data, size, "-replay.h5");
  curio::fuzz::expect_named_errors([&] { (void)curio::read_replay_snapshot_summary(path); });
  return 0;
}
