#pragma once
// The SAC agent (agent.cpp), shared by the algorithms that train exactly SAC and change only what
// they act with (OAC) or the reward they train on (SAC + intrinsic bonus), and the target policy
// CAE builds on (through TargetAgent). Its gradient step is the kernel in update.hpp.
#include <string>
#include <vector>

#include "algorithms/nn_views.hpp"
#include "algorithms/sac/update.hpp"
#include "algorithms/target_agent.hpp"

namespace curio {

// the sac.* keys: learning rates, temperature, actor delay
std::vector<ConfigKey> sac_keys();
// the kernel parameters of a SAC agent for a task
nn::SacParams sac_params(const AgentConfig& c, const TaskInfo& task);
double sac_flops(const AgentConfig& c, const TaskInfo& task);

class SacAgent : public TargetAgent {
 public:
  SacAgent(std::string name, const AgentConfig& c, const TaskInfo& task, std::uint64_t seed);

  const char* algo() const override { return name_.c_str(); }
  std::int64_t updates() const override { return state_.n_updates; }
  void act(std::span<const float> obs, int n, bool explore, Rng& rng, std::span<float> out) override;
  void update(const MiniBatch& b, Rng& rng) override { sac_step(b, b.reward.data(), rng); }
  std::span<const Metric> metrics() const override { return metrics_; }
  void visit(const StateVisitor& v) override { visit_kernel_state(state_, v); }

  // TargetAgent: a sample of the policy, with the state-dependent Gaussians before the tanh
  Exploring exploring() const override { return Exploring::kSquashed; }
  const nn::Mlp<float>* squashed_actor() const override { return &state_.actor; }
  void prepare_exploring(std::span<const float> obs, int n) override;
  void sample_exploring(int j, Rng& rng, nn::MatView<float> action) const override;
  void update_reporting(const MiniBatch& b, Rng& rng, nn::TanhGaussianCache<float> (&at)[2]) override;
  nn::SacWorkspace<float>* shared_workspace() override { return &ws_; }

 protected:
  // one SAC update on the mini-batch with the given rewards (batch_size) in place of its own
  void sac_step(const MiniBatch& b, const float* rewards, Rng& rng);

  // the actor's raw output (2 act_dim x n: pre-tanh mean, raw log-std) on n observations
  struct ActCache {
    nn::MlpCache<float> mlp;
    nn::TanhGaussianCache<float> head;
    nn::Matrix<float> noise;  // (act_dim x n)
  };
  ActCache& act_forward(std::span<const float> obs, int n);

  std::string name_;
  nn::SacParams p_;
  nn::SacState<float> state_;
  nn::SacWorkspace<float> ws_;
  nn::SquashSpec<float> squash_;
  nn::SacMetrics m_;
  ActCaches<ActCache> act_caches_;
  std::vector<Metric> metrics_;  // SAC's eight first; subclasses append theirs in their constructor

 private:
  void refresh_metrics();
  const nn::TanhGaussianCache<float>* exploring_ = nullptr;  // the last prepare_exploring()'s
};

}  // namespace curio
