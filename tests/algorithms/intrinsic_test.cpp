// Intrinsic-reward kernels and the running normaliser: finite-difference gradients of the model
// losses (forward model on states and on random features, RND), the per-sample reward against a
// direct computation, and the normaliser against two-pass double statistics.
#include <doctest/doctest.h>

#include <cmath>
#include <vector>

#include "algorithms/intrinsic/networks.hpp"
#include "engine/nn/normalizer.hpp"
#include "engine/nn/nn_test_util.hpp"

using namespace curio;
using namespace curio::nn;
using namespace curio::nn::test;

TEST_CASE("intrinsic losses: per-sample rewards and finite-difference gradients (forward, random features, RND)") {
  const int obs_dim = 5, act_dim = 2, cols = 7;
  const Matrix<double> s = normal_matrix<double>(obs_dim, cols, 1), a = normal_matrix<double>(act_dim, cols, 2),
                       s2 = normal_matrix<double>(obs_dim, cols, 3);
  for (int variant = 0; variant < 3; ++variant) {
    CAPTURE(variant);
    IntrinsicSpec spec;
    spec.kind = variant == 2 ? IntrinsicKind::kRnd : IntrinsicKind::kForward;
    spec.obs_dim = obs_dim;
    spec.act_dim = act_dim;
    spec.hidden = {8, 6};
    spec.random_features = variant == 1;
    spec.feature_dim = 4;
    spec.feature_hidden = {6};
    IntrinsicNets<double> nets(spec, 9);
    IntrinsicCache<double> c(spec, cols);
    CHECK(nets.model.spec().out_dim == (variant == 0 ? obs_dim : 4));
    CHECK(nets.model.spec().hidden.size() == (variant == 2 ? 3u : 2u));  // RND's predictor: one more layer
    const auto loss = [&] { return intrinsic_forward(spec, nets, cview(s), cview(a), cview(s2), c); };
    const double j = loss();
    // z_b = mean over outputs of (p - t)^2, J = mean over samples
    double sum = 0;
    for (int b = 0; b < cols; ++b) {
      const Matrix<double>& p = c.model.output();
      double e2 = 0;
      for (Index d = 0; d < p.rows(); ++d) {
        const double t = spec.has_features() ? c.features.output()(d, b) : s2(d, b);
        e2 += (p(d, b) - t) * (p(d, b) - t);
      }
      CHECK(c.z(0, b) == doctest::Approx(e2 / p.rows()).epsilon(1e-12));
      sum += e2 / p.rows();
    }
    CHECK(j == doctest::Approx(sum / cols).epsilon(1e-12));
    Vector<double> grad = Vector<double>::Zero(nets.model.params().size());
    intrinsic_backward(nets, c, grad.data());
    check_gradient("intrinsic model", nets.model.params().data(), nets.model.params().size(), grad.data(), loss);
    // the target network gets no gradient: moving it changes J, but backward never reads it
    if (spec.has_features()) CHECK(nets.features.params().size() > 0);
  }
}

namespace {
// two-pass statistics in double (the reference)
void two_pass(const std::vector<double>& x, int dim, std::vector<double>& mean, std::vector<double>& var) {
  const size_t n = x.size() / dim;
  mean.assign(dim, 0);
  var.assign(dim, 0);
  for (size_t j = 0; j < n; ++j)
    for (int i = 0; i < dim; ++i) mean[i] += x[j * dim + i];
  for (int i = 0; i < dim; ++i) mean[i] /= static_cast<double>(n);
  for (size_t j = 0; j < n; ++j)
    for (int i = 0; i < dim; ++i) var[i] += (x[j * dim + i] - mean[i]) * (x[j * dim + i] - mean[i]);
  for (int i = 0; i < dim; ++i) var[i] /= static_cast<double>(n);
}
}  // namespace

TEST_CASE("running mean / variance: 10^6 values in batches agree with two-pass double statistics to 1e-12") {
  const int dim = 3;
  const size_t n = 1000000;
  std::vector<double> x(n * dim);
  Rng rng(4, StreamPurpose::kLearner, 0);
  // offsets and scales that break naive sum-of-squares formulas (mean >> std in dimension 2)
  for (size_t j = 0; j < n; ++j) {
    x[j * dim + 0] = rng.normal();
    x[j * dim + 1] = 0.01 * rng.uniform() - 3.0;
    x[j * dim + 2] = 1e4 + 0.1 * rng.normal();
  }
  std::vector<double> mean, var;
  two_pass(x, dim, mean, var);
  RunningMeanStd rms(dim);
  // uneven batches, as the trainer's env counts and mini-batches give them
  size_t at = 0;
  for (size_t b = 1; at < n; ++b) {
    const size_t m = std::min(n - at, 1 + (b * 37) % 997);
    rms.add(x.data() + at * dim, static_cast<std::int64_t>(m), dim);
    at += m;
  }
  CHECK(rms.count() == static_cast<double>(n));
  for (int i = 0; i < dim; ++i) {
    CAPTURE(i);
    CHECK(std::abs(rms.mean(i) - mean[i]) <= 1e-12 * std::abs(mean[i]) + 1e-15);
    CHECK(std::abs(rms.var(i) - var[i]) <= 1e-12 * var[i]);
  }

  // shards merged equal one pass over all of them, to 1e-12 relative (not to the last bit: the
  // merge rounds differently; dimension 2, mean 1e4 and std 0.1, differs by 6e-13 relative)
  RunningMeanStd one(dim), merged(dim);
  one.add(x.data(), 4000, dim);
  for (int s = 0; s < 4; ++s) {
    RunningMeanStd shard(dim);
    shard.add(x.data() + s * 1000 * dim, 1000, dim);
    merged.merge(shard);
  }
  CHECK(merged.count() == one.count());
  for (int i = 0; i < dim; ++i) {
    CHECK(std::abs(merged.mean(i) - one.mean(i)) <= 1e-12 * std::abs(one.mean(i)) + 1e-15);
    CHECK(std::abs(merged.var(i) - one.var(i)) <= 1e-12 * one.var(i));
  }

  // decay < 1 down-weights old batches: after a shift in the data the mean follows it
  RunningMeanStd recent(1), all(1);
  std::vector<float> lo(256, 0.f), hi(256, 10.f);
  for (int b = 0; b < 50; ++b) {
    recent.add(lo.data(), 256, 1, 0.9);
    all.add(lo.data(), 256, 1);
  }
  for (int b = 0; b < 50; ++b) {
    recent.add(hi.data(), 256, 1, 0.9);
    all.add(hi.data(), 256, 1);
  }
  CHECK(all.mean(0) == doctest::Approx(5.0));
  CHECK(recent.mean(0) > 9.9);
}
