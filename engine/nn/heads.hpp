#pragma once
// Policy heads on a network's raw output, one column per sample.
//
// Tanh-squashed diagonal Gaussian (SAC; CleanRL's bounded log-std):
//   raw = [m; r]  (2 act_dim x cols)      mean m, unbounded log-std r
//   log_std = lo + (hi - lo) (tanh(r) + 1) / 2,  lo = -5, hi = 2;  std = exp(log_std)
//   u = m + std * eps   (eps ~ N(0, I) given by the caller; the pre-tanh sample u is kept)
//   action = tanh(u) * scale + bias
//   log pi(action) = sum_j [ -eps_j^2 / 2 - log_std_j - log(2 pi) / 2 - log(1 - tanh(u_j)^2) - log scale_j ]
//   log(1 - tanh(u)^2) = 2 (log 2 - u - softplus(-2 u))      (exact and finite for any u)
//
// Deterministic tanh head (TD3): action = tanh(raw) * scale + bias.
//
// Backward: loss terms add their gradients to the cache's g_* accumulators (with respect to the
// action, log pi, the pre-tanh sample u, and directly the mean and log-std); *_backward turns
// them into d loss / d raw with the reparameterisation u = m + std * eps.
#include "engine/nn/eigen.hpp"

namespace curio::nn {

template <class S>
struct SquashSpec {
  int act_dim = 0;
  Vector<S> scale;   // (act_dim) (high - low) / 2
  Vector<S> bias;    // (act_dim) (high + low) / 2
  S log_std_min = S(-5);
  S log_std_max = S(2);
  static SquashSpec unit(int act_dim);  // actions in [-1, 1]
};

template <class S>
struct TanhGaussianCache {
  TanhGaussianCache() = default;
  TanhGaussianCache(int act_dim, int cols);
  Matrix<S> mean;       // (act_dim x cols)
  Matrix<S> tanh_r;     // (act_dim x cols) tanh of the raw log-std
  Matrix<S> log_std;    // (act_dim x cols)
  Matrix<S> std;        // (act_dim x cols)
  Matrix<S> eps;        // (act_dim x cols) the noise of the sample
  Matrix<S> u;          // (act_dim x cols) pre-tanh sample
  Matrix<S> tanh_u;     // (act_dim x cols)
  Matrix<S> log_jac;    // (act_dim x cols) log(1 - tanh(u)^2)
  Matrix<S> action;     // (act_dim x cols)
  Matrix<S> log_prob;   // (1 x cols)
  // upstream gradients, zeroed by zero_grads()
  Matrix<S> g_action;    // (act_dim x cols) d loss / d action
  Matrix<S> g_log_prob;  // (1 x cols) d loss / d log pi
  Matrix<S> g_u;         // (act_dim x cols) d loss / d u (other than through action and log pi)
  Matrix<S> g_mean;      // (act_dim x cols) d loss / d mean at fixed u
  Matrix<S> g_log_std;   // (act_dim x cols) d loss / d log_std at fixed u
  Matrix<S> grad_raw;    // (2 act_dim x cols) result of the backward pass
  void zero_grads();
};

// mean and bounded log-std only (a policy evaluated at someone else's sample)
template <class S>
void tanh_gaussian_stats(const SquashSpec<S>& sq, ConstMatView<S> raw, TanhGaussianCache<S>& c);
// stats, then the reparameterised sample from noise (act_dim x cols), the action and log pi
template <class S>
void tanh_gaussian_forward(const SquashSpec<S>& sq, ConstMatView<S> raw, ConstMatView<S> noise, TanhGaussianCache<S>& c);
// d loss / d raw into c.grad_raw from the g_* accumulators
template <class S>
void tanh_gaussian_backward(const SquashSpec<S>& sq, TanhGaussianCache<S>& c);

// log pi of given pre-tanh samples u (act_dim x cols) under (mean, log_std) -> out (1 x cols)
template <class S>
void tanh_gaussian_log_prob(const SquashSpec<S>& sq, ConstMatView<S> mean, ConstMatView<S> log_std, ConstMatView<S> u,
                            MatView<S> out);

// log(1 - tanh(u)^2), stable
template <class S>
S log1m_tanh_sq(S u);

// KL(N_p || N_q) per sample, closed form, summed over action dims:
//   sum_j log(std_q/std_p) + (std_p^2 + (mean_p - mean_q)^2) / (2 std_q^2) - 1/2
// equal to KL(pi_p || pi_q) of the squashed policies (a shared bijection leaves KL unchanged).
// Writes the KL to out (1 x cols); adds coef * d KL to p's g_mean/g_log_std and, when q_grad,
// to q's (for a q without gradient pass false).
template <class S>
void gaussian_kl(TanhGaussianCache<S>& p, TanhGaussianCache<S>& q, S coef, bool q_grad, MatView<S> out);

// sample log-ratio at p's pre-tanh sample u (the tanh Jacobians cancel, so no atanh):
//   log N_p(u) - log N_q(u) = sum_j [ -eps_j^2/2 - log_std_p + ((u - mean_q)/std_q)^2 / 2 + log_std_q ]
// Writes it to out (1 x cols); adds coef * its gradient to p (through the reparameterised u: g_u
// and g_log_std); q is treated as constant.
template <class S>
void gaussian_log_ratio(TanhGaussianCache<S>& p, const TanhGaussianCache<S>& q, S coef, MatView<S> out);

// sample log-ratio of the squashed policy p against a Gaussian q in action space (TD3's
// behaviour distribution N(mu(s), sigma^2 I), which shares no bijection with p), at p's sampled
// action a:  log pi_p(a) - log N(a; mean_q, diag(exp(log_std_q))^2)
//   = log_prob_p + sum_j [ ((a - mean_q)/std_q)^2 / 2 + log_std_q + log(2 pi)/2 ]
// Writes it to out (1 x cols); adds coef * its gradient to p.g_log_prob and p.g_action (the
// head's backward carries both through the reparameterised sample); q is constant.
template <class S>
void action_gaussian_log_ratio(TanhGaussianCache<S>& p, ConstMatView<S> mean_q, ConstMatView<S> log_std_q, S coef,
                               MatView<S> out);

template <class S>
struct TanhCache {
  TanhCache() = default;
  TanhCache(int act_dim, int cols);
  Matrix<S> tanh_raw;  // (act_dim x cols)
  Matrix<S> action;    // (act_dim x cols)
  Matrix<S> g_action;  // (act_dim x cols) d loss / d action
  Matrix<S> grad_raw;  // (act_dim x cols)
};

template <class S>
void tanh_forward(const SquashSpec<S>& sq, ConstMatView<S> raw, TanhCache<S>& c);
template <class S>
void tanh_backward(const SquashSpec<S>& sq, TanhCache<S>& c);

}  // namespace curio::nn
