#include "engine/nn/optim.hpp"

#include <cmath>

namespace curio::nn {

template <class S>
void AdamState<S>::visit(const std::string& prefix, const std::function<void(const std::string&, TensorRef<S>)>& f,
                         const std::function<void(const std::string&, std::int64_t&)>& g) {
  f(prefix + "m", {m.data(), m.size(), 1});
  f(prefix + "v", {v.data(), v.size(), 1});
  g(prefix + "step", step);
}

template <class S>
AdamStep<S> adam_begin(const AdamConfig& cfg, AdamState<S>& st) {
  st.step += 1;
  const double t = static_cast<double>(st.step);
  const double bias1 = 1.0 - std::pow(cfg.beta1, t);
  const double bias2 = 1.0 - std::pow(cfg.beta2, t);
  AdamStep<S> k;
  k.beta1 = static_cast<S>(cfg.beta1);
  k.one_minus_beta1 = static_cast<S>(1.0 - cfg.beta1);
  k.beta2 = static_cast<S>(cfg.beta2);
  k.one_minus_beta2 = static_cast<S>(1.0 - cfg.beta2);
  k.step_size = static_cast<S>(cfg.lr / bias1);
  k.bias2_sqrt = static_cast<S>(std::sqrt(bias2));
  k.eps = static_cast<S>(cfg.eps);
  return k;
}

template <class S>
void adam_update(const AdamStep<S>& k, S* params, const S* grad, S* m, S* v, Index begin, Index end) {
  // Eigen array expressions: vectorised (a plain loop with std::sqrt stays scalar without
  // -fno-math-errno) and with the step's scalars in registers
  const Index n = end - begin;
  Eigen::Map<Eigen::Array<S, Eigen::Dynamic, 1>> p_(params + begin, n), m_(m + begin, n), v_(v + begin, n);
  const Eigen::Map<const Eigen::Array<S, Eigen::Dynamic, 1>> g_(grad + begin, n);
  m_ = k.beta1 * m_ + k.one_minus_beta1 * g_;
  v_ = k.beta2 * v_ + k.one_minus_beta2 * g_ * g_;
  // torch: p += -step_size * m / (sqrt(v) / sqrt(1 - beta2^t) + eps)
  p_ -= k.step_size * m_ / (v_.sqrt() / k.bias2_sqrt + k.eps);
}

template <class S>
void adam_step(const AdamConfig& cfg, AdamState<S>& st, Vector<S>& params, const Vector<S>& grad) {
  const AdamStep<S> k = adam_begin(cfg, st);
  adam_update(k, params.data(), grad.data(), st.m.data(), st.v.data(), 0, params.size());
}

template <class S>
void polyak_update(const S* source, S* target, S tau, Index begin, Index end) {
  const Index n = end - begin;
  const Eigen::Map<const Eigen::Array<S, Eigen::Dynamic, 1>> s_(source + begin, n);
  Eigen::Map<Eigen::Array<S, Eigen::Dynamic, 1>> t_(target + begin, n);
  t_ = tau * s_ + (S(1) - tau) * t_;
}

template <class S>
double global_norm(const S* data, Index n) {
  double sum = 0;
  for (Index i = 0; i < n; ++i) sum += static_cast<double>(data[i]) * static_cast<double>(data[i]);
  return std::sqrt(sum);
}

#define CURIO_NN_OPTIM(S)                                                               \
  template struct AdamState<S>;                                                       \
  template AdamStep<S> adam_begin(const AdamConfig&, AdamState<S>&);                  \
  template void adam_update(const AdamStep<S>&, S*, const S*, S*, S*, Index, Index);  \
  template void adam_step(const AdamConfig&, AdamState<S>&, Vector<S>&, const Vector<S>&); \
  template void polyak_update(const S*, S*, S, Index, Index);                         \
  template double global_norm(const S*, Index);
CURIO_NN_OPTIM(float)
CURIO_NN_OPTIM(double)
#undef CURIO_NN_OPTIM

}  // namespace curio::nn
