// `curio train` and `curio eval`: the driver around algorithms' Trainer — configuration, the run
// directory (config.toml, progress.csv, curves.h5, policy.h5), progress on the terminal, and a
// clean stop on SIGINT / SIGTERM that writes what the run has.
#include <CLI/CLI.hpp>
#include <mujoco/mujoco.h>

#include <cmath>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "algorithms/trainer.hpp"
#include "engine/error.hpp"
#include "envs/registry.hpp"
#include "io/agent_file.hpp"
#include "io/commands.hpp"
#include "io/config.hpp"
#include "io/curves.hpp"
#include "io/progress.hpp"
#include "io/train_config.hpp"

namespace curio {
namespace {

volatile std::sig_atomic_t g_stop = 0;
void on_signal(int) { g_stop = 1; }

struct TrainOptions {
  std::string config_file;
  std::string out;
  std::optional<std::string> env, algo;
  std::optional<std::int64_t> steps, seed, envs, threads;
  std::vector<std::string> sets;
  bool print_config = false;
};

Config resolve(const TrainOptions& o) {
  ConfigSources src;
  src.file = o.config_file;
  if (o.env) src.flags.emplace_back("env.id", *o.env);
  if (o.algo) src.flags.emplace_back("algo.name", *o.algo);
  if (o.steps) src.flags.emplace_back("run.steps", *o.steps);
  if (o.seed) src.flags.emplace_back("run.seed", *o.seed);
  if (o.envs) src.flags.emplace_back("env.envs", *o.envs);
  if (o.threads) {
    src.flags.emplace_back("run.threads", *o.threads);
    src.flags.emplace_back("run.learner_threads", *o.threads);
  }
  src.sets = o.sets;
  return resolve_config(train_schema(), src);
}

void write_text(const std::string& path, const std::string& text) {
  std::ofstream out(path);
  if (!out) throw Error("cannot write " + path);
  out << text;
  if (!out.flush()) throw Error("cannot write " + path);
}

void run_train(const TrainOptions& o) {
  const Config cfg = resolve(o);
  if (o.print_config) {
    std::fputs(cfg.to_toml().c_str(), stdout);
    return;
  }
  if (o.out.empty()) throw Error("curio train: --out DIR is required (the run directory)");
  const TrainerConfig tc = trainer_config(cfg);
  auto task = make_task(tc.env, env_overrides(cfg));  // rejects unknown ids and parameters first

  // the run directory: refuse to overwrite another run
  namespace fs = std::filesystem;
  const fs::path dir(o.out);
  if (fs::exists(dir / "progress.csv") || fs::exists(dir / "curves.h5"))
    throw Error("run directory " + o.out + " already holds a run (progress.csv / curves.h5); choose another --out");
  fs::create_directories(dir);
  const std::string config_text = cfg.to_toml();
  write_text((dir / "config.toml").string(), config_text);

  Trainer trainer(tc, task);
  std::optional<ProgressCsv> progress;
  std::optional<CurveWriter> curves;
  ProgressLine line(tc.total_steps);
  g_stop = 0;
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);

  auto write_rows = [&] {
    LogRow row;
    while (trainer.pop_row(row)) {
      // the files are created with the first row's columns (the same names every row)
      if (!progress) {
        std::vector<std::string> names;
        for (const auto& [k, v] : row.values) names.push_back(k);
        progress.emplace(ProgressCsv::create((dir / "progress.csv").string(), names));
        h5::RootStamp stamp;
        stamp.format = "curio.curves";
        stamp.mujoco_version = std::to_string(mj_version());
        stamp.config = config_text;
        curves.emplace(CurveWriter::create((dir / "curves.h5").string(), names, stamp));
      }
      ProgressRow pr;
      CurveRow cr;
      bool evaluated = false;
      for (const auto& [k, v] : row.values) {
        pr[k] = v;
        cr[k] = v;
        if (k == "eval/return_mean" && !std::isnan(v)) evaluated = true;
      }
      progress->append(pr);
      curves->append(row.step, cr);
      // the policy is saved with every evaluation (the one `curio eval` finds is the latest)
      if (evaluated) save_agent(trainer.agent(), (dir / "policy.h5").string(), config_text, tc.env);
    }
  };

  while (!trainer.done() && !g_stop) {
    trainer.step();
    write_rows();
    const double sps = trainer.timing().total > 0 ? trainer.env_steps() / trainer.timing().total : 0;
    line.update(trainer.env_steps(), sps,
                trainer.has_eval() ? std::optional<double>(trainer.last_eval().mean) : std::nullopt);
  }
  line.finish();
  std::signal(SIGINT, SIG_DFL);
  std::signal(SIGTERM, SIG_DFL);
  write_rows();
  save_agent(trainer.agent(), (dir / "policy.h5").string(), config_text, tc.env);
  const LoopTiming& t = trainer.timing();
  if (g_stop)
    std::fprintf(stderr, "curio train: stopped by signal at step %lld; files written up to that step\n",
                 static_cast<long long>(trainer.env_steps()));
  std::printf("run: %s\n  curves: %s\n  progress: %s\n  policy: %s\n", o.out.c_str(), (dir / "curves.h5").c_str(),
              (dir / "progress.csv").c_str(), (dir / "policy.h5").c_str());
  if (trainer.has_eval())
    std::printf("  last evaluation at step %lld: return %.2f +- %.2f over %d episodes\n",
                static_cast<long long>(trainer.env_steps()), trainer.last_eval().mean, trainer.last_eval().std,
                tc.eval_episodes);
  std::printf("  time: %.1f s (env %.1f, act %.1f, update %.1f, eval %.1f, other %.1f)\n", t.total, t.env, t.act,
              t.update, t.eval, t.total - t.env - t.act - t.update - t.eval);
}

struct EvalOptions {
  std::string dir;
  int episodes = 10;
  std::optional<std::int64_t> seed;
};

void run_eval(const EvalOptions& o) {
  namespace fs = std::filesystem;
  const fs::path dir(o.dir);
  const std::string cfg_path = (dir / "config.toml").string();
  if (!fs::exists(cfg_path)) throw Error("run directory " + o.dir + " has no config.toml");
  ConfigSources src;
  src.file = cfg_path;
  if (o.seed) src.flags.emplace_back("run.seed", *o.seed);
  const Config cfg = resolve_config(train_schema(), src);
  TrainerConfig tc = trainer_config(cfg);
  tc.eval_episodes = o.episodes;
  tc.buffer_capacity = tc.agent.batch_size;  // evaluation needs no replay memory
  Trainer trainer(tc, make_task(tc.env, env_overrides(cfg)));
  const std::string policy = (dir / "policy.h5").string();
  if (!fs::exists(policy)) throw Error("run directory " + o.dir + " has no policy.h5");
  load_agent(trainer.agent(), policy, tc.env);
  const EvalResult r = trainer.evaluate();
  std::printf("{\"env\":\"%s\",\"algo\":\"%s\",\"episodes\":%d,\"return_mean\":%.4f,\"return_std\":%.4f,\"updates\":%lld}\n",
              tc.env.c_str(), tc.agent.algo.c_str(), o.episodes, r.mean, r.std,
              static_cast<long long>(trainer.agent().updates()));
}

}  // namespace

void add_train_commands(CLI::App& app) {
  auto o = std::make_shared<TrainOptions>();
  auto* train = app.add_subcommand("train", "train an agent; writes config.toml, progress.csv, curves.h5, policy.h5 to --out");
  train->add_option("--config", o->config_file, "TOML configuration file (see --print-config for every key)");
  train->add_option("--env", o->env, "task id (env.id)");
  train->add_option("--algo", o->algo, "sac | td3 (algo.name)");
  train->add_option("--steps", o->steps, "training budget in env steps (run.steps)");
  train->add_option("--seed", o->seed, "seed (run.seed)");
  train->add_option("--envs", o->envs, "envs in the training pool (env.envs)");
  train->add_option("--threads", o->threads, "threads of the env pools and of the kernels (run.threads, run.learner_threads)");
  train->add_option("--out", o->out, "run directory");
  train->add_option("--set", o->sets, "override any key: section.key=value (repeatable)");
  train->add_flag("--print-config", o->print_config, "print the resolved configuration with its comments and exit");
  train->callback([o] { run_train(*o); });

  auto e = std::make_shared<EvalOptions>();
  auto* eval = app.add_subcommand("eval", "evaluate the latest policy of a run directory (deterministic policy)");
  eval->add_option("dir", e->dir, "run directory")->required();
  eval->add_option("--episodes", e->episodes, "episodes")->capture_default_str()->check(CLI::Range(1, 100000));
  eval->add_option("--seed", e->seed, "seed of the evaluation episodes (default: the run's)");
  eval->callback([e] { run_eval(*e); });
}

}  // namespace curio
