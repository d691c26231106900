#pragma once
// The training configuration: every key of `curio train` with its type, default, allowed range
// and documentation (printed as comments by --print-config), and its translation to the
// algorithms' TrainerConfig.
#include <memory>
#include <string>
#include <vector>

#include "algorithms/trainer.hpp"
#include "io/config/config.hpp"

namespace curio {

// what a run writes besides its curves (the driver's settings, not the trainer's)
struct RunOutputs {
  std::int64_t checkpoint_interval = 10000;  // env steps; 0 = only at the end and on a stop
  double checkpoint_minutes = 0;          // wall-clock minutes between checkpoints; 0 = by steps only
  int checkpoint_keep = 3;
  bool replay_snapshot = false;
  std::string file_locking = "auto";  // HDF5 flock: auto (HDF5's default / HDF5_USE_FILE_LOCKING), on, off
};

// the schema of a training run's config.toml
std::vector<ConfigKey> train_schema();
// build the trainer's configuration (all hyper-parameters; the task is built by build_run)
TrainerConfig trainer_config(const Config& c);
RunOutputs run_outputs(const Config& c);
// task parameter overrides from env.params ("name=value, name=value")
std::vector<std::string> env_overrides(const Config& c);

// a run as its resolved configuration describes it, built in one place for `curio train`,
// `resume`, `eval`, a study's checks and the fuzz targets: the trainer's configuration, the
// driver's outputs, the task (env.id with env.params; it says what it is: task->info().id) and
// the visitation plane resolved against it. Unknown ids, task parameters and planes throw
// curio::Error naming them.
struct RunSetup {
  TrainerConfig trainer;
  RunOutputs outputs;
  std::shared_ptr<const Task> task;
  VisitationConfig visitation;
  const std::string& env() const { return task->info().id; }
};
RunSetup build_run(const Config& c);
// a lower bound of the memory a run allocates (the replay buffer, three trained networks of the
// critic's shape with gradients and Adam moments and two targets, a mini-batch's activations, the
// envs), in bytes
double run_memory_bytes(const TrainerConfig& t, const TaskInfo& task);
// throws curio::Error naming the estimate and the machine's memory when the run cannot fit
void check_run_memory(const TrainerConfig& t, const TaskInfo& task);

}  // namespace curio
