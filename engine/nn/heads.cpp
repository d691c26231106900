#include "engine/nn/heads.hpp"

#include <cmath>

namespace curio::nn {
namespace {

constexpr double kLog2 = 0.69314718055994530942;
constexpr double kHalfLog2Pi = 0.91893853320467274178;

// log(1 - tanh(u)^2) = 2 (log 2 - u - softplus(-2u)), softplus(x) = max(x, 0) + log1p(exp(-|x|))
template <class Derived>
auto log1m_tanh_sq_expr(const Eigen::ArrayBase<Derived>& u) {
  using S = typename Derived::Scalar;
  return S(2) * (S(kLog2) - u - ((S(-2) * u).max(S(0)) + (S(-2) * u.abs()).exp().log1p()));
}

}  // namespace

template <class S>
SquashSpec<S> SquashSpec<S>::unit(int act_dim) {
  SquashSpec<S> s;
  s.act_dim = act_dim;
  s.scale = Vector<S>::Ones(act_dim);
  s.bias = Vector<S>::Zero(act_dim);
  return s;
}

template <class S>
S log1m_tanh_sq(S u) {
  const S x = S(-2) * u;
  const S softplus = std::max(x, S(0)) + std::log1p(std::exp(-std::abs(x)));
  return S(2) * (S(kLog2) - u - softplus);
}

template <class S>
TanhGaussianCache<S>::TanhGaussianCache(int act_dim, int cols)
    : mean(Matrix<S>::Zero(act_dim, cols)),
      tanh_r(Matrix<S>::Zero(act_dim, cols)),
      log_std(Matrix<S>::Zero(act_dim, cols)),
      std(Matrix<S>::Zero(act_dim, cols)),
      eps(Matrix<S>::Zero(act_dim, cols)),
      u(Matrix<S>::Zero(act_dim, cols)),
      tanh_u(Matrix<S>::Zero(act_dim, cols)),
      log_jac(Matrix<S>::Zero(act_dim, cols)),
      action(Matrix<S>::Zero(act_dim, cols)),
      log_prob(Matrix<S>::Zero(1, cols)),
      g_action(Matrix<S>::Zero(act_dim, cols)),
      g_log_prob(Matrix<S>::Zero(1, cols)),
      g_u(Matrix<S>::Zero(act_dim, cols)),
      g_mean(Matrix<S>::Zero(act_dim, cols)),
      g_log_std(Matrix<S>::Zero(act_dim, cols)),
      grad_raw(Matrix<S>::Zero(2 * act_dim, cols)) {}

template <class S>
void TanhGaussianCache<S>::zero_grads() {
  g_action.setZero();
  g_log_prob.setZero();
  g_u.setZero();
  g_mean.setZero();
  g_log_std.setZero();
}

template <class S>
void tanh_gaussian_stats(const SquashSpec<S>& sq, ConstMatView<S> raw, TanhGaussianCache<S>& c) {
  const Index a = sq.act_dim;
  // mean and bounded log-std: lo + (hi - lo) (tanh(r) + 1) / 2
  c.mean = raw.topRows(a);
  c.tanh_r.array() = raw.bottomRows(a).array().tanh();
  const S half_range = S(0.5) * (sq.log_std_max - sq.log_std_min);
  c.log_std.array() = sq.log_std_min + half_range * (c.tanh_r.array() + S(1));
  c.std.array() = c.log_std.array().exp();
}

template <class S>
void tanh_gaussian_forward(const SquashSpec<S>& sq, ConstMatView<S> raw, ConstMatView<S> noise, TanhGaussianCache<S>& c) {
  tanh_gaussian_stats(sq, raw, c);
  // reparameterised sample, squashed action
  c.eps = noise;
  c.u.array() = c.mean.array() + c.std.array() * c.eps.array();
  c.tanh_u.array() = c.u.array().tanh();
  c.log_jac.array() = log1m_tanh_sq_expr(c.u.array());
  c.action.array() = (c.tanh_u.array().colwise() * sq.scale.array()).colwise() + sq.bias.array();
  // log pi = sum_j [-eps^2/2 - log_std - log(2 pi)/2 - log(1 - tanh^2 u)] - sum_j log scale
  const S log_scale_sum = sq.scale.array().log().sum();
  const S constant = -static_cast<S>(sq.act_dim) * S(kHalfLog2Pi) - log_scale_sum;
  c.log_prob.array() =
      (S(-0.5) * c.eps.array().square() - c.log_std.array() - c.log_jac.array()).colwise().sum() + constant;
}

template <class S>
void tanh_gaussian_backward(const SquashSpec<S>& sq, TanhGaussianCache<S>& c) {
  const Index a = sq.act_dim;
  const Index n_cols = c.u.cols();
  const S half_range = S(0.5) * (sq.log_std_max - sq.log_std_min);
  for (Index j = 0; j < n_cols; ++j) {
    const S g_lp = c.g_log_prob(0, j);
    for (Index i = 0; i < a; ++i) {
      // total d loss / d u through the action, log pi and the extra terms; with u = mean + std eps:
      //   d/d mean = gu,  d/d log_std = gu std eps - g_lp   (log pi's -log_std and its
      //   -(u - mean)^2 / (2 std^2) = -eps^2/2 cancel the rest)
      const S jac = sq.scale(i) * std::exp(c.log_jac(i, j));  // d action / d u
      const S gu = c.g_action(i, j) * jac + c.g_u(i, j) + S(2) * c.tanh_u(i, j) * g_lp;
      const S g_mean = gu + c.g_mean(i, j);
      const S g_log_std = gu * c.std(i, j) * c.eps(i, j) - g_lp + c.g_log_std(i, j);
      const S t = c.tanh_r(i, j);
      c.grad_raw(i, j) = g_mean;
      c.grad_raw(a + i, j) = g_log_std * half_range * (S(1) - t * t);
    }
  }
}

template <class S>
void tanh_gaussian_log_prob(const SquashSpec<S>& sq, ConstMatView<S> mean, ConstMatView<S> log_std, ConstMatView<S> u,
                            MatView<S> out) {
  const S log_scale_sum = sq.scale.array().log().sum();
  for (Index j = 0; j < u.cols(); ++j) {
    S lp = -static_cast<S>(sq.act_dim) * S(kHalfLog2Pi) - log_scale_sum;
    for (Index i = 0; i < u.rows(); ++i) {
      const S z = (u(i, j) - mean(i, j)) * std::exp(-log_std(i, j));
      lp += S(-0.5) * z * z - log_std(i, j) - log1m_tanh_sq(u(i, j));
    }
    out(0, j) = lp;
  }
}

template <class S>
void gaussian_kl(TanhGaussianCache<S>& p, TanhGaussianCache<S>& q, S coef, bool q_grad, MatView<S> out) {
  for (Index j = 0; j < p.mean.cols(); ++j) {
    S kl = 0;
    for (Index i = 0; i < p.mean.rows(); ++i) {
      const S d = p.mean(i, j) - q.mean(i, j);
      const S inv_var_q = S(1) / (q.std(i, j) * q.std(i, j));
      const S var_p = p.std(i, j) * p.std(i, j);
      const S quad = (var_p + d * d) * inv_var_q;
      kl += q.log_std(i, j) - p.log_std(i, j) + S(0.5) * quad - S(0.5);
      // d KL / d mean_p = d / var_q,  d KL / d log_std_p = var_p / var_q - 1
      p.g_mean(i, j) += coef * d * inv_var_q;
      p.g_log_std(i, j) += coef * (var_p * inv_var_q - S(1));
      if (q_grad) {
        // d KL / d mean_q = -d / var_q,  d KL / d log_std_q = 1 - (var_p + d^2) / var_q
        q.g_mean(i, j) -= coef * d * inv_var_q;
        q.g_log_std(i, j) += coef * (S(1) - quad);
      }
    }
    out(0, j) = kl;
  }
}

template <class S>
void gaussian_log_ratio(TanhGaussianCache<S>& p, const TanhGaussianCache<S>& q, S coef, MatView<S> out) {
  for (Index j = 0; j < p.mean.cols(); ++j) {
    S r = 0;
    for (Index i = 0; i < p.mean.rows(); ++i) {
      const S inv_std_q = std::exp(-q.log_std(i, j));
      const S z = (p.u(i, j) - q.mean(i, j)) * inv_std_q;
      const S e = p.eps(i, j);
      r += S(-0.5) * e * e - p.log_std(i, j) + S(0.5) * z * z + q.log_std(i, j);
      // log N_p(u) along u = mean_p + std_p eps: d/d mean_p = 0, d/d log_std_p = -1;
      // -log N_q(u): d/du = (u - mean_q) / std_q^2
      p.g_u(i, j) += coef * z * inv_std_q;
      p.g_log_std(i, j) -= coef;
    }
    out(0, j) = r;
  }
}

template <class S>
void action_gaussian_log_ratio(TanhGaussianCache<S>& p, ConstMatView<S> mean_q, ConstMatView<S> log_std_q, S coef,
                               MatView<S> out) {
  for (Index j = 0; j < p.action.cols(); ++j) {
    S r = p.log_prob(0, j);
    for (Index i = 0; i < p.action.rows(); ++i) {
      const S inv_std_q = std::exp(-log_std_q(i, j));
      const S z = (p.action(i, j) - mean_q(i, j)) * inv_std_q;
      r += S(0.5) * z * z + log_std_q(i, j) + S(kHalfLog2Pi);
      p.g_action(i, j) += coef * z * inv_std_q;
    }
    p.g_log_prob(0, j) += coef;
    out(0, j) = r;
  }
}

template <class S>
TanhCache<S>::TanhCache(int act_dim, int cols)
    : tanh_raw(Matrix<S>::Zero(act_dim, cols)),
      action(Matrix<S>::Zero(act_dim, cols)),
      g_action(Matrix<S>::Zero(act_dim, cols)),
      grad_raw(Matrix<S>::Zero(act_dim, cols)) {}

template <class S>
void tanh_forward(const SquashSpec<S>& sq, ConstMatView<S> raw, TanhCache<S>& c) {
  c.tanh_raw.array() = raw.array().tanh();
  c.action.array() = (c.tanh_raw.array().colwise() * sq.scale.array()).colwise() + sq.bias.array();
}

template <class S>
void tanh_backward(const SquashSpec<S>& sq, TanhCache<S>& c) {
  c.grad_raw.array() = (c.g_action.array() * (S(1) - c.tanh_raw.array().square())).colwise() * sq.scale.array();
}

#define CURIO_NN_HEADS(S)                                                                                          \
  template struct SquashSpec<S>;                                                                                 \
  template struct TanhGaussianCache<S>;                                                                          \
  template struct TanhCache<S>;                                                                                  \
  template S log1m_tanh_sq(S);                                                                                   \
  template void tanh_gaussian_stats(const SquashSpec<S>&, ConstMatView<S>, TanhGaussianCache<S>&);               \
  template void tanh_gaussian_forward(const SquashSpec<S>&, ConstMatView<S>, ConstMatView<S>, TanhGaussianCache<S>&); \
  template void tanh_gaussian_backward(const SquashSpec<S>&, TanhGaussianCache<S>&);                              \
  template void tanh_gaussian_log_prob(const SquashSpec<S>&, ConstMatView<S>, ConstMatView<S>, ConstMatView<S>,   \
                                       MatView<S>);                                                              \
  template void gaussian_kl(TanhGaussianCache<S>&, TanhGaussianCache<S>&, S, bool, MatView<S>);                  \
  template void gaussian_log_ratio(TanhGaussianCache<S>&, const TanhGaussianCache<S>&, S, MatView<S>);           \
  template void action_gaussian_log_ratio(TanhGaussianCache<S>&, ConstMatView<S>, ConstMatView<S>, S, MatView<S>); \
  template void tanh_forward(const SquashSpec<S>&, ConstMatView<S>, TanhCache<S>&);                              \
  template void tanh_backward(const SquashSpec<S>&, TanhCache<S>&);
CURIO_NN_HEADS(float)
CURIO_NN_HEADS(double)
#undef CURIO_NN_HEADS

}  // namespace curio::nn
