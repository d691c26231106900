// Policy heads: finite-difference gradients of the tanh-Gaussian head (action and log pi), of the
// closed-form KL and the sample log-ratio, and of the tanh head; per-sample reference; finite
// log-probabilities at actions +-1 and extreme log-std.
#include <doctest/doctest.h>

#include <cmath>

#include "engine/nn/heads.hpp"
#include "nn_test_util.hpp"

using namespace curio;
using namespace curio::nn;
using namespace curio::nn::test;

namespace {

SquashSpec<double> scaled_spec(int act_dim) {
  SquashSpec<double> sq = SquashSpec<double>::unit(act_dim);
  for (int j = 0; j < act_dim; ++j) {
    sq.scale(j) = 0.5 + 0.7 * j;
    sq.bias(j) = 0.1 * j - 0.2;
  }
  return sq;
}

}  // namespace

TEST_CASE("tanh-Gaussian head: gradients of action and log pi (double)") {
  const int act_dim = 3, n_cols = 5;
  const SquashSpec<double> sq = scaled_spec(act_dim);
  Matrix<double> raw = random_matrix<double>(2 * act_dim, n_cols, 11, -1.5, 1.5);
  const Matrix<double> noise = normal_matrix<double>(act_dim, n_cols, 12);
  const Matrix<double> wa = random_matrix<double>(act_dim, n_cols, 13);
  const Matrix<double> wl = random_matrix<double>(1, n_cols, 14);
  TanhGaussianCache<double> c(act_dim, n_cols);
  const auto loss = [&] {
    tanh_gaussian_forward(sq, cview(raw), view(noise), c);
    return (wa.array() * c.action.array()).sum() + (wl.array() * c.log_prob.array()).sum();
  };
  loss();
  c.zero_grads();
  c.g_action = wa;
  c.g_log_prob = wl;
  tanh_gaussian_backward(sq, c);
  const Matrix<double> g = c.grad_raw;
  check_gradient("raw", raw.data(), raw.size(), g.data(), loss);
}

TEST_CASE("tanh-Gaussian head equals the per-sample textbook formulas") {
  const int act_dim = 4, n_cols = 9;
  const SquashSpec<double> sq = scaled_spec(act_dim);
  const Matrix<double> raw = random_matrix<double>(2 * act_dim, n_cols, 21, -2, 2);
  const Matrix<double> noise = normal_matrix<double>(act_dim, n_cols, 22);
  TanhGaussianCache<double> c(act_dim, n_cols);
  tanh_gaussian_forward(sq, view(raw), view(noise), c);
  for (int j = 0; j < n_cols; ++j) {
    double lp = 0;
    for (int i = 0; i < act_dim; ++i) {
      const double log_std = -5.0 + 0.5 * 7.0 * (std::tanh(raw(act_dim + i, j)) + 1.0);
      const double std_ = std::exp(log_std);
      const double u = raw(i, j) + std_ * noise(i, j);
      const double t = std::tanh(u);
      CHECK(c.u(i, j) == doctest::Approx(u).epsilon(1e-12));
      CHECK(c.action(i, j) == doctest::Approx(t * sq.scale(i) + sq.bias(i)).epsilon(1e-12));
      // log N(u) - log(scale (1 - tanh^2 u)), with 1 - tanh^2 u = 1 / cosh^2 u in the form
      // -2 log cosh u = 2 (log 2 - |u| - log1p(exp(-2|u|))), exact also where tanh(u) rounds to 1
      const double z = (u - raw(i, j)) / std_;
      const double log_sech2 = 2 * (std::log(2.0) - std::abs(u) - std::log1p(std::exp(-2 * std::abs(u))));
      lp += -0.5 * z * z - log_std - 0.5 * std::log(2 * M_PI) - std::log(sq.scale(i)) - log_sech2;
      if (std::abs(u) < 3) CHECK(log_sech2 == doctest::Approx(std::log(1 - t * t)).epsilon(1e-10));
    }
    CHECK(c.log_prob(0, j) == doctest::Approx(lp).epsilon(1e-9));
  }
}

TEST_CASE("closed-form KL and sample log-ratio: values and gradients (double)") {
  const int act_dim = 3, n_cols = 4;
  const SquashSpec<double> sq = SquashSpec<double>::unit(act_dim);
  Matrix<double> raw_p = random_matrix<double>(2 * act_dim, n_cols, 31, -1, 1);
  Matrix<double> raw_q = random_matrix<double>(2 * act_dim, n_cols, 32, -1, 1);
  const Matrix<double> noise = normal_matrix<double>(act_dim, n_cols, 33);
  const Matrix<double> w = random_matrix<double>(1, n_cols, 34, 0.5, 1.5);
  TanhGaussianCache<double> p(act_dim, n_cols), q(act_dim, n_cols);
  Matrix<double> out(1, n_cols);
  SUBCASE("closed form, both sides") {
    const auto loss = [&] {
      tanh_gaussian_forward(sq, cview(raw_p), view(noise), p);
      tanh_gaussian_stats(sq, cview(raw_q), q);
      p.zero_grads();
      q.zero_grads();
      gaussian_kl(p, q, 1.0, true, view(out));
      return (w.array() * out.array()).sum();
    };
    loss();
    // KL of N(m1, s1) || N(m2, s2) per dim, textbook
    double ref = 0;
    for (int i = 0; i < act_dim; ++i) {
      const double s1 = p.std(i, 0), s2 = q.std(i, 0), d = p.mean(i, 0) - q.mean(i, 0);
      ref += std::log(s2 / s1) + (s1 * s1 + d * d) / (2 * s2 * s2) - 0.5;
    }
    CHECK(out(0, 0) == doctest::Approx(ref).epsilon(1e-12));
    // gradient: coef w_j per column
    p.zero_grads();
    q.zero_grads();
    // the loss weights column j by w_j: scale the unit-coefficient gradients per column
    gaussian_kl(p, q, 1.0, true, view(out));
    for (int j = 0; j < n_cols; ++j) {
      p.g_mean.col(j) *= w(0, j);
      p.g_log_std.col(j) *= w(0, j);
      q.g_mean.col(j) *= w(0, j);
      q.g_log_std.col(j) *= w(0, j);
    }
    tanh_gaussian_backward(sq, p);
    // q was evaluated with stats only: build its d raw by hand (mean direct, log-std through tanh)
    Matrix<double> gq(2 * act_dim, n_cols);
    for (int j = 0; j < n_cols; ++j)
      for (int i = 0; i < act_dim; ++i) {
        gq(i, j) = q.g_mean(i, j);
        gq(act_dim + i, j) = q.g_log_std(i, j) * 3.5 * (1 - q.tanh_r(i, j) * q.tanh_r(i, j));
      }
    const Matrix<double> gp = p.grad_raw;
    check_gradient("kl d raw_p", raw_p.data(), raw_p.size(), gp.data(), loss);
    check_gradient("kl d raw_q", raw_q.data(), raw_q.size(), gq.data(), loss);
    // KL of a head with itself is 0
    tanh_gaussian_stats(sq, cview(raw_p), q);
    gaussian_kl(p, q, 1.0, false, view(out));
    CHECK(out.cwiseAbs().maxCoeff() < 1e-14);
  }
  SUBCASE("sample log-ratio at p's pre-tanh sample") {
    const auto loss = [&] {
      tanh_gaussian_forward(sq, cview(raw_p), view(noise), p);
      tanh_gaussian_stats(sq, cview(raw_q), q);
      p.zero_grads();
      gaussian_log_ratio(p, q, 1.0, view(out));
      return out.sum();
    };
    loss();
    // equals log pi_p(a) - log pi_q(a) of the squashed policies at the same action
    Matrix<double> lq(1, n_cols);
    tanh_gaussian_log_prob(sq, cview(q.mean), cview(q.log_std), cview(p.u), view(lq));
    for (int j = 0; j < n_cols; ++j) CHECK(out(0, j) == doctest::Approx(p.log_prob(0, j) - lq(0, j)).epsilon(1e-10));
    tanh_gaussian_backward(sq, p);
    const Matrix<double> gp = p.grad_raw;
    check_gradient("log-ratio d raw_p", raw_p.data(), raw_p.size(), gp.data(), loss);
  }
}

TEST_CASE("action-space log-ratio against TD3's Gaussian: value and gradient (double)") {
  const int act_dim = 3, n_cols = 4;
  SquashSpec<double> sq = SquashSpec<double>::unit(act_dim);
  sq.scale << 2.0, 0.5, 1.0;
  sq.bias << 0.0, 0.5, -1.0;
  Matrix<double> raw_p = random_matrix<double>(2 * act_dim, n_cols, 41, -1, 1);
  const Matrix<double> noise = normal_matrix<double>(act_dim, n_cols, 43);
  const Matrix<double> mean_q = random_matrix<double>(act_dim, n_cols, 44, -1, 1);
  const Matrix<double> log_std_q = random_matrix<double>(act_dim, n_cols, 45, -2, 0);
  TanhGaussianCache<double> p(act_dim, n_cols);
  Matrix<double> out(1, n_cols);
  const auto loss = [&] {
    tanh_gaussian_forward(sq, cview(raw_p), view(noise), p);
    p.zero_grads();
    action_gaussian_log_ratio(p, cview(mean_q), cview(log_std_q), 1.0, view(out));
    return out.sum();
  };
  loss();
  for (int j = 0; j < n_cols; ++j) {
    // log pi_p(a) minus the textbook Gaussian log-density at the same action
    double lq = 0;
    for (int i = 0; i < act_dim; ++i) {
      const double sd = std::exp(log_std_q(i, j)), d = p.action(i, j) - mean_q(i, j);
      lq += -0.5 * d * d / (sd * sd) - std::log(sd) - 0.5 * std::log(2 * M_PI);
    }
    CHECK(out(0, j) == doctest::Approx(p.log_prob(0, j) - lq).epsilon(1e-12));
  }
  tanh_gaussian_backward(sq, p);
  const Matrix<double> gp = p.grad_raw;
  check_gradient("action log-ratio d raw_p", raw_p.data(), raw_p.size(), gp.data(), loss);
}

TEST_CASE("the sample log-ratio is an unbiased estimate of the closed-form KL (Monte Carlo, 5 standard errors)") {
  const int act_dim = 3, n = 200000;
  const SquashSpec<double> sq = SquashSpec<double>::unit(act_dim);
  const Matrix<double> rp = random_matrix<double>(2 * act_dim, 1, 51, -1, 1);
  const Matrix<double> rq = rp + random_matrix<double>(2 * act_dim, 1, 52, -0.3, 0.3);  // KL of order 1
  Matrix<double> raw_p(2 * act_dim, n), raw_q(2 * act_dim, n);
  for (int j = 0; j < n; ++j) {
    raw_p.col(j) = rp.col(0);
    raw_q.col(j) = rq.col(0);
  }
  const Matrix<double> noise = normal_matrix<double>(act_dim, n, 53);
  TanhGaussianCache<double> p(act_dim, n), q(act_dim, n);
  tanh_gaussian_forward(sq, cview(raw_p), view(noise), p);
  tanh_gaussian_stats(sq, cview(raw_q), q);
  Matrix<double> sample(1, n), closed(1, n);
  gaussian_log_ratio(p, q, 0.0, view(sample));
  gaussian_kl(p, q, 0.0, false, view(closed));
  const double mean = sample.mean();
  const double var = (sample.array() - mean).square().sum() / (n - 1);
  MESSAGE("KL closed " << closed(0, 0) << ", sample mean " << mean << " +- " << std::sqrt(var / n));
  CHECK(closed(0, 0) > 0.05);
  CHECK(std::abs(mean - closed(0, 0)) < 5 * std::sqrt(var / n));
}

TEST_CASE("tanh head (TD3): gradient (double)") {
  const int act_dim = 3, n_cols = 4;
  const SquashSpec<double> sq = scaled_spec(act_dim);
  Matrix<double> raw = random_matrix<double>(act_dim, n_cols, 41, -2, 2);
  const Matrix<double> w = random_matrix<double>(act_dim, n_cols, 42);
  TanhCache<double> c(act_dim, n_cols);
  const auto loss = [&] {
    tanh_forward(sq, cview(raw), c);
    return (w.array() * c.action.array()).sum();
  };
  loss();
  c.g_action = w;
  tanh_backward(sq, c);
  const Matrix<double> g = c.grad_raw;
  check_gradient("raw", raw.data(), raw.size(), g.data(), loss);
}

TEST_CASE("log pi stays finite at actions +-1 and extreme log-std (float)") {
  const int act_dim = 2, n_cols = 6;
  const SquashSpec<float> sq = SquashSpec<float>::unit(act_dim);
  Matrix<float> raw(2 * act_dim, n_cols);
  // means far out (tanh(u) rounds to +-1 in float), raw log-std far out on both sides
  const float means[n_cols] = {30.f, -30.f, 1e4f, -1e4f, 0.f, 9.f};
  const float raw_ls[n_cols] = {1e4f, -1e4f, 50.f, -50.f, 1e30f, -1e30f};
  for (int j = 0; j < n_cols; ++j)
    for (int i = 0; i < act_dim; ++i) {
      raw(i, j) = means[j];
      raw(act_dim + i, j) = raw_ls[j];
    }
  const Matrix<float> noise = normal_matrix<float>(act_dim, n_cols, 51);
  TanhGaussianCache<float> c(act_dim, n_cols);
  tanh_gaussian_forward(sq, cview(raw), view(noise), c);
  CHECK(c.log_std.maxCoeff() <= 2.0f);
  CHECK(c.log_std.minCoeff() >= -5.0f);
  CHECK(c.log_prob.allFinite());
  CHECK(c.action.cwiseAbs().maxCoeff() <= 1.0f);
  CHECK(std::abs(c.action(0, 0)) == 1.0f);  // an action of exactly 1 still has a finite log pi
  c.zero_grads();
  c.g_action.setOnes();
  c.g_log_prob.setOnes();
  tanh_gaussian_backward(sq, c);
  CHECK(c.grad_raw.allFinite());
  // log pi of given pre-tanh samples where tanh(u) == +-1 exactly, against double
  Matrix<float> u(act_dim, 3), mean = Matrix<float>::Zero(act_dim, 3), log_std = Matrix<float>::Zero(act_dim, 3), out(1, 3);
  u << 20.f, -20.f, 60.f, 15.f, -80.f, 9.5f;
  tanh_gaussian_log_prob(sq, cview(mean), cview(log_std), cview(u), view(out));
  CHECK(out.allFinite());
  for (int j = 0; j < 3; ++j) {
    double ref = 0;
    for (int i = 0; i < act_dim; ++i) {
      const double x = u(i, j);
      ref += -0.5 * x * x - 0.5 * std::log(2 * M_PI) - 2 * (std::log(2.0) - std::abs(x) - std::log1p(std::exp(-2 * std::abs(x))));
    }
    CHECK(out(0, j) == doctest::Approx(ref).epsilon(1e-5));
  }
  // and the stable log(1 - tanh^2) agrees with the direct form where that is accurate
  for (double x : {-3.0, -0.5, 0.0, 0.2, 2.5})
    CHECK(log1m_tanh_sq(x) == doctest::Approx(std::log(1 - std::tanh(x) * std::tanh(x))).epsilon(1e-12));
}
