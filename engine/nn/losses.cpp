#include "engine/nn/losses.hpp"

#include <cmath>

namespace curio::nn {

template <class S>
S mse_td_loss(ConstMatView<S> q, ConstMatView<S> y, S inv_batch, MatView<S> g_q) {
  S sum = 0;
  for (Index j = 0; j < q.cols(); ++j) {
    const S e = q(0, j) - y(0, j);
    sum += e * e;
    g_q(0, j) = S(2) * e * inv_batch;
  }
  return sum * inv_batch;
}

template <class S>
void sac_target(ConstMatView<S> reward, ConstMatView<S> done, ConstMatView<S> q1_next, ConstMatView<S> q2_next,
                ConstMatView<S> log_prob_next, S gamma, S alpha, MatView<S> y) {
  for (Index j = 0; j < y.cols(); ++j) {
    const S soft_q = std::min(q1_next(0, j), q2_next(0, j)) - alpha * log_prob_next(0, j);
    y(0, j) = reward(0, j) + (S(1) - done(0, j)) * gamma * soft_q;
  }
}

template <class S>
void td3_target(ConstMatView<S> reward, ConstMatView<S> done, ConstMatView<S> q1_next, ConstMatView<S> q2_next,
                S gamma, MatView<S> y) {
  for (Index j = 0; j < y.cols(); ++j)
    y(0, j) = reward(0, j) + (S(1) - done(0, j)) * gamma * std::min(q1_next(0, j), q2_next(0, j));
}

template <class S>
void explorer_target(ConstMatView<S> intrinsic, ConstMatView<S> done, ConstMatView<S> q1_next,
                     ConstMatView<S> q2_next, ConstMatView<S> log_prob_next, ConstMatView<S> kl_next, S gamma, S alpha,
                     S inv_beta, MatView<S> y) {
  for (Index j = 0; j < y.cols(); ++j) {
    const S soft_q =
        std::min(q1_next(0, j), q2_next(0, j)) - alpha * log_prob_next(0, j) - inv_beta * kl_next(0, j);
    y(0, j) = intrinsic(0, j) + (S(1) - done(0, j)) * gamma * soft_q;
  }
}

template <class S>
S sac_actor_loss(ConstMatView<S> q1, ConstMatView<S> q2, TanhGaussianCache<S>& head, S alpha, S inv_batch,
                 MatView<S> g_q1, MatView<S> g_q2) {
  S sum = 0;
  for (Index j = 0; j < q1.cols(); ++j) {
    const bool first = q1(0, j) <= q2(0, j);
    sum += alpha * head.log_prob(0, j) - (first ? q1(0, j) : q2(0, j));
    head.g_log_prob(0, j) += alpha * inv_batch;
    g_q1(0, j) = first ? -inv_batch : S(0);
    g_q2(0, j) = first ? S(0) : -inv_batch;
  }
  return sum * inv_batch;
}

template <class S>
S temperature_loss(ConstMatView<S> log_prob, S log_alpha, S target_entropy, S inv_batch) {
  S sum = 0;
  for (Index j = 0; j < log_prob.cols(); ++j) sum += log_prob(0, j) + target_entropy;
  return -std::exp(log_alpha) * sum * inv_batch;
}

template <class S>
S td3_actor_loss(ConstMatView<S> q1, S inv_batch, MatView<S> g_q1) {
  S sum = 0;
  for (Index j = 0; j < q1.cols(); ++j) {
    sum -= q1(0, j);
    g_q1(0, j) = -inv_batch;
  }
  return sum * inv_batch;
}

template <class S>
S explorer_actor_loss(ConstMatView<S> q1, ConstMatView<S> q2, TanhGaussianCache<S>& phi, TanhGaussianCache<S>& theta,
                      S alpha, S inv_beta, bool analytic_kl, S inv_batch, MatView<S> g_q1, MatView<S> g_q2,
                      MatView<S> kl_out) {
  // kl term with coefficient (1/beta)/B into phi's accumulators
  if (analytic_kl)
    gaussian_kl(phi, theta, inv_beta * inv_batch, false, kl_out);
  else
    gaussian_log_ratio(phi, theta, inv_beta * inv_batch, kl_out);
  // alpha log pi - min q, as in SAC
  S sum = sac_actor_loss(q1, q2, phi, alpha, inv_batch, g_q1, g_q2);
  for (Index j = 0; j < kl_out.cols(); ++j) sum += inv_beta * kl_out(0, j) * inv_batch;
  return sum;
}

template <class S>
S entropy_loss(TanhGaussianCache<S>& head, S coef, S inv_batch) {
  S sum = 0;
  for (Index j = 0; j < head.log_prob.cols(); ++j) {
    sum += head.log_prob(0, j);
    head.g_log_prob(0, j) += coef * inv_batch;
  }
  return coef * sum * inv_batch;
}

#define CURIO_NN_LOSSES(S)                                                                                        \
  template S mse_td_loss(ConstMatView<S>, ConstMatView<S>, S, MatView<S>);                                      \
  template void sac_target(ConstMatView<S>, ConstMatView<S>, ConstMatView<S>, ConstMatView<S>, ConstMatView<S>, S, \
                           S, MatView<S>);                                                                      \
  template void td3_target(ConstMatView<S>, ConstMatView<S>, ConstMatView<S>, ConstMatView<S>, S, MatView<S>);   \
  template void explorer_target(ConstMatView<S>, ConstMatView<S>, ConstMatView<S>, ConstMatView<S>, ConstMatView<S>, \
                                ConstMatView<S>, S, S, S, MatView<S>);                                          \
  template S sac_actor_loss(ConstMatView<S>, ConstMatView<S>, TanhGaussianCache<S>&, S, S, MatView<S>, MatView<S>); \
  template S temperature_loss(ConstMatView<S>, S, S, S);                                                        \
  template S td3_actor_loss(ConstMatView<S>, S, MatView<S>);                                                    \
  template S explorer_actor_loss(ConstMatView<S>, ConstMatView<S>, TanhGaussianCache<S>&, TanhGaussianCache<S>&, S, \
                                 S, bool, S, MatView<S>, MatView<S>, MatView<S>);                               \
  template S entropy_loss(TanhGaussianCache<S>&, S, S);
CURIO_NN_LOSSES(float)
CURIO_NN_LOSSES(double)
#undef CURIO_NN_LOSSES

}  // namespace curio::nn
