#include "algorithms/oac/explore.hpp"

#include <cmath>

namespace curio::nn {

template <class S>
OacCache<S>::OacCache(int obs_dim, int act_dim, const MlpLayout& critic_layout, int cols)
    : head(act_dim, cols),
      critic_in(Matrix<S>::Zero(obs_dim + act_dim, cols)),
      critic{MlpCache<S>(critic_layout, cols), MlpCache<S>(critic_layout, cols)},
      g_q{Matrix<S>::Zero(1, cols), Matrix<S>::Zero(1, cols)},
      grad_u(Matrix<S>::Zero(act_dim, cols)),
      mean_e(Matrix<S>::Zero(act_dim, cols)) {}

template <class S>
void oac_explore_mean(const SquashSpec<S>& sq, ConstMatView<S> raw, ConstMatView<S> obs, const Mlp<S>& q1,
                      const Mlp<S>& q2, double beta_ub, double delta, OacCache<S>& c) {
  const Index a = sq.act_dim, obs_dim = obs.rows(), cols = obs.cols();
  // the target policy's Gaussian and its mean action
  tanh_gaussian_stats(sq, raw, c.head);
  c.critic_in.topRows(obs_dim) = obs;
  c.critic_in.bottomRows(a).array() =
      (c.head.mean.array().tanh().colwise() * sq.scale.array()).colwise() + sq.bias.array();
  // Q_UB's gradient with respect to both critics' outputs: 1/2 +- beta_UB sign(Q1 - Q2) / 2
  mlp_forward(q1, cview(c.critic_in), c.critic[0]);
  mlp_forward(q2, cview(c.critic_in), c.critic[1]);
  for (Index j = 0; j < cols; ++j) {
    const S d = c.critic[0].output()(0, j) - c.critic[1].output()(0, j);
    const S sign = d > 0 ? S(1) : d < 0 ? S(-1) : S(0);
    c.g_q[0](0, j) = S(0.5) + S(0.5 * beta_ub) * sign;
    c.g_q[1](0, j) = S(0.5) - S(0.5 * beta_ub) * sign;
  }
  // d Q_UB / d a from both critics' input gradients, then through the squashing: d a / d u at mu_T
  mlp_backward(q1, cview(c.critic_in), c.critic[0], cview(c.g_q[0]), static_cast<S*>(nullptr), true);
  mlp_backward(q2, cview(c.critic_in), c.critic[1], cview(c.g_q[1]), static_cast<S*>(nullptr), true);
  for (Index j = 0; j < cols; ++j) {
    double norm_sq = 0;  // g^T Sigma_T g
    for (Index i = 0; i < a; ++i) {
      const double t = std::tanh(static_cast<double>(c.head.mean(i, j)));
      const double ga = static_cast<double>(c.critic[0].grad_input(obs_dim + i, j)) +
                        static_cast<double>(c.critic[1].grad_input(obs_dim + i, j));
      const double g = ga * static_cast<double>(sq.scale(i)) * (1.0 - t * t);
      c.grad_u(i, j) = static_cast<S>(g);
      const double sd = static_cast<double>(c.head.std(i, j));
      norm_sq += g * g * sd * sd;
    }
    const double k = norm_sq > 0 ? std::sqrt(2.0 * delta / norm_sq) : 0.0;
    for (Index i = 0; i < a; ++i) {
      const double sd = static_cast<double>(c.head.std(i, j));
      c.mean_e(i, j) = static_cast<S>(static_cast<double>(c.head.mean(i, j)) +
                                      k * sd * sd * static_cast<double>(c.grad_u(i, j)));
    }
  }
}

#define CURIO_NN_OAC(S)           \
  template struct OacCache<S>;    \
  template void oac_explore_mean(const SquashSpec<S>&, ConstMatView<S>, ConstMatView<S>, const Mlp<S>&, const Mlp<S>&, \
                                 double, double, OacCache<S>&);
CURIO_NN_OAC(float)
CURIO_NN_OAC(double)
#undef CURIO_NN_OAC

}  // namespace curio::nn
