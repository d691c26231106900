// `curio train`, `curio resume` and `curio eval`: the driver around algorithms' Trainer —
// configuration, the run directory (config.toml, progress.csv, curves.h5, policy.h5,
// checkpoints/), progress on the terminal, and a clean stop on SIGINT / SIGTERM that writes a
// checkpoint and exits with 128 + the signal number.
#include <CLI/CLI.hpp>
#include <mujoco/mujoco.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "algorithms/registry.hpp"
#include "algorithms/trainer.hpp"
#include "engine/error.hpp"
#include "envs/registry.hpp"
#include "io/files/agent_file.hpp"
#include "io/files/atomic_file.hpp"
#include "io/files/checkpoint.hpp"
#include "io/files/replay_file.hpp"
#include "io/files/run_lock.hpp"
#include "io/cli/commands.hpp"
#include "io/config/config.hpp"
#include "io/files/curves.hpp"
#include "io/files/progress.hpp"
#include "io/config/train_config.hpp"

namespace curio {
namespace {

volatile std::sig_atomic_t g_stop = 0;
volatile std::sig_atomic_t g_stop_signal = 0;
void on_signal(int sig) {
  g_stop = 1;
  g_stop_signal = sig;
}

struct TrainOptions {
  std::string config_file;
  std::string out;
  std::optional<std::string> env, algo;
  std::optional<std::int64_t> steps, seed, envs, threads;
  std::vector<std::string> sets;
  bool print_config = false;
  bool markdown = false;  // with print_config: the schema as docs/config.md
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

// the run directory's files while a trainer runs: progress.csv, curves.h5, policy.h5,
// checkpoints, and the curve rows so far (which every checkpoint stores)
struct RunDriver {
  std::filesystem::path dir;
  RunSetup run;  // the trainer's configuration, the outputs, the task, the visitation plane
  std::string config_text;
  std::vector<LogRow> rows;  // every row emitted so far
  std::optional<ProgressCsv> progress;
  std::optional<CurveWriter> curves;
  std::optional<CheckpointDir> checkpoints;

  std::string file(const char* name) const { return (dir / name).string(); }

  ReplaySnapshotInfo snapshot_info(Trainer& trainer) const {
    ReplaySnapshotInfo info;
    info.env_id = run.env();
    info.algo = run.trainer.agent.algo;
    info.env_steps = trainer.env_steps();
    info.n_env = run.trainer.n_env;
    info.config_text = config_text;
    info.mujoco_version = std::to_string(mj_version());
    return info;
  }

  void open_files(const std::vector<std::string>& names) {
    progress.emplace(ProgressCsv::create(file("progress.csv"), names));
    h5::RootStamp stamp;
    stamp.format = "curio.curves";
    stamp.mujoco_version = std::to_string(mj_version());
    stamp.config = config_text;
    std::optional<CurveGrid> grid;
    if (run.visitation.enabled) {
      grid = CurveGrid{run.visitation.bins, run.visitation.bins, run.visitation.x,    run.visitation.y,
                       run.visitation.x_lo, run.visitation.x_hi, run.visitation.y_lo, run.visitation.y_hi};
      if (run.visitation.derive) grid->x_label = run.visitation.x_name, grid->y_label = run.visitation.y_name;
    }
    curves.emplace(CurveWriter::create(file("curves.h5"), names, stamp, {}, grid));
  }

  void append(const LogRow& row) {
    if (!progress) {
      // the files are created with the first row's columns (the same names every row)
      std::vector<std::string> names;
      for (const auto& [k, v] : row.values) names.push_back(k);
      open_files(names);
    }
    ProgressRow pr;
    CurveRow cr;
    for (const auto& [k, v] : row.values) {
      pr[k] = v;
      cr[k] = v;
    }
    progress->append(pr);
    curves->append(row.step, cr, row.visitation);
  }

  // a resumed run: progress.csv and curves.h5 are rewritten from the checkpoint's rows, so they
  // continue without duplicate or missing rows whatever the kill left in them
  void restore_rows(std::vector<LogRow> saved) {
    rows = std::move(saved);
    progress.reset();
    curves.reset();
    std::error_code ec;
    std::filesystem::remove(file("progress.csv"), ec);
    std::filesystem::remove(file("curves.h5"), ec);
    for (const LogRow& r : rows) append(r);
  }

  void write_rows(Trainer& trainer) {
    LogRow row;
    while (trainer.pop_row(row)) {
      bool evaluated = false;
      for (const auto& [k, v] : row.values)
        if (k == "eval/return_mean" && !std::isnan(v)) evaluated = true;
      append(row);
      rows.push_back(std::move(row));
      // the policy is saved with every evaluation (the one `curio eval` finds is the latest)
      if (evaluated) save_agent(trainer.agent(), file("policy.h5"), config_text, run.env());
    }
  }

  // train to the budget or to a signal; checkpoints every interval, at the end and on a stop. A
  // file that cannot be written because of the storage (full, read-only, over a size limit) ends
  // the run with one line naming the file, the problem, the free space, the newest intact
  // checkpoint and how to continue
  void drive(Trainer& trainer) {
    try {
      run_loop(trainer);
    } catch (const std::exception& e) {
      const std::string problem = storage_problem(e.what());
      const std::string text = e.what();
      if (problem.empty() || text.starts_with("checkpoint ")) throw;  // checkpoints say it themselves
      std::string file = text.starts_with("file ") ? text.substr(5, text.find(':') - 5) : std::string("a file of the run");
      const std::string free_text = free_space_note(dir.string());
      const std::vector<std::string> intact = CheckpointDir(dir.string(), run.outputs.checkpoint_keep).candidates();
      throw Error("could not write " + file + ": " + problem + free_text +
                  (intact.empty() ? std::string("; the run has no checkpoint yet")
                                  : "; the newest intact checkpoint is " + intact.front()) +
                  "; once the problem is fixed, `curio resume " + dir.string() + "` continues the run");
    }
  }

  void run_loop(Trainer& trainer) {
    // HDF5 reads HDF5_USE_FILE_LOCKING at every file open: the one switch for all of the run's files
    if (run.outputs.file_locking != "auto") ::setenv("HDF5_USE_FILE_LOCKING", run.outputs.file_locking == "on" ? "TRUE" : "FALSE", 1);
    checkpoints.emplace(dir.string(), run.outputs.checkpoint_keep);
    const std::int64_t every = run.outputs.checkpoint_interval;
    std::int64_t next_ckpt = every > 0 ? (trainer.env_steps() / every + 1) * every : -1;
    using Clock = std::chrono::steady_clock;
    const auto period = std::chrono::duration<double>(60.0 * run.outputs.checkpoint_minutes);
    auto last_ckpt_time = Clock::now();
    ProgressLine line(run.trainer.total_steps);
    g_stop = 0;
    std::signal(SIGINT, on_signal);
    std::signal(SIGTERM, on_signal);
    while (!trainer.done() && !g_stop) {
      trainer.step();
      write_rows(trainer);
      const bool by_steps = next_ckpt > 0 && trainer.env_steps() >= next_ckpt;
      const bool by_time = run.outputs.checkpoint_minutes > 0 && Clock::now() - last_ckpt_time >= period;
      if ((by_steps || by_time) && !trainer.done()) {
        trainer.drain();  // (the asynchronous pool: every env back in the loop's hands first)
        write_rows(trainer);
        checkpoints->publish(trainer, config_text, rows);
        last_ckpt_time = Clock::now();
        while (next_ckpt > 0 && next_ckpt <= trainer.env_steps()) next_ckpt += every;
      }
      const double sps = trainer.timing().total > 0 ? trainer.env_steps() / trainer.timing().total : 0;
      line.update(trainer.env_steps(), sps,
                  trainer.has_eval() ? std::optional<double>(trainer.last_eval().mean) : std::nullopt);
    }
    trainer.drain();
    line.finish();
    write_rows(trainer);
    save_agent(trainer.agent(), file("policy.h5"), config_text, run.env());
    const std::string last = checkpoints->publish(trainer, config_text, rows);
    if (run.outputs.replay_snapshot) {
      const std::string snap = file(("replay-" + std::to_string(trainer.env_steps()) + ".h5").c_str());
      write_replay_snapshot(trainer.replay(), snap, snapshot_info(trainer));
      std::printf("  replay snapshot: %s\n", snap.c_str());
    }
    std::signal(SIGINT, SIG_DFL);
    std::signal(SIGTERM, SIG_DFL);
    const LoopTiming& t = trainer.timing();
    if (g_stop)
      std::fprintf(stderr, "curio train: stopped by signal at step %lld; checkpoint %s written (continue with `curio resume %s`)\n",
                   static_cast<long long>(trainer.env_steps()), last.c_str(), dir.c_str());
    std::printf("run: %s\n  curves: %s\n  progress: %s\n  policy: %s\n  checkpoint: %s\n", dir.c_str(),
                file("curves.h5").c_str(), file("progress.csv").c_str(), file("policy.h5").c_str(), last.c_str());
    if (trainer.has_eval()) {
      // the step of the last row with an evaluation (a stop by signal comes between two)
      std::int64_t eval_step = trainer.env_steps();
      for (auto r = rows.rbegin(); r != rows.rend(); ++r) {
        const auto v = std::find_if(r->values.begin(), r->values.end(),
                                    [](const auto& kv) { return kv.first == "eval/return_mean"; });
        if (v != r->values.end() && std::isfinite(v->second)) {
          eval_step = r->step;
          break;
        }
      }
      std::printf("  last evaluation at step %lld: return %.2f +- %.2f over %d episodes\n",
                  static_cast<long long>(eval_step), trainer.last_eval().mean, trainer.last_eval().std,
                  run.trainer.eval_episodes);
    }
    std::printf("  time: %.1f s (env %.1f, act %.1f, update %.1f, eval %.1f, other %.1f)\n", t.total, t.env, t.act,
                t.update, t.eval, t.total - t.env - t.act - t.update - t.eval);
    if (curves) curves->close();
    if (progress) progress->close();
  }
};

// docs/config.md: the configuration reference, generated from the schema (a test keeps the
// checked-in file equal to this output)
std::string config_reference_markdown(const Config& cfg) {
  return "# Configuration reference\n\n"
         "Every key of a run's `config.toml`, generated from the schema by `curio train --print-config "
         "--markdown` (tests/io/train_cli_test.cpp checks that this file is current). Set keys in a file "
         "(`--config FILE`, the output of `curio train --print-config`) or on the command line "
         "(`--set section.key=value`); each algorithm reads its own section.\n" +
         cfg.to_markdown();
}

void run_train(const TrainOptions& o) {
  const Config cfg = resolve(o);
  if (o.print_config) {
    if (o.markdown) {
      std::fputs(config_reference_markdown(cfg).c_str(), stdout);
      return;
    }
    std::fputs(cfg.to_toml().c_str(), stdout);
    return;
  }
  if (o.out.empty()) throw Error("curio train: --out DIR is required (the run directory)");
  RunDriver d;
  d.run = build_run(cfg);  // rejects unknown ids, parameters and planes first
  check_run_memory(d.run.trainer, d.run.task->info());  // before anything is allocated or created

  // the run directory: refuse to overwrite another run
  namespace fs = std::filesystem;
  d.dir = fs::path(o.out);
  std::error_code out_ec;
  if (fs::exists(d.dir, out_ec) && !fs::is_directory(d.dir, out_ec))
    throw Error("--out " + o.out + " is not a directory (a file of that name exists); choose another --out");
  if (fs::exists(d.dir / "progress.csv") || fs::exists(d.dir / "curves.h5") || fs::exists(d.dir / "checkpoints"))
    throw Error("run directory " + o.out + " already holds a run (progress.csv / curves.h5 / checkpoints); choose another --out"
                " or continue it with `curio resume " + o.out + "`");
  fs::create_directories(d.dir);
  const RunLock lock(d.dir.string());  // held to the end of the run
  if (fs::exists(d.dir / "progress.csv") || fs::exists(d.dir / "checkpoints"))  // started meanwhile
    throw Error("run directory " + o.out + " already holds a run; continue it with `curio resume " + o.out + "`");
  d.config_text = cfg.to_toml();
  // never overwrite a file curio did not write: a config.toml here is only replaced when it is this
  // run's own (a start killed before its first row, begun again)
  if (fs::exists(d.dir / "config.toml") && read_regular_file(d.file("config.toml"), "--out's config.toml") != d.config_text)
    throw Error("--out " + o.out + " holds a config.toml that is not this run's (and no run); curio does not "
                "overwrite it: choose another --out");
  write_text(d.file("config.toml"), d.config_text);
  Trainer trainer(d.run.trainer, d.run.task);
  d.drive(trainer);
  if (g_stop) std::exit(128 + g_stop_signal);
}

// an existing run directory: its driver, with the run built from its config.toml
struct ExistingRun {
  RunDriver d;
};

ExistingRun open_run(const std::string& run_dir, std::optional<std::int64_t> threads = std::nullopt) {
  namespace fs = std::filesystem;
  const std::string cfg_path = (fs::path(run_dir) / "config.toml").string();
  if (!fs::exists(cfg_path)) throw Error("run directory " + run_dir + " has no config.toml (not a curio run)");
  ConfigSources src;
  src.file = cfg_path;
  if (threads) {  // results do not depend on thread counts, so a run may continue with others
    src.flags.emplace_back("run.threads", *threads);
    src.flags.emplace_back("run.learner_threads", *threads);
  }
  const Config cfg = resolve_config(train_schema(), src);
  ExistingRun r;
  r.d.dir = fs::path(run_dir);
  r.d.run = build_run(cfg);
  r.d.config_text = cfg.to_toml();
  return r;
}

// a trainer restored from the newest checkpoint of the run that passes every check (damaged ones
// are reported on stderr and skipped), with the curve rows it holds; null when the run has no
// checkpoint at all. Throws when there are checkpoints but none is usable.
std::unique_ptr<Trainer> load_latest(ExistingRun& r, const char* command, std::vector<LogRow>& rows) {
  const CheckpointDir ck(r.d.dir.string(), r.d.run.outputs.checkpoint_keep);
  std::string reasons;
  for (const std::string& path : ck.candidates()) {
    auto trainer = std::make_unique<Trainer>(r.d.run.trainer, r.d.run.task);
    try {
      rows = read_checkpoint(path, *trainer, r.d.config_text);
    } catch (const Error& e) {
      std::fprintf(stderr, "curio %s: skipping %s: %s\n", command, path.c_str(), e.what());
      reasons += std::string("\n  ") + e.what();
      continue;
    }
    std::fprintf(stderr, "curio %s: loaded %s (step %lld)\n", command, path.c_str(),
                 static_cast<long long>(trainer->env_steps()));
    return trainer;
  }
  if (!reasons.empty()) throw Error("run directory " + r.d.dir.string() + " has no usable checkpoint:" + reasons);
  return nullptr;
}

struct ResumeOptions {
  std::string dir;
  std::optional<std::int64_t> threads;
};

void run_resume(const ResumeOptions& o) {
  ExistingRun r = open_run(o.dir, o.threads);
  const RunLock lock(o.dir);  // held to the end of the run
  RunDriver& d = r.d;
  const CheckpointDir ck(o.dir, d.run.outputs.checkpoint_keep);
  if (const int n = ck.remove_leftovers(); n > 0)
    std::fprintf(stderr, "curio resume: removed %d unfinished checkpoint file(s) left by a killed writer\n", n);
  std::vector<LogRow> rows;
  if (auto trainer = load_latest(r, "resume", rows)) {
    d.restore_rows(std::move(rows));
    std::fprintf(stderr, "curio resume: continuing %s from step %lld to %lld\n", o.dir.c_str(),
                 static_cast<long long>(trainer->env_steps()), static_cast<long long>(d.run.trainer.total_steps));
    d.drive(*trainer);
    if (g_stop) std::exit(128 + g_stop_signal);
    return;
  }
  // killed before its first checkpoint: nothing to continue from, so the run starts again
  std::fprintf(stderr, "curio resume: %s has no checkpoint yet; starting the run again from step 0\n", o.dir.c_str());
  d.restore_rows({});
  Trainer trainer(d.run.trainer, d.run.task);
  d.drive(trainer);
  if (g_stop) std::exit(128 + g_stop_signal);
}

struct ExportOptions {
  std::string dir, out;
};

void run_export_replay(const ExportOptions& o) {
  ExistingRun r = open_run(o.dir);
  std::vector<LogRow> rows;
  auto trainer = load_latest(r, "export-replay", rows);
  if (!trainer) throw Error("run directory " + o.dir + " has no checkpoint to export the replay buffer from");
  write_replay_snapshot(trainer->replay(), o.out, r.d.snapshot_info(*trainer));
  std::printf("replay snapshot: %s (%lld transitions, step %lld)\n", o.out.c_str(),
              static_cast<long long>(trainer->replay().size()), static_cast<long long>(trainer->env_steps()));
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
  RunSetup run = build_run(cfg);
  TrainerConfig& tc = run.trainer;
  tc.eval_episodes = o.episodes;
  tc.buffer_capacity = tc.agent.batch_size;  // evaluation needs no replay memory
  Trainer trainer(tc, run.task);
  const std::string policy = (dir / "policy.h5").string();
  if (!fs::exists(policy)) throw Error("run directory " + o.dir + " has no policy.h5");
  load_agent(trainer.agent(), policy, run.env());
  const EvalResult r = trainer.evaluate();
  std::printf("{\"env\":\"%s\",\"algo\":\"%s\",\"episodes\":%d,\"return_mean\":%.4f,\"return_std\":%.4f,\"updates\":%lld}\n",
              run.env().c_str(), tc.agent.algo.c_str(), o.episodes, r.mean, r.std,
              static_cast<long long>(trainer.agent().updates()));
}

}  // namespace

void add_train_commands(CLI::App& app) {
  auto o = std::make_shared<TrainOptions>();
  auto* train = app.add_subcommand("train", "train an agent; writes config.toml, progress.csv, curves.h5, policy.h5 to --out");
  train->add_option("--config", o->config_file, "TOML configuration file (see --print-config for every key)");
  train->add_option("--env", o->env, "task id (env.id)");
  train->add_option("--algo", o->algo, algorithm_choices_text() + " (algo.name)");
  train->add_option("--steps", o->steps, "training budget in env steps (run.steps)");
  train->add_option("--seed", o->seed, "seed (run.seed)");
  train->add_option("--envs", o->envs, "envs in the training pool (env.envs)");
  train->add_option("--threads", o->threads, "threads of the env pools and of the kernels (run.threads, run.learner_threads)");
  train->add_option("--out", o->out, "run directory");
  train->add_option("--set", o->sets, "override any key: section.key=value (repeatable)");
  train->add_flag("--print-config", o->print_config, "print the resolved configuration with its comments and exit");
  train->add_flag("--markdown", o->markdown, "with --print-config: print every key's reference as Markdown (docs/config.md)");
  train->callback([o] { run_train(*o); });

  auto r = std::make_shared<ResumeOptions>();
  auto* resume = app.add_subcommand("resume", "continue a run to its configured budget from its latest good checkpoint");
  resume->add_option("dir", r->dir, "run directory")->required();
  resume->add_option("--threads", r->threads,
                     "continue with this many env-pool and kernel threads (the results do not change)")
      ->check(CLI::Range(1, 1024));
  resume->callback([r] { run_resume(*r); });

  auto x = std::make_shared<ExportOptions>();
  auto* exp = app.add_subcommand("export-replay", "write the replay buffer of a run's latest checkpoint as a D4RL-layout HDF5 file");
  exp->add_option("dir", x->dir, "run directory")->required();
  exp->add_option("--out", x->out, "output file (.h5)")->required();
  exp->callback([x] { run_export_replay(*x); });

  auto e = std::make_shared<EvalOptions>();
  auto* eval = app.add_subcommand("eval", "evaluate the latest policy of a run directory (deterministic policy)");
  eval->add_option("dir", e->dir, "run directory")->required();
  eval->add_option("--episodes", e->episodes, "episodes")->capture_default_str()->check(CLI::Range(1, 100000));
  eval->add_option("--seed", e->seed, "seed of the evaluation episodes (default: the run's)");
  eval->callback([e] { run_eval(*e); });
}

}  // namespace curio
