#include "io/config/train_config.hpp"

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <sstream>

#include "algorithms/registry.hpp"
#include "engine/error.hpp"
#include "envs/registry.hpp"

namespace curio {

std::vector<ConfigKey> train_schema() {
  // defaults come from TrainerConfig / AgentConfig: one source of truth
  const TrainerConfig d;
  const AgentConfig& a = d.agent;
  constexpr double kBig = 1e12;
  std::vector<ConfigKey> keys{
      // the task
      config_string("env.id", "Pendulum-v1", "task id as Gymnasium spells it (see `curio envs`)"),
      config_string("env.params", "", "task parameter overrides, comma-separated name=value (see `curio envs --params`)"),
      config_int("env.envs", d.n_env, 1, 4096, "envs stepped together in the training pool"),
      // the run
      config_int("run.seed", static_cast<std::int64_t>(d.seed), 0, 9.2e18, "seed of every random stream of the run"),
      config_int("run.steps", d.total_steps, 1, kBig, "training budget in env steps (transitions over all envs)"),
      config_int("run.threads", d.env_threads, 1, 1024, "threads that step the env pools, the loop's own included (the asynchronous pool: run.threads - 1 workers "
                 "and the loop while it waits); results do not depend on it (synchronous pool)"),
      config_int("run.learner_threads", d.learner_threads, 1, 1024, "threads of the learning kernels; results do not depend on it"),
      config_int("run.log_interval", d.log_interval, 1, kBig, "env steps between rows of progress.csv / curves.h5"),
      config_bool("run.async_envs", d.async_envs,
                  "step the training envs with the asynchronous pool (batch env.envs / 2; its run.threads - 1 workers step "
                  "envs while the loop acts and learns). NOT reproducible at run.threads >= 2: which envs finish first "
                  "depends on timing; the default (false) is reproducible on any thread count"),
      // the algorithm: the keys every agent shares; each algorithm's own keys follow in its section
      config_enum("algo.name", a.algo, algorithm_names(), "off-policy algorithm: " + algorithm_choices_text()),
      config_int_list("algo.hidden", std::vector<std::int64_t>(a.hidden.begin(), a.hidden.end()), 1, 65536, "hidden layer widths of actor and critics"),
      config_bool("algo.layer_norm", a.layer_norm, "LayerNorm in the hidden layers of actors and critics"),
      config_int("algo.batch_size", a.batch_size, 1, 1 << 20, "mini-batch size of each update"),
      config_real("algo.gamma", a.gamma, 0.0, 1.0, "discount factor"),
      config_real("algo.tau", a.tau, 0.0, 1.0, "Polyak factor of the target networks"),
      config_int("algo.shards", a.n_shards, 0, 1024,
                 "fixed mini-batch shards of the kernels (the result depends on it, not on threads); 0 = auto: batch_size / 64, 1 to 4"),
      // data collection and updates
      config_int("train.learning_starts", d.learning_starts, 0, kBig, "env steps of uniform random actions before learning starts"),
      config_real("train.updates_per_step", d.updates_per_step, 0.0, 1000.0, "update-to-data ratio: gradient updates per env step"),
      config_int("train.buffer_size", d.buffer_capacity, 1, kBig, "replay buffer capacity in transitions"),
      // state visitation
      config_enum("visitation.mode", d.visitation.mode, {"auto", "on", "off"},
                  "2-D histogram of the behaviour states in curves.h5 and explore/* metrics: auto = where the task has a "
                  "default plane (MountainCarContinuous: position x velocity) or x, y and range are set"),
      config_int("visitation.x", d.visitation.x, -1, 1 << 20, "observation index along the histogram's x axis; -1 = the task's"),
      config_int("visitation.y", d.visitation.y, -1, 1 << 20, "observation index along the histogram's y axis; -1 = the task's"),
      config_string("visitation.range", "", "\"x_lo, x_hi, y_lo, y_hi\" of the histogram; empty = the task's (its observation bounds)"),
      config_int("visitation.bins", d.visitation.bins, 1, 1000, "cells per axis"),
      // evaluation
      config_int("eval.interval", d.eval_interval, 1, kBig, "env steps between evaluations (and one at the end)"),
      config_int("eval.episodes", d.eval_episodes, 1, 100000, "deterministic-policy episodes per evaluation"),
      // files that last
      config_int("checkpoint.interval", RunOutputs{}.checkpoint_interval, 0, kBig,
                 "env steps between checkpoints in DIR/checkpoints (0: only at the end and on SIGINT/SIGTERM)"),
      config_real("checkpoint.minutes", RunOutputs{}.checkpoint_minutes, 0.0, 1e6,
                  "also checkpoint when this many wall-clock minutes have passed since the last one (0: off); "
                  "which steps get checkpoints then varies, the run's results never do"),
      config_int("checkpoint.keep", RunOutputs{}.checkpoint_keep, 1, 1000, "checkpoints kept (the newest)"),
      config_bool("replay.snapshot", RunOutputs{}.replay_snapshot,
                  "write the replay buffer as a D4RL-layout replay-<step>.h5 at the end of the run"),
      config_enum("io.file_locking", RunOutputs{}.file_locking, {"auto", "on", "off"},
                  "HDF5 file locking (flock) of the run's files: off is needed on file systems without flock "
                  "(NFS, Lustre: errno 37/38/524); auto keeps HDF5's default (HDF5_USE_FILE_LOCKING)"),
  };
  // every registered algorithm's own keys, in their sections
  for (const ConfigKey& k : algorithm_keys()) keys.push_back(k);
  return keys;
}

RunOutputs run_outputs(const Config& c) {
  RunOutputs o;
  o.checkpoint_interval = c.get_int("checkpoint.interval");
  o.checkpoint_keep = static_cast<int>(c.get_int("checkpoint.keep"));
  o.checkpoint_minutes = c.get_real("checkpoint.minutes");
  o.replay_snapshot = c.get_bool("replay.snapshot");
  o.file_locking = c.get_string("io.file_locking");
  return o;
}

std::vector<std::string> env_overrides(const Config& c) {
  std::vector<std::string> out;
  std::stringstream in(c.get_string("env.params"));
  for (std::string item; std::getline(in, item, ',');) {
    const auto b = item.find_first_not_of(" \t");
    if (b == std::string::npos) continue;
    const auto e = item.find_last_not_of(" \t");
    out.push_back(item.substr(b, e - b + 1));
  }
  return out;
}

TrainerConfig trainer_config(const Config& c) {
  TrainerConfig t;
  t.n_env = static_cast<int>(c.get_int("env.envs"));
  t.seed = static_cast<std::uint64_t>(c.get_int("run.seed"));
  t.total_steps = c.get_int("run.steps");
  t.env_threads = static_cast<int>(c.get_int("run.threads"));
  t.learner_threads = static_cast<int>(c.get_int("run.learner_threads"));
  t.log_interval = c.get_int("run.log_interval");
  t.async_envs = c.get_bool("run.async_envs");
  t.learning_starts = c.get_int("train.learning_starts");
  t.updates_per_step = c.get_real("train.updates_per_step");
  t.buffer_capacity = c.get_int("train.buffer_size");
  t.eval_interval = c.get_int("eval.interval");
  t.eval_episodes = static_cast<int>(c.get_int("eval.episodes"));
  t.visitation.mode = c.get_string("visitation.mode");
  t.visitation.x = static_cast<int>(c.get_int("visitation.x"));
  t.visitation.y = static_cast<int>(c.get_int("visitation.y"));
  t.visitation.bins = static_cast<int>(c.get_int("visitation.bins"));
  {
    std::stringstream in(c.get_string("visitation.range"));
    for (std::string item; std::getline(in, item, ',');) {
      if (item.find_first_not_of(" \t") == std::string::npos) continue;
      std::size_t used = 0;
      double v = 0;
      try {
        v = std::stod(item, &used);
      } catch (const std::exception&) {
        used = 0;
      }
      if (used == 0 || item.find_first_not_of(" \t", used) != std::string::npos || !std::isfinite(v))
        throw Error("configuration: visitation.range = \"" + c.get_string("visitation.range") +
                    "\" is not four comma-separated numbers x_lo, x_hi, y_lo, y_hi");
      t.visitation.range.push_back(v);
    }
    if (!t.visitation.range.empty() && t.visitation.range.size() != 4)
      throw Error("configuration: visitation.range needs four numbers x_lo, x_hi, y_lo, y_hi, got " +
                  std::to_string(t.visitation.range.size()));
  }
  AgentConfig& a = t.agent;
  a.algo = c.get_string("algo.name");
  a.hidden.clear();
  for (auto w : c.get_int_list("algo.hidden")) a.hidden.push_back(static_cast<int>(w));
  if (a.hidden.empty()) throw Error("configuration: algo.hidden must list at least one width");
  a.layer_norm = c.get_bool("algo.layer_norm");
  a.batch_size = static_cast<int>(c.get_int("algo.batch_size"));
  a.gamma = c.get_real("algo.gamma");
  a.tau = c.get_real("algo.tau");
  for (const ConfigKey& k : algorithm_keys()) {
    switch (k.type) {
      case ConfigType::kInteger: a.settings.set(k.name, c.get_int(k.name)); break;
      case ConfigType::kReal: a.settings.set(k.name, c.get_real(k.name)); break;
      case ConfigType::kBool: a.settings.set(k.name, c.get_bool(k.name)); break;
      case ConfigType::kString:
      case ConfigType::kEnum: a.settings.set(k.name, c.get_string(k.name)); break;
      case ConfigType::kIntList: a.settings.set(k.name, c.get_int_list(k.name)); break;
    }
  }
  a.n_shards = static_cast<int>(c.get_int("algo.shards"));
  if (a.n_shards > a.batch_size)
    throw Error("configuration: algo.shards = " + std::to_string(a.n_shards) + " exceeds algo.batch_size = " +
                std::to_string(a.batch_size));
  if (t.buffer_capacity < a.batch_size)
    throw Error("configuration: train.buffer_size = " + std::to_string(t.buffer_capacity) +
                " is smaller than algo.batch_size = " + std::to_string(a.batch_size));
  return t;
}

double run_memory_bytes(const TrainerConfig& t, const TaskInfo& task) {
  const double f = sizeof(float);
  // the replay buffer, allocated whole: obs, next obs, action, reward, flags and source per row
  const double replay = static_cast<double>(t.buffer_capacity) * ((2.0 * task.obs_dim + task.act_dim + 1) * f + 4);
  // one critic-shaped network [obs + act, hidden..., 1]; SAC, the smallest learner, trains three
  // (actor, two critics: weights, gradients and two Adam moments each) and keeps two targets
  double params = 0, width = 0;
  int in = task.obs_dim + task.act_dim;
  for (int h : t.agent.hidden) {
    params += static_cast<double>(in) * h + h;
    width += h;
    in = h;
  }
  params += in + 1.0;
  const double networks = (3 * 4 + 2) * params * f;
  // activations of a mini-batch forward and backward through three networks
  const double activations = 3 * 2 * static_cast<double>(t.agent.batch_size) * width * f;
  // envs of the training and evaluation pools (the resident part of a MuJoCo env: curio bench env
  // measures 120-145 KiB; 256 KiB bounds it)
  const double envs = static_cast<double>(t.n_env + t.eval_episodes) * 256 * 1024;
  return replay + networks + activations + envs;
}

void check_run_memory(const TrainerConfig& t, const TaskInfo& task) {
  const double need = run_memory_bytes(t, task);
  const long pages = sysconf(_SC_PHYS_PAGES), page = sysconf(_SC_PAGE_SIZE);
  if (pages <= 0 || page <= 0) return;
  const double have = static_cast<double>(pages) * static_cast<double>(page);
  if (need <= have) return;
  char msg[512];
  std::snprintf(msg, sizeof msg,
                "configuration: the run needs about %.1f GiB (replay buffer of train.buffer_size = %lld rows, networks "
                "of algo.hidden, %d envs), more than this machine's %.1f GiB of memory; lower train.buffer_size or "
                "algo.hidden",
                need / (1024.0 * 1024 * 1024), static_cast<long long>(t.buffer_capacity), t.n_env + t.eval_episodes,
                have / (1024.0 * 1024 * 1024));
  throw Error(msg);
}

RunSetup build_run(const Config& c) {
  RunSetup r;
  r.trainer = trainer_config(c);
  r.outputs = run_outputs(c);
  r.task = make_task(c.get_string("env.id"), env_overrides(c));  // unknown ids and parameters named
  r.visitation = resolve_visitation(r.trainer.visitation, r.task->info());
  return r;
}

}  // namespace curio
