#pragma once
// Optimistic Actor-Critic's exploration distribution at kernel level (Ciosek, Vuong, Loftin,
// Hofmann 2019, "Better Exploration with Optimistic Actor-Critic", NeurIPS; the authors'
// optimistic_exploration.py). For the target policy's pre-tanh Gaussian N(mu_T, Sigma_T),
// Sigma_T = diag(std_T^2), and the twin critics:
//
//   Q_UB(s, a) = (Q1 + Q2) / 2 + beta_UB |Q1 - Q2| / 2
//   g          = d Q_UB(s, tanh(u) scale + bias) / d u  at u = mu_T   (the pre-tanh mean)
//   mu_E       = mu_T + sqrt(2 delta) Sigma_T g / sqrt(g^T Sigma_T g),   Sigma_E = Sigma_T
//
// the maximiser of the linearised Q_UB over Gaussians with KL(N_E || N_T) <= delta, so that
// KL(N_E || N_T) = (mu_E - mu_T)^T Sigma_T^-1 (mu_E - mu_T) / 2 = delta exactly. Where g = 0
// (a flat critic) mu_E = mu_T. The shift is computed in double from the float gradient.
#include <array>

#include "engine/nn/eigen.hpp"
#include "engine/nn/heads.hpp"
#include "engine/nn/mlp.hpp"

namespace curio::nn {

template <class S>
struct OacCache {
  OacCache() = default;
  OacCache(int obs_dim, int act_dim, const MlpLayout& critic_layout, int cols);
  TanhGaussianCache<S> head;         // the target policy's mean and std (stats only)
  Matrix<S> critic_in;               // (obs_dim + act_dim x cols) [s; tanh(mu_T) scale + bias]
  std::array<MlpCache<S>, 2> critic;
  std::array<Matrix<S>, 2> g_q;      // (1 x cols) d Q_UB / d Q_i
  Matrix<S> grad_u;                  // (act_dim x cols) g
  Matrix<S> mean_e;                  // (act_dim x cols) mu_E
};

// mu_E into c.mean_e (and the target policy's std into c.head.std) for the actor's raw output
// (2 act_dim x cols) on obs (obs_dim x cols)
template <class S>
void oac_explore_mean(const SquashSpec<S>& sq, ConstMatView<S> raw, ConstMatView<S> obs, const Mlp<S>& q1,
                      const Mlp<S>& q2, double beta_ub, double delta, OacCache<S>& c);

}  // namespace curio::nn
