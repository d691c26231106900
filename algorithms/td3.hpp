#pragma once
// The TD3 agent (td3.cpp), shared by the algorithms that train exactly TD3 and add to it
// (CAE on TD3: cae.cpp).
#include <string>
#include <vector>

#include "algorithms/agent.hpp"
#include "algorithms/nn_views.hpp"
#include "engine/nn/noise_ahead.hpp"
#include "engine/nn/td3_update.hpp"

namespace curio {

// the td3.* keys: learning rate, exploration and smoothing noise, actor delay
std::vector<ConfigKey> td3_keys();
nn::Td3Params td3_params(const AgentConfig& c, const TaskInfo& task);
double td3_flops(const AgentConfig& c, const TaskInfo& task);

class Td3Agent : public Agent {
 public:
  Td3Agent(std::string name, const AgentConfig& c, const TaskInfo& task, std::uint64_t seed);

  const char* algo() const override { return name_.c_str(); }
  std::int64_t updates() const override { return state_.n_updates; }
  void act(std::span<const float> obs, int n, bool explore, Rng& rng, std::span<float> out) override;
  void update(const MiniBatch& b, Rng& rng) override { td3_step(b, rng); }
  std::span<const Metric> metrics() const override { return metrics_; }
  void visit(const StateVisitor& v) override { visit_kernel_state(state_, v); }

 protected:
  void td3_step(const MiniBatch& b, Rng& rng);
  // mu(s) (act_dim x n, action space) on n observations
  const nn::Matrix<float>& mu_forward(std::span<const float> obs, int n);
  // the exploring action of column j from mu (act_dim x n): mu + N(0, (noise scale)^2), clipped
  void explore_column(const nn::Matrix<float>& mu, int j, Rng& rng, nn::MatView<float> action) const;
  // TD3's behaviour noise per action dimension: exploration_noise * scale
  float exploration_sigma(int i) const { return static_cast<float>(exploration_noise_ * squash_.scale(i)); }

  std::string name_;
  nn::Td3Params p_;
  nn::Td3State<float> state_;
  nn::Td3Workspace<float> ws_;
  nn::SquashSpec<float> squash_;
  nn::Td3Metrics m_;
  double exploration_noise_;
  std::vector<float> low_, high_;
  std::vector<Metric> metrics_;  // TD3's six first; subclasses append theirs in their constructor

 private:
  struct MuCache {
    nn::MlpCache<float> mlp;
    nn::Matrix<float> mu;  // (act_dim x n)
  };
  void refresh_metrics();
  double actor_loss_ = 0;
  nn::Matrix<float> noise_next_;  // (act_dim x batch_size)
  ActCaches<MuCache> act_caches_;
  nn::NoiseAhead<float> noise_ahead_;  // last: destroyed first, waiting for its background draw
};

}  // namespace curio
