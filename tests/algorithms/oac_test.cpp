// OAC's optimistic shift: equal to the closed form computed from a finite-difference gradient of
// Q_UB with respect to the pre-tanh mean, and KL(N_E || N_T) = delta.
#include <doctest/doctest.h>

#include <cmath>

#include "algorithms/oac/explore.hpp"
#include "engine/nn/nn_test_util.hpp"

using namespace curio;
using namespace curio::nn;
using namespace curio::nn::test;

TEST_CASE("OAC: the shift equals the formula on a finite-difference gradient, and KL(N_E || N_T) = delta") {
  const int obs_dim = 4, act_dim = 3, cols = 6;
  const double beta_ub = 4.66, delta = 23.53;
  SquashSpec<double> sq;
  sq.act_dim = act_dim;
  sq.scale = Vector<double>::Constant(act_dim, 0.4);
  sq.bias = Vector<double>::Constant(act_dim, 0.1);
  Mlp<double> q1(MlpSpec{obs_dim + act_dim, {16, 16}, 1, false}), q2(MlpSpec{obs_dim + act_dim, {16, 16}, 1, false});
  Rng r1(1, StreamPurpose::kInit, 1), r2(1, StreamPurpose::kInit, 2);
  q1.init(r1);
  q2.init(r2);
  const Matrix<double> obs = normal_matrix<double>(obs_dim, cols, 3);
  const Matrix<double> raw = random_matrix<double>(2 * act_dim, cols, 4, -1.0, 1.0);
  OacCache<double> c(obs_dim, act_dim, q1.layout(), cols);
  oac_explore_mean(sq, cview(raw), cview(obs), q1, q2, beta_ub, delta, c);

  // Q_UB(s, tanh(u) scale + bias) for one sample
  MlpCache<double> k1(q1.layout(), 1), k2(q2.layout(), 1);
  const auto q_ub = [&](int j, const Vector<double>& u) {
    Matrix<double> x(obs_dim + act_dim, 1);
    x.topRows(obs_dim) = obs.col(j);
    for (int i = 0; i < act_dim; ++i) x(obs_dim + i, 0) = std::tanh(u(i)) * sq.scale(i) + sq.bias(i);
    mlp_forward(q1, cview(x), k1);
    mlp_forward(q2, cview(x), k2);
    const double a = k1.output()(0, 0), b = k2.output()(0, 0);
    return 0.5 * (a + b) + beta_ub * 0.5 * std::abs(a - b);
  };
  for (int j = 0; j < cols; ++j) {
    CAPTURE(j);
    const Vector<double> mu = raw.col(j).head(act_dim);
    Vector<double> g(act_dim), sd(act_dim);
    for (int i = 0; i < act_dim; ++i) {
      const double h = 1e-6;
      Vector<double> up = mu, dn = mu;
      up(i) += h;
      dn(i) -= h;
      g(i) = (q_ub(j, up) - q_ub(j, dn)) / (2 * h);
      sd(i) = std::exp(-5 + 3.5 * (std::tanh(raw(act_dim + i, j)) + 1));
    }
    double norm = 0;
    for (int i = 0; i < act_dim; ++i) norm += g(i) * g(i) * sd(i) * sd(i);
    norm = std::sqrt(norm);
    double kl = 0;
    for (int i = 0; i < act_dim; ++i) {
      const double expected = mu(i) + std::sqrt(2 * delta) * sd(i) * sd(i) * g(i) / norm;
      CHECK(c.mean_e(i, j) == doctest::Approx(expected).epsilon(1e-6));
      CHECK(c.head.std(i, j) == doctest::Approx(sd(i)).epsilon(1e-12));
      const double d = c.mean_e(i, j) - mu(i);
      kl += d * d / (2 * sd(i) * sd(i));
    }
    CHECK(kl == doctest::Approx(delta).epsilon(1e-12));
  }

  // a flat critic (zero gradient) leaves the mean where it is
  q1.params().setZero();
  q2.params().setZero();
  oac_explore_mean(sq, cview(raw), cview(obs), q1, q2, beta_ub, delta, c);
  CHECK((c.mean_e - raw.topRows(act_dim)).cwiseAbs().maxCoeff() == 0.0);
}
