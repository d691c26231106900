#pragma once
// The run the file targets load into: the tiny training run whose files seed their corpora
// (tests/fuzz/corpus/run.toml; README.md says how those files were made), built once per process.
#include <memory>
#include <string>

#include "algorithms/trainer.hpp"
#include "envs/registry.hpp"
#include "io/config/train_config.hpp"

namespace curio::fuzz {

struct RunFixture {
  RunSetup setup;
  std::string config_text;
  std::unique_ptr<Trainer> trainer;
};

inline RunFixture& run_fixture() {
  static RunFixture f = [] {
    RunFixture r;
    ConfigSources src;
    src.file = std::string(CURIO_SOURCE_DIR) + "/tests/fuzz/corpus/run.toml";
    const Config cfg = resolve_config(train_schema(), src);
    r.setup = build_run(cfg);
    r.config_text = cfg.to_toml();
    r.trainer = std::make_unique<Trainer>(r.setup.trainer, r.setup.task);
    return r;
  }();
  return f;
}

}  // namespace curio::fuzz
