// Losses: values and finite-difference gradients, including the whole chains the algorithms use
// (actor -> head -> critics -> loss, with dQ/da through the critics' input gradient).
#include <doctest/doctest.h>

#include <cmath>

#include "engine/nn/losses.hpp"
#include "engine/nn/mlp.hpp"
#include "nn_test_util.hpp"

using namespace curio;
using namespace curio::nn;
using namespace curio::nn::test;

TEST_CASE("TD loss, targets, temperature and TD3 actor loss: values and gradients") {
  const int n_cols = 5;
  const double inv_batch = 1.0 / 8;  // a shard of a batch of 8
  Matrix<double> q = random_matrix<double>(1, n_cols, 1), y = random_matrix<double>(1, n_cols, 2), g(1, n_cols);
  const auto td = [&] { return mse_td_loss(cview(q), cview(y), inv_batch, view(g)); };
  const double j = td();
  CHECK(j == doctest::Approx((q - y).squaredNorm() / 8));
  const Matrix<double> gq = g;
  check_gradient("mse", q.data(), q.size(), gq.data(), td);

  // targets
  const Matrix<double> r = random_matrix<double>(1, n_cols, 3), q1 = random_matrix<double>(1, n_cols, 4),
                       q2 = random_matrix<double>(1, n_cols, 5), lp = random_matrix<double>(1, n_cols, 6),
                       kl = random_matrix<double>(1, n_cols, 7, 0, 1);
  Matrix<double> d = Matrix<double>::Zero(1, n_cols);
  d(0, 2) = 1;
  Matrix<double> ys(1, n_cols), yt(1, n_cols), ye(1, n_cols);
  sac_target(view(r), cview(d), view(q1), view(q2), view(lp), 0.9, 0.3, view(ys));
  td3_target(view(r), cview(d), view(q1), view(q2), 0.9, view(yt));
  explorer_target(view(r), cview(d), view(q1), view(q2), view(lp), view(kl), 0.9, 0.3, 2.0, view(ye));
  for (int c = 0; c < n_cols; ++c) {
    const double mq = std::min(q1(0, c), q2(0, c)), nd = 1 - d(0, c);
    CHECK(ys(0, c) == doctest::Approx(r(0, c) + 0.9 * nd * (mq - 0.3 * lp(0, c))));
    CHECK(yt(0, c) == doctest::Approx(r(0, c) + 0.9 * nd * mq));
    CHECK(ye(0, c) == doctest::Approx(r(0, c) + 0.9 * nd * (mq - 0.3 * lp(0, c) - 2.0 * kl(0, c))));
  }
  CHECK(ys(0, 2) == r(0, 2));  // termination cuts the bootstrap

  // temperature: dJ/d log alpha = J
  double log_alpha = -0.7;
  const auto temp = [&] { return temperature_loss(view(lp), log_alpha, -3.0, inv_batch); };
  const double jt = temp();
  check_gradient("temperature", &log_alpha, 1, &jt, temp);

  // TD3 actor
  Matrix<double> qa = random_matrix<double>(1, n_cols, 8), ga(1, n_cols);
  const auto td3 = [&] { return td3_actor_loss(cview(qa), inv_batch, view(ga)); };
  td3();
  const Matrix<double> gqa = ga;
  check_gradient("td3 actor", qa.data(), qa.size(), gqa.data(), td3);
}

namespace {

// actor -> tanh-Gaussian head -> twin critics at [s; a] -> loss; returns d loss / d actor params
struct Chain {
  int obs_dim = 4, act_dim = 2, n_cols = 6;
  double inv_batch = 1.0 / 6;
  SquashSpec<double> sq = SquashSpec<double>::unit(2);
  Mlp<double> actor{MlpSpec{4, {9, 8}, 4, true}}, theta{MlpSpec{4, {9, 8}, 4, true}};
  Mlp<double> q1{MlpSpec{6, {10}, 1, false}}, q2{MlpSpec{6, {10}, 1, false}};
  Matrix<double> obs = random_matrix<double>(4, 6, 61), noise = normal_matrix<double>(2, 6, 62);
  MlpCache<double> ca{actor.layout(), 6}, ct{theta.layout(), 6}, c1{q1.layout(), 6}, c2{q2.layout(), 6};
  TanhGaussianCache<double> head{2, 6}, head_theta{2, 6};
  Matrix<double> x_pi = Matrix<double>::Zero(6, 6), g1 = Matrix<double>::Zero(1, 6), g2 = Matrix<double>::Zero(1, 6),
                 kl = Matrix<double>::Zero(1, 6);
  Chain() {
    Rng r(5, StreamPurpose::kInit, 0);
    actor.init(r);
    theta.init(r);
    q1.init(r);
    q2.init(r);
  }
  // 0: SAC actor loss, 1: explorer with sample log-ratio, 2: explorer with closed-form KL
  double forward(int kind) {
    mlp_forward(actor, cview(obs), ca);
    tanh_gaussian_forward(sq, view(ca.output()), cview(noise), head);
    mlp_forward(theta, cview(obs), ct);
    tanh_gaussian_stats(sq, view(ct.output()), head_theta);
    x_pi.topRows(4) = obs;
    x_pi.bottomRows(2) = head.action;
    mlp_forward(q1, cview(x_pi), c1);
    mlp_forward(q2, cview(x_pi), c2);
    head.zero_grads();
    if (kind == 0) return sac_actor_loss(view(c1.output()), view(c2.output()), head, 0.3, inv_batch, view(g1), view(g2));
    return explorer_actor_loss(view(c1.output()), view(c2.output()), head, head_theta, 0.3, 0.5, kind == 2, inv_batch,
                               view(g1), view(g2), view(kl));
  }
  Vector<double> backward() {
    mlp_backward(q1, cview(x_pi), c1, cview(g1),
                 static_cast<double*>(nullptr), true);
    mlp_backward(q2, cview(x_pi), c2, cview(g2),
                 static_cast<double*>(nullptr), true);
    head.g_action = c1.grad_input.bottomRows(2) + c2.grad_input.bottomRows(2);
    tanh_gaussian_backward(sq, head);
    Vector<double> g = Vector<double>::Zero(actor.params().size());
    mlp_backward(actor, cview(obs), ca, cview(head.grad_raw),
                 g.data(), false);
    return g;
  }
};

}  // namespace

TEST_CASE("SAC and CAE explorer actor losses through the critics: gradients (double)") {
  for (int kind : {0, 1, 2}) {
    CAPTURE(kind);
    Chain ch;
    // start the explorer away from theta so the kl term matters
    if (kind > 0) ch.theta.params() *= 0.5;
    const double j = ch.forward(kind);
    CHECK(std::isfinite(j));
    const Vector<double> g = ch.backward();
    check_gradient("actor params", ch.actor.params().data(), ch.actor.params().size(), g.data(),
                   [&] { return ch.forward(kind); });
  }
}

TEST_CASE("explorer with phi == theta has zero kl, and its loss is the SAC loss") {
  Chain ch;
  ch.theta = ch.actor;
  const double sac = ch.forward(0);
  for (int kind : {1, 2}) {
    const double j = ch.forward(kind);
    CHECK(ch.kl.cwiseAbs().maxCoeff() < 1e-12);
    CHECK(j == doctest::Approx(sac).epsilon(1e-12));
  }
  // entropy term on its own: c/B sum log pi
  ch.forward(0);
  ch.head.zero_grads();
  const double e = entropy_loss(ch.head, 0.25, ch.inv_batch);
  CHECK(e == doctest::Approx(0.25 * ch.head.log_prob.sum() / 6));
  CHECK(ch.head.g_log_prob(0, 3) == doctest::Approx(0.25 / 6));
}
