// Multi-seed statistics against hand-computed values on small fixed samples, and the bootstrap
// interval's coverage on synthetic studies.
#include <doctest/doctest.h>

#include <cmath>
#include <vector>

#include "algorithms/statistics.hpp"
#include "engine/rng.hpp"

using namespace curio;

TEST_CASE("IQM, median, mean, quantiles and the optimality gap on fixed samples") {
  CHECK(iqm_of({1, 2, 3, 4, 5}) == 3.0);               // floor(5/4) = 1 dropped at each end
  CHECK(iqm_of({8, 1, 7, 2, 6, 3, 5, 4}) == 4.5);      // 2 dropped at each end: mean of 3..6
  CHECK(iqm_of({10, 1, 100, 2}) == 6.0);               // 1 dropped at each end: (2 + 10) / 2
  CHECK(iqm_of({4, 9, 2}) == 5.0);                     // fewer than 4 runs: nothing dropped
  CHECK(median_of({3, 1, 2, 10}) == 2.5);
  CHECK(mean_of({1, 2, 6}) == 3.0);
  CHECK(quantile_sorted({0, 10}, 0.25) == 2.5);
  CHECK(quantile_sorted({1, 2, 3, 4, 5}, 0.975) == doctest::Approx(4.9));
  CHECK(optimality_gap_of({0.5, 1.2, 0.8}, 1.0) == doctest::Approx((0.5 + 0 + 0.2) / 3));
  CHECK(std::isnan(iqm_of({})));
}

TEST_CASE("stratified bootstrap: hand-enumerable cases, reproducible draws, stratification by task") {
  // one task with runs {0, 1}: resampled means are 0, 1/2, 1/2, 1 with probability 1/4 each, so
  // the 2.5th and 97.5th percentiles of many draws are 0 and 1
  const Interval m = bootstrap_interval({{0.0, 1.0}}, mean_of, 4000, 7);
  CHECK(m.point == 0.5);
  CHECK(m.lo == 0.0);
  CHECK(m.hi == 1.0);
  // the same seed gives the same interval; identical runs give a zero-width one
  const ScoreMatrix s = {{1, 5, 2, 8, 3, 9, 4}, {20, 22, 25, 21}};
  const Interval a = bootstrap_interval(s, iqm_of, 2000, 3), b = bootstrap_interval(s, iqm_of, 2000, 3);
  CHECK(a.lo == b.lo);
  CHECK(a.hi == b.hi);
  CHECK(a.lo <= a.point);
  CHECK(a.point <= a.hi);
  const Interval flat = bootstrap_interval({{2, 2, 2}}, iqm_of, 500, 1);
  CHECK(flat.lo == 2.0);
  CHECK(flat.hi == 2.0);
  // stratified: every resample keeps each task's run count, so a task with a single run always
  // contributes its one value: {{0}, {10, 10}} pooled is always {0, 10, 10}
  const Interval strat = bootstrap_interval({{0.0}, {10.0, 10.0}}, mean_of, 300, 2);
  CHECK(strat.lo == doctest::Approx(20.0 / 3));
  CHECK(strat.hi == doctest::Approx(20.0 / 3));
}

TEST_CASE("probability of improvement: Mann-Whitney per task, averaged over tasks") {
  CHECK(probability_of_improvement({{1, 2, 3}}, {{0, 0, 0}}, 200, 1).point == 1.0);
  CHECK(probability_of_improvement({{1, 1}}, {{1, 1}}, 200, 1).point == 0.5);
  CHECK(probability_of_improvement({{1, 3}}, {{2}}, 200, 1).point == 0.5);
  // two tasks: 1 on the first, 0 on the second
  const Interval p = probability_of_improvement({{5, 6}, {0}}, {{1, 2}, {3}}, 500, 1);
  CHECK(p.point == 0.5);
  CHECK(p.lo == 0.5);
  CHECK(p.hi == 0.5);
}

TEST_CASE("the 95% IQM interval covers the true value in about 95% of 1000 simulated studies") {
  // 1000 studies of 20 seeds each from N(3, 2^2), whose IQM (trimmed mean) is its mean, 3
  Rng rng(99, StreamPurpose::kLearner, 0);
  int covered = 0;
  const int studies = 1000;
  for (int k = 0; k < studies; ++k) {
    std::vector<double> runs(20);
    for (double& x : runs) x = 3.0 + 2.0 * rng.normal();
    const Interval i = bootstrap_interval({runs}, iqm_of, 1000, static_cast<std::uint64_t>(k));
    covered += i.lo <= 3.0 && 3.0 <= i.hi;
  }
  const double coverage = static_cast<double>(covered) / studies;
  MESSAGE("coverage of the 95% percentile-bootstrap IQM interval, 20 seeds: " << coverage);
  // the percentile bootstrap is known to under-cover slightly with few runs; 1000 studies give a
  // binomial standard error of 0.007
  CHECK(coverage > 0.91);
  CHECK(coverage < 0.98);
}
