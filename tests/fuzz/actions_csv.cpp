// libFuzzer target: the actions CSV of curio rollout (io/files/csv.cpp read_numeric_csv).
#include "fuzz_support.hpp"
#include "io/files/csv.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = curio::fuzz::input_file(data, size, "-actions.csv");
  curio::fuzz::expect_named_errors([&] { (void)curio::read_numeric_csv(path, 3, "actions"); });
  return 0;
}
