#pragma once
// Aggregate statistics of multi-seed results, as rliable defines them (Agarwal, Schwarzer, Castro,
// Courville, Bellemare 2021, "Deep Reinforcement Learning at the Edge of the Statistical
// Precipice", NeurIPS). A score matrix is one vector of run scores per task (runs may differ in
// number between tasks); aggregates pool every run of every task.
//
//   IQM           the 25 %-trimmed mean of the pooled scores: floor(n / 4) dropped at each end
//                 (scipy.stats.trim_mean(x, 0.25), which rliable calls)
//   interval      stratified bootstrap: R times, resample each task's runs with replacement
//                 (independently per task), aggregate; the 2.5th and 97.5th percentiles of the R
//                 aggregates (linear interpolation between order statistics, numpy's default)
//   P(X > Y)      per task the Mann-Whitney statistic over all pairs of runs (1 if x > y, 1/2 if
//                 equal), averaged over tasks; its interval resamples X's and Y's runs per task
//   optimality gap  mean of max(gamma - score, 0)
// The bootstrap draws from one seeded stream: the same inputs and seed give the same interval.
#include <cstdint>
#include <functional>
#include <vector>

namespace curio {

using ScoreMatrix = std::vector<std::vector<double>>;  // [task][run]

double mean_of(const std::vector<double>& x);
double median_of(std::vector<double> x);
double iqm_of(std::vector<double> x);
double optimality_gap_of(const std::vector<double>& x, double gamma);
// q in [0, 1] of sorted values, linear interpolation (numpy.percentile's default)
double quantile_sorted(const std::vector<double>& sorted, double q);

std::vector<double> pooled(const ScoreMatrix& m);

struct Interval {
  double point = 0, lo = 0, hi = 0;
};

using Aggregate = std::function<double(const std::vector<double>& pooled_scores)>;

// the aggregate of the pooled scores and its stratified-bootstrap interval at `confidence`
Interval bootstrap_interval(const ScoreMatrix& m, const Aggregate& f, int n_resamples, std::uint64_t seed,
                            double confidence = 0.95);

// P(X > Y) averaged over tasks (x and y have the same tasks), with a stratified-bootstrap interval
Interval probability_of_improvement(const ScoreMatrix& x, const ScoreMatrix& y, int n_resamples, std::uint64_t seed,
                                    double confidence = 0.95);

}  // namespace curio
