#pragma once
// What the agents share around the nn kernels: views of row-major (n x dim) buffers — the env
// pool's batches and the replay's mini-batches — as column-major (dim x n) matrices without a
// copy; per-size caches for acting; and the adapter from a kernel state's visit to StateVisitor.
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "algorithms/agent.hpp"
#include "engine/nn/eigen.hpp"
#include "engine/nn/heads.hpp"
#include "engine/rng.hpp"

namespace curio {

inline nn::ConstMatView<float> col_view(const float* data, int dim, int n) {
  return nn::ConstMatView<float>(data, dim, n, Eigen::OuterStride<>(dim));
}
inline nn::MatView<float> col_view(float* data, int dim, int n) {
  return nn::MatView<float>(data, dim, n, Eigen::OuterStride<>(dim));
}

// column j of a tanh-Gaussian's action: a = tanh(mean + std eps) * scale + bias, one N(0, 1) draw
// from rng per action dimension, in order (the exploring samples of SAC's relatives)
inline void sample_tanh_column(const nn::SquashSpec<float>& sq, const nn::Matrix<float>& mean, const nn::Matrix<float>& std,
                               int j, Rng& rng, nn::MatView<float> action) {
  for (int i = 0; i < sq.act_dim; ++i) {
    const float u = mean(i, j) + std(i, j) * static_cast<float>(rng.normal());
    action(i, j) = std::tanh(u) * sq.scale(i) + sq.bias(i);
  }
}

// the fields every actor-critic kernel's Params shares, from the common configuration
template <class Params>
void set_common_params(Params& p, const AgentConfig& c, const TaskInfo& task) {
  p.obs_dim = task.obs_dim;
  p.act_dim = task.act_dim;
  p.hidden = c.hidden;
  p.layer_norm = c.layer_norm;
  p.batch_size = c.batch_size;
  p.n_shards = resolved_shards(c);
  p.gamma = c.gamma;
  p.tau = c.tau;
  p.action_low.assign(task.act_low.begin(), task.act_low.end());
  p.action_high.assign(task.act_high.begin(), task.act_high.end());
}

// acting buffers, built on the first call for a number of observations (the training pool's,
// the evaluation pool's, the checkpoint probe's) and reused: no allocation after warm-up
template <class Cache>
class ActCaches {
 public:
  template <class Make>
  Cache& get(int n, Make&& make) {
    for (auto& [size, cache] : caches_)
      if (size == n) return *cache;
    caches_.emplace_back(n, std::make_unique<Cache>(make(n)));
    return *caches_.back().second;
  }

 private:
  std::vector<std::pair<int, std::unique_ptr<Cache>>> caches_;
};

// a kernel state's visit(f, g) (TensorRef tensors, int64 counters) seen through a StateVisitor,
// names prefixed with `prefix`
template <class State>
void visit_kernel_state(State& state, const StateVisitor& v, const std::string& prefix = "") {
  state.visit(
      [&](const std::string& name, nn::TensorRef<float> t) {
        if (v.tensor) v.tensor(prefix + name, t.data, t.rows, t.cols);
      },
      [&](const std::string& name, std::int64_t& c) {
        if (v.counter) v.counter(prefix + name, c);
      });
}

}  // namespace curio
