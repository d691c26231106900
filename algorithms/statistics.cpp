#include "algorithms/statistics.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "engine/error.hpp"
#include "engine/rng.hpp"

namespace curio {

double mean_of(const std::vector<double>& x) {
  if (x.empty()) return std::numeric_limits<double>::quiet_NaN();
  double s = 0;
  for (double v : x) s += v;
  return s / static_cast<double>(x.size());
}

double quantile_sorted(const std::vector<double>& s, double q) {
  if (s.empty()) return std::numeric_limits<double>::quiet_NaN();
  const double at = q * static_cast<double>(s.size() - 1);
  const auto i = static_cast<std::size_t>(std::floor(at));
  if (i + 1 >= s.size()) return s.back();
  return s[i] + (at - static_cast<double>(i)) * (s[i + 1] - s[i]);
}

double median_of(std::vector<double> x) {
  std::sort(x.begin(), x.end());
  return quantile_sorted(x, 0.5);
}

double iqm_of(std::vector<double> x) {
  if (x.empty()) return std::numeric_limits<double>::quiet_NaN();
  std::sort(x.begin(), x.end());
  const std::size_t cut = x.size() / 4;
  double s = 0;
  for (std::size_t i = cut; i < x.size() - cut; ++i) s += x[i];
  return s / static_cast<double>(x.size() - 2 * cut);
}

double optimality_gap_of(const std::vector<double>& x, double gamma) {
  std::vector<double> g;
  for (double v : x) g.push_back(std::max(gamma - v, 0.0));
  return mean_of(g);
}

std::vector<double> pooled(const ScoreMatrix& m) {
  std::vector<double> out;
  for (const auto& task : m) out.insert(out.end(), task.begin(), task.end());
  return out;
}

namespace {

void require_runs(const ScoreMatrix& m, const char* what) {
  if (m.empty()) throw Error(std::string(what) + ": no tasks");
  for (const auto& t : m)
    if (t.empty()) throw Error(std::string(what) + ": a task without runs");
}

Interval percentile_interval(double point, std::vector<double> draws, double confidence) {
  std::sort(draws.begin(), draws.end());
  const double a = (1.0 - confidence) / 2.0;
  return {point, quantile_sorted(draws, a), quantile_sorted(draws, 1.0 - a)};
}

// resample each task's runs with replacement into out (same shape)
void resample(const ScoreMatrix& m, Rng& rng, ScoreMatrix& out) {
  out.resize(m.size());
  for (std::size_t t = 0; t < m.size(); ++t) {
    out[t].resize(m[t].size());
    for (auto& v : out[t]) v = m[t][rng.below(m[t].size())];
  }
}

double poi(const ScoreMatrix& x, const ScoreMatrix& y) {
  double sum = 0;
  for (std::size_t t = 0; t < x.size(); ++t) {
    double wins = 0;
    for (double a : x[t])
      for (double b : y[t]) wins += a > b ? 1.0 : a == b ? 0.5 : 0.0;
    sum += wins / static_cast<double>(x[t].size() * y[t].size());
  }
  return sum / static_cast<double>(x.size());
}

}  // namespace

Interval bootstrap_interval(const ScoreMatrix& m, const Aggregate& f, int n_resamples, std::uint64_t seed,
                            double confidence) {
  require_runs(m, "bootstrap");
  Rng rng(seed, StreamPurpose::kEval, 0xb0075);
  std::vector<double> draws;
  draws.reserve(static_cast<std::size_t>(n_resamples));
  ScoreMatrix r;
  for (int k = 0; k < n_resamples; ++k) {
    resample(m, rng, r);
    draws.push_back(f(pooled(r)));
  }
  return percentile_interval(f(pooled(m)), std::move(draws), confidence);
}

Interval probability_of_improvement(const ScoreMatrix& x, const ScoreMatrix& y, int n_resamples, std::uint64_t seed,
                                    double confidence) {
  require_runs(x, "probability of improvement");
  require_runs(y, "probability of improvement");
  if (x.size() != y.size()) throw Error("probability of improvement: the two score matrices have different tasks");
  Rng rng(seed, StreamPurpose::kEval, 0x9015);
  std::vector<double> draws;
  draws.reserve(static_cast<std::size_t>(n_resamples));
  ScoreMatrix rx, ry;
  for (int k = 0; k < n_resamples; ++k) {
    resample(x, rng, rx);
    resample(y, rng, ry);
    draws.push_back(poi(rx, ry));
  }
  return percentile_interval(poi(x, y), std::move(draws), confidence);
}

}  // namespace curio
