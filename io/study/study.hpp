#pragma once
// Multi-seed studies: a grid of tasks x variants x seeds at one step budget, described by a TOML
// file, run as ordinary curio runs (one run directory each, resumable through curio resume), and
// aggregated with rliable's statistics (algorithms/statistics.hpp) into study.h5, a Markdown
// table and the plots of scripts/plot_study.py.
//
// The study file:
//   [study]
//   name  = "mountaincar-baselines"          # runs go to <file's directory>/<name>/ (or `out`)
//   envs  = ["MountainCarContinuous-v0"]
//   algos = ["sac", "td3", "oac", "sac-bonus"]   # each a variant with the algorithm's defaults
//   seeds = [0, 1, 2, 3, 4]                  # or seeds = 5 for 0..4
//   steps = 50000
//   set   = ["eval.episodes=10"]             # --set overrides of every run
//   [[variant]]                              # more variants (an ablation is a list of them)
//   name = "sac-alpha0.2"; algo = "sac"; set = ["sac.autotune=false", "sac.alpha=0.2"]
//   [report]
//   steps = [5000, 10000, 25000, 50000]      # aggregation steps (default: every evaluation step)
//   last_k = 3                               # evaluations averaged into the "last k" score
//   bootstrap = 2000                         # stratified-bootstrap resamples (>= 2000)
//   seed = 0                                 # of the bootstrap
//   baseline = "sac"                         # P(X > baseline) for every other variant
//   reference_steps = 100000                 # normalise final scores by the published reference at
//                                            # this many steps (default: the budget); tasks without one: none
//   [report.threshold]                       # solved thresholds overriding Gymnasium's
//   "MountainCarContinuous-v0" = 90.0
// A run's directory is <out>/<env>/<variant>/s<seed>, its log <out>/logs/<env>__<variant>__s<seed>.log.
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace curio {

struct StudyVariant {
  std::string name;
  std::string algo;
  std::vector<std::string> sets;  // --set overrides, after the study's own
};

struct StudySpec {
  std::string file;   // the study file
  std::string text;   // its contents (stored in study.h5)
  std::string name;
  std::string out;    // the study directory
  std::vector<std::string> envs;
  std::vector<StudyVariant> variants;
  std::vector<std::int64_t> seeds;
  std::int64_t steps = 0;
  std::vector<std::string> sets;
  std::vector<std::int64_t> report_steps;  // empty: every evaluation step
  int last_k = 3;
  int bootstrap = 2000;
  std::uint64_t bootstrap_seed = 0;
  std::string baseline;                    // empty: the first variant
  std::map<std::string, double> thresholds;
  // normalised scores: 100 (x - random) / (reference - random), the reference Tianshou's SAC at
  // this many steps (0: the budget) where the task has one (envs/registry.hpp), random the mean
  // return of uniform actions over 10 episodes
  std::int64_t reference_steps = 0;
};

// parse and check a study file: unknown keys, envs and algorithms, duplicate variants, bad
// numbers are errors naming the key and the file
StudySpec load_study(const std::string& path);

struct StudyRun {
  std::string env, variant, algo;
  std::int64_t seed = 0;
  std::string dir, log;
  std::vector<std::string> sets;  // every --set of the run
};
// every variant's configuration on every task resolved as its runs will start and checked with the
// run's schema, task and visitation plane (load_study does this); with `memory`, also whether a run
// fits in this machine's memory (before runs start here). Throws curio::Error naming the variant.
void check_run_configs(const StudySpec& s, bool memory);
std::vector<StudyRun> study_runs(const StudySpec& s);

enum class RunState { kNew, kPartial, kDone, kBusy };  // busy: another process holds its lock
struct RunStatus {
  RunState state = RunState::kNew;
  std::int64_t steps = 0;  // env steps logged so far (progress.csv)
  long holder = 0;         // pid holding the run's lock (busy)
  bool archived = false;   // done, as an archived copy (no checkpoints)
};
RunStatus run_status(const StudyRun& r, std::int64_t budget);
// where a started run's config.toml differs from the configuration the study would start it with
// now (a default changed between builds, the study file was edited): "key = X in the run, Y now"
// per key its results depend on (every key but thread counts, checkpointing, I/O and replay
// snapshots; of the algorithms' sections only its own algorithm's). Empty when it has no
// config.toml yet or nothing differs. A key the run's file lacks (it predates the key) reads as
// its default, as `curio resume` reads it.
std::vector<std::string> run_config_drift(const StudyRun& r, std::int64_t budget);
const char* state_name(RunState s);

// The archive of a study's finished runs (`curio study FILE --archive DIR`, which adds each run
// as it finishes and every run finished before): for each finished
// run, DIR/<env>/<variant>/s<seed>/ gets its config.toml, a compact copy of its curves.h5
// (write_curves) and, last, `archived.toml` naming the budget it finished. No checkpoints, no
// policy.h5: tens of kilobytes a run, small enough to commit, so a study spread over machines
// whose disks do not survive keeps what it finished. A run directory holding archived.toml is a
// finished run to run_status (at its budget; another budget is an error naming both), so
// `--report --out DIR` aggregates the archive itself and a study continued from it (its runs
// copied in by import_archive, or `cp -r DIR WORK`) runs only what is missing. Runs already in
// the archive are left as they are. archive_run: one run, true when it was added; archive_study:
// every run of the study, returns how many were added.
inline constexpr const char* kArchiveMarker = "archived.toml";
bool archive_run(const StudySpec& s, const StudyRun& r, const std::string& dest);
// the other way: every run archived in `dest` whose directory under s.out does not exist yet is
// copied there (as an archived run); returns how many. `curio study --archive DIR` starts with it,
// so a study continues on a fresh machine from its archive alone.
int import_archive(const StudySpec& s, const std::string& dest);
int archive_study(const StudySpec& s, const std::string& dest);

// aggregate the finished runs into <out>/study.h5 and <out>/results.md; returns the Markdown
std::string write_study_report(const StudySpec& s);

}  // namespace curio
