#pragma once
// The training configuration: every key of `curio train` with its type, default, allowed range
// and documentation (printed as comments by --print-config), and its translation to the
// algorithms' TrainerConfig.
#include <string>
#include <vector>

#include "algorithms/trainer.hpp"
#include "io/config.hpp"

namespace curio {

// the schema of a training run's config.toml
std::vector<ConfigKey> train_schema();
// build the trainer's configuration (env id, task overrides and all hyper-parameters)
TrainerConfig trainer_config(const Config& c);
// task parameter overrides from env.params ("name=value, name=value")
std::vector<std::string> env_overrides(const Config& c);

}  // namespace curio
