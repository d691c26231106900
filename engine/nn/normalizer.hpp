#pragma once
// Running mean and variance per dimension, in double, merged batch by batch with Chan, Golub and
// LeVeque's parallel form (the pairwise update of Welford's algorithm):
//   n = n_a + n_b,  d = mean_b - mean_a,  mean = mean_a + d n_b / n,  M2 = M2_a + M2_b + d^2 n_a n_b / n
// A batch's own mean and M2 are computed in two passes. Optionally older batches are down-weighted
// (decay), for statistics of recent batches. The state is one double vector
// [count, mean (dim), M2 (dim)], so a checkpoint stores and restores it bit for bit.
// Used for the intrinsic models' observation normaliser (clipped whitening, RND / Burda et al.)
// and the intrinsic reward's scale.
#include <cmath>
#include <cstdint>
#include <vector>

namespace curio::nn {

class RunningMeanStd {
 public:
  RunningMeanStd() = default;
  explicit RunningMeanStd(int dim) : dim_(dim), data_(static_cast<size_t>(1 + 2 * dim), 0.0) {}

  int dim() const { return dim_; }
  double count() const { return data_[0]; }
  double mean(int i) const { return data_[static_cast<size_t>(1 + i)]; }
  // population variance M2 / n (0 before any value)
  double var(int i) const { return count() > 0 ? data_[static_cast<size_t>(1 + dim_ + i)] / count() : 0.0; }

  // n samples; sample j's dimension i at x[j * stride + i] (row-major rows: stride = dim). With
  // decay < 1 the statistics so far count as decay times as many samples first (count and M2
  // scaled, the mean kept): an exponentially weighted mean and variance over recent batches
  template <class T>
  void add(const T* x, std::int64_t n, std::int64_t stride, double decay = 1.0) {
    if (n <= 0) return;
    double* a = data_.data();
    if (decay != 1.0) {
      a[0] *= decay;
      for (int i = 0; i < dim_; ++i) a[1 + dim_ + i] *= decay;
    }
    const double nb = static_cast<double>(n), na = a[0], nt = na + nb;
    for (int i = 0; i < dim_; ++i) {
      double s = 0;
      for (std::int64_t j = 0; j < n; ++j) s += static_cast<double>(x[j * stride + i]);
      const double mb = s / nb;
      double m2 = 0;
      for (std::int64_t j = 0; j < n; ++j) {
        const double d = static_cast<double>(x[j * stride + i]) - mb;
        m2 += d * d;
      }
      merge_dim(i, na, nb, nt, mb, m2);
    }
    a[0] = nt;
  }
  // merge another normaliser's statistics (another shard of the data)
  void merge(const RunningMeanStd& o) {
    if (o.count() <= 0) return;
    const double na = count(), nb = o.count(), nt = na + nb;
    for (int i = 0; i < dim_; ++i) merge_dim(i, na, nb, nt, o.mean(i), o.data_[static_cast<size_t>(1 + dim_ + i)]);
    data_[0] = nt;
  }

  // the state as stored: [count, mean, M2]
  std::vector<double>& data() { return data_; }
  const std::vector<double>& data() const { return data_; }

 private:
  void merge_dim(int i, double na, double nb, double nt, double mb, double m2b) {
    double& mean = data_[static_cast<size_t>(1 + i)];
    double& m2 = data_[static_cast<size_t>(1 + dim_ + i)];
    const double d = mb - mean;
    mean += d * nb / nt;
    m2 += m2b + d * d * na * nb / nt;
  }
  int dim_ = 0;
  std::vector<double> data_;
};

}  // namespace curio::nn
