// libFuzzer target: a run's config.toml (io/config.cpp, io/train_config.cpp) through everything a
// run does with it before training: the schema, the trainer's configuration, the task with its
// parameters, the visitation plane and the memory estimate.
#include "algorithms/visitation.hpp"
#include "envs/registry.hpp"
#include "fuzz_support.hpp"
#include "io/train_config.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = curio::fuzz::input_file(data, size, "-config.toml");
  curio::fuzz::expect_named_errors([&] {
    curio::ConfigSources src;
    src.file = path;
    const curio::Config cfg = curio::resolve_config(curio::train_schema(), src);
    const curio::TrainerConfig tc = curio::trainer_config(cfg);
    (void)curio::run_outputs(cfg);
    const auto task = curio::make_task(tc.env, curio::env_overrides(cfg));
    (void)curio::resolve_visitation(tc.visitation, task->info());
    curio::check_run_memory(tc, task->info());
  });
  return 0;
}
