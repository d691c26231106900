#pragma once
// A study's report in two steps: compute_study_report aggregates the finished runs into a plain
// structure (no file is written), then write_study_h5 and study_markdown present it — study.h5
// (every run's curve and every aggregate, read by h5py and scripts/plot_study.py) and results.md
// (the tables). write_study_report (study.hpp) does both and publishes each file atomically.
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "algorithms/statistics.hpp"
#include "io/study/study.hpp"

namespace curio {

// one finished run's series, as curves.h5 holds them
struct RunCurves {
  std::int64_t seed = 0;
  std::vector<std::int64_t> eval_steps;
  std::vector<double> eval;             // eval/return_mean at eval_steps
  std::vector<std::int64_t> log_steps;
  std::vector<double> coverage;         // explore/coverage at log_steps (empty without visitation)
  double first_goal = std::numeric_limits<double>::quiet_NaN();  // explore/first_goal_step at the end (NaN: never, or none)
};

// normalised final scores against a published reference: 100 (x - random) / (reference - random)
struct NormalisedScores {
  std::vector<double> finals;  // one per run with a finite final score
  Interval iqm;
  int above_reference = 0;     // runs whose final score is at least the reference mean
};

// one variant on one task; with no finished run only `name` is set
struct VariantReport {
  std::string name;
  std::vector<RunCurves> runs;          // the finished runs, in seed order
  std::vector<double> finals;           // each run's final evaluation (NaN where it has none)
  std::vector<double> last_k;           // each run's mean of its last k evaluations
  int solved = 0;                       // runs with final >= threshold
  int reached_goal = 0;                 // runs with a first goal step
  std::vector<double> goal_steps;       // their first goal steps
  Interval final_iqm, last_k_iqm;
  // at each report step, over the runs
  std::vector<double> mean, median, iqm, iqm_lo, iqm_hi;
  bool coverage = false;                // the runs log explore/coverage
  std::vector<double> coverage_iqm;     // at each report step (when `coverage`)
  std::optional<Interval> poi;          // P(final > baseline's final); none for the baseline
  std::optional<NormalisedScores> normalised;
};

// the published reference of a task at the study's reference step count
struct ReferenceRow {
  std::int64_t steps = 0;
  double mean = 0, std = 0;               // Tianshou's SAC
  std::optional<double> td3_mean, td3_std;  // Tianshou's TD3, where published
  double random_return = 0;               // uniform actions, 10 episodes
};

struct TaskReport {
  std::string env;
  double threshold = std::numeric_limits<double>::quiet_NaN();  // solved threshold (NaN: none)
  bool goal_task = false;                 // TaskInfo: termination or a positive reward is the goal
  std::vector<std::int64_t> steps;        // the aggregation steps
  std::vector<VariantReport> variants;    // in the study's order
  std::optional<ReferenceRow> reference;
};

struct StudyReport {
  int runs_done = 0;
  int runs_total = 0;
  std::vector<TaskReport> tasks;          // in the study's order
};

StudyReport compute_study_report(const StudySpec& s);
// study.h5's content, written into the (new) file `path`
void write_study_h5(const StudySpec& s, const StudyReport& r, const std::string& path);
std::string study_markdown(const StudySpec& s, const StudyReport& r);

}  // namespace curio
