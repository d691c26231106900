// libFuzzer target: a run's config.toml (io/config/config.cpp, io/config/train_config.cpp)
// through everything a run does with it before training: the schema, build_run (the trainer's
// configuration, the task with its parameters, the visitation plane) and the memory estimate.
#include "fuzz_support.hpp"
#include "io/config/train_config.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = curio::fuzz::input_file(data, size, "-config.toml");
  curio::fuzz::expect_named_errors([&] {
    curio::ConfigSources src;
    src.file = path;
    const curio::Config cfg = curio::resolve_config(curio::train_schema(), src);
    const curio::RunSetup run = curio::build_run(cfg);
    curio::check_run_memory(run.trainer, run.task->info());
  });
  return 0;
}
