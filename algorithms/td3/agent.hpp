#pragma once
// The TD3 agent (agent.cpp), and the target policy CAE on TD3 builds on (through TargetAgent).
// Its gradient step is the kernel in update.hpp.
#include <string>
#include <vector>

#include "algorithms/nn_views.hpp"
#include "algorithms/target_agent.hpp"
#include "engine/nn/noise_ahead.hpp"
#include "algorithms/td3/update.hpp"

namespace curio {

// the td3.* keys: learning rate, exploration and smoothing noise, actor delay
std::vector<ConfigKey> td3_keys();
nn::Td3Params td3_params(const AgentConfig& c, const TaskInfo& task);
double td3_flops(const AgentConfig& c, const TaskInfo& task);

class Td3Agent : public TargetAgent {
 public:
  Td3Agent(std::string name, const AgentConfig& c, const TaskInfo& task, std::uint64_t seed);

  const char* algo() const override { return name_.c_str(); }
  std::int64_t updates() const override { return state_.n_updates; }
  void act(std::span<const float> obs, int n, bool explore, Rng& rng, std::span<float> out) override;
  void update(const MiniBatch& b, Rng& rng) override { td3_step(b, rng); }
  std::span<const Metric> metrics() const override { return metrics_; }
  void visit(const StateVisitor& v) override { visit_kernel_state(state_, v); }

  // TargetAgent: mu(s) plus Gaussian noise of fixed width in action space, clipped
  Exploring exploring() const override { return Exploring::kAction; }
  std::span<const float> fixed_exploring_std() const override { return sigma_; }
  void prepare_exploring(std::span<const float> obs, int n) override { exploring_ = &mu_forward(obs, n); }
  void sample_exploring(int j, Rng& rng, nn::MatView<float> action) const override { explore_column(*exploring_, j, rng, action); }
  void update_reporting(const MiniBatch& b, Rng& rng, nn::TanhGaussianCache<float> (&at)[2]) override;

 protected:
  void td3_step(const MiniBatch& b, Rng& rng);
  // mu(s) (act_dim x n, action space) on n observations
  const nn::Matrix<float>& mu_forward(std::span<const float> obs, int n);
  // the exploring action of column j from mu (act_dim x n): mu + N(0, (noise scale)^2), clipped
  void explore_column(const nn::Matrix<float>& mu, int j, Rng& rng, nn::MatView<float> action) const;

  std::string name_;
  nn::Td3Params p_;
  nn::Td3State<float> state_;
  nn::Td3Workspace<float> ws_;
  nn::SquashSpec<float> squash_;
  nn::Td3Metrics m_;
  double exploration_noise_;
  std::vector<float> low_, high_;
  std::vector<float> sigma_;  // (act_dim) the behaviour noise's std: exploration_noise * scale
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
  const nn::Matrix<float>* exploring_ = nullptr;  // the last prepare_exploring()'s mu
  nn::NoiseAhead<float> noise_ahead_;  // last: destroyed first, waiting for its background draw
};

}  // namespace curio
