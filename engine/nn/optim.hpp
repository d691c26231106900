#pragma once
// Adam (PyTorch semantics), Polyak averaging, parameter copy and norms on flat parameter vectors.
//
// Adam, step t = t + 1 (torch.optim.Adam, no weight decay, not amsgrad):
//   m = beta1 m + (1 - beta1) g;  v = beta2 v + (1 - beta2) g^2
//   p = p - (lr / (1 - beta1^t)) m / (sqrt(v) / sqrt(1 - beta2^t) + eps)
// Polyak: target = tau source + (1 - tau) target.
#include <cstdint>
#include <functional>
#include <string>

#include "engine/nn/eigen.hpp"

namespace curio::nn {

struct AdamConfig {
  double lr = 3e-4;
  double beta1 = 0.9;
  double beta2 = 0.999;
  double eps = 1e-8;
};

// what a checkpoint holds for one optimiser
template <class S>
struct AdamState {
  AdamState() = default;
  explicit AdamState(Index n_params) : m(Vector<S>::Zero(n_params)), v(Vector<S>::Zero(n_params)) {}
  Vector<S> m;             // (n_params) first moment
  Vector<S> v;             // (n_params) second moment
  std::int64_t step = 0;   // steps taken
  void visit(const std::string& prefix, const std::function<void(const std::string&, TensorRef<S>)>& f,
             const std::function<void(const std::string&, std::int64_t&)>& g);
};

// the per-step scalars of Adam (computed in double, as torch does with Python floats)
template <class S>
struct AdamStep {
  S beta1, one_minus_beta1, beta2, one_minus_beta2, step_size, bias2_sqrt, eps;
};

// advance the step count and return this step's scalars
template <class S>
AdamStep<S> adam_begin(const AdamConfig& cfg, AdamState<S>& st);

// update parameters [begin, end) with gradient g (elementwise: any cut gives the same result)
template <class S>
void adam_update(const AdamStep<S>& k, S* params, const S* grad, S* m, S* v, Index begin, Index end);

// one whole step on one thread
template <class S>
void adam_step(const AdamConfig& cfg, AdamState<S>& st, Vector<S>& params, const Vector<S>& grad);

// target = tau source + (1 - tau) target on [begin, end)
template <class S>
void polyak_update(const S* source, S* target, S tau, Index begin, Index end);

// sqrt(sum of squares), accumulated in double
template <class S>
double global_norm(const S* data, Index n);

}  // namespace curio::nn
