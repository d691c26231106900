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
  for (Index i = begin; i < end; ++i) {
    const S g = grad[i];
    m[i] = k.beta1 * m[i] + k.one_minus_beta1 * g;
    v[i] = k.beta2 * v[i] + k.one_minus_beta2 * g * g;
    const S denom = std::sqrt(v[i]) / k.bias2_sqrt + k.eps;  // torch: (sqrt(v) / sqrt(bc2)) + eps
    params[i] -= k.step_size * m[i] / denom;
  }
}

template <class S>
void adam_step(const AdamConfig& cfg, AdamState<S>& st, Vector<S>& params, const Vector<S>& grad) {
  const AdamStep<S> k = adam_begin(cfg, st);
  adam_update(k, params.data(), grad.data(), st.m.data(), st.v.data(), 0, params.size());
}

template <class S>
void polyak_update(const S* source, S* target, S tau, Index begin, Index end) {
  const S keep = S(1) - tau;
  for (Index i = begin; i < end; ++i) target[i] = tau * source[i] + keep * target[i];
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
