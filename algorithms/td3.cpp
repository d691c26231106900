// Twin Delayed DDPG (Fujimoto, van Hoof, Meger 2018: "Addressing Function Approximation Error in
// Actor-Critic Methods", arXiv 1802.09477), as CleanRL's td3_continuous_action.py does it.
//
//   policy    mu(s) = tanh(net(s)) * scale + bias (deterministic)
//   explore   a = clip(mu(s) + N(0, (exploration_noise * scale)^2), low, high)
//   critics   a' = clip(mu'(s') + clip(policy_noise * eps, -noise_clip, noise_clip) * scale, low, high)
//             y  = r + gamma (1 - terminated) min_i Qbar_i(s', a');  J(Q_i) = mean (Q_i(s, a) - y)^2
//   actor     every policy_frequency (2) updates: J(mu) = -mean Q_1(s, mu(s))
//   targets   with the actor step: mu' <- tau mu + (1 - tau) mu',  Qbar_i <- tau Q_i + (1 - tau) Qbar_i
//
// Implementation details:
//  1. The gradient step is the kernel curio::nn::td3_update (engine/nn/td3_update.hpp); this file
//     adds acting, the target-smoothing noise of each update and the defaults.
//  2. Defaults follow CleanRL / sfujim's current code: Adam lr 3e-4 for actor and critics, batch
//     256, gamma 0.99, tau 0.005, exploration sigma 0.1, target noise 0.2 clipped at 0.5, delay 2.
//  3. Only termination stops bootstrapping; time-limit truncations bootstrap.
//  4. Evaluation uses mu(s) without noise.
//  5. All noise comes from the caller's stream; update() allocates nothing. The next update's
//     target noise is drawn in the background (NoiseAhead), with the same values.
#include <algorithm>
#include <array>
#include <cmath>

#include "algorithms/agent.hpp"
#include "algorithms/nn_views.hpp"
#include "engine/nn/noise_ahead.hpp"
#include "engine/nn/td3_update.hpp"

namespace curio {
namespace {

class Td3Agent final : public Agent {
 public:
  Td3Agent(const AgentConfig& c, const TaskInfo& task, std::uint64_t seed)
      : exploration_noise_(c.exploration_noise), noise_ahead_(1, task.act_dim, c.batch_size) {
    p_.obs_dim = task.obs_dim;
    p_.act_dim = task.act_dim;
    p_.hidden = c.hidden;
    p_.batch_size = c.batch_size;
    p_.n_shards = resolved_shards(c);
    p_.gamma = c.gamma;
    p_.tau = c.tau;
    p_.learning_rate = c.learning_rate;
    p_.policy_noise = c.policy_noise;
    p_.noise_clip = c.noise_clip;
    p_.policy_frequency = c.policy_frequency;
    p_.action_low.assign(task.act_low.begin(), task.act_low.end());
    p_.action_high.assign(task.act_high.begin(), task.act_high.end());
    low_ = task.act_low;
    high_ = task.act_high;
    state_ = nn::td3_init<float>(p_, seed);
    ws_ = nn::Td3Workspace<float>(p_);
    squash_ = ws_.squash;
    noise_next_ = nn::Matrix<float>::Zero(p_.act_dim, p_.batch_size);
    refresh_metrics();
  }

  const char* algo() const override { return "td3"; }
  std::int64_t updates() const override { return state_.n_updates; }

  void act(std::span<const float> obs, int n, bool explore, Rng& rng, std::span<float> out) override {
    ActCache& c = act_cache(n);
    nn::mlp_forward(state_.actor, col_view(obs.data(), p_.obs_dim, n), c.mlp);
    nn::MatView<float> action(out.data(), p_.act_dim, n, Eigen::OuterStride<>(p_.act_dim));
    const auto& raw = c.mlp.output();  // (act_dim x n)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < p_.act_dim; ++i) {
        float a = std::tanh(raw(i, j)) * squash_.scale(i) + squash_.bias(i);
        // Gaussian exploration in units of the action scale, clipped to the bounds
        if (explore) a = std::clamp(a + static_cast<float>(exploration_noise_ * squash_.scale(i) * rng.normal()), low_[i], high_[i]);
        action(i, j) = a;
      }
  }

  void update(const MiniBatch& b, Rng& rng) override {
    nn::Matrix<float>* const noise[] = {&noise_next_};
    noise_ahead_.take(rng, noise);
    const nn::Td3Batch<float> batch{col_view(b.obs.data(), p_.obs_dim, b.batch_size),
                                    col_view(b.action.data(), p_.act_dim, b.batch_size),
                                    col_view(b.reward.data(), 1, b.batch_size),
                                    col_view(b.next_obs.data(), p_.obs_dim, b.batch_size),
                                    col_view(b.done.data(), 1, b.batch_size),
                                    nn::cview(noise_next_)};
    nn::td3_update(p_, state_, ws_, batch, m_);
    refresh_metrics();
    noise_ahead_.start(rng);  // the next update's noise, drawn while the trainer steps the env
  }

  std::span<const Metric> metrics() const override { return metrics_; }

  void visit(const FloatVisitor& f, const IntVisitor& g) override {
    state_.visit([&](const std::string& name, nn::TensorRef<float> t) { f(name, t.data, t.rows, t.cols); },
                 [&](const std::string& name, std::int64_t& v) { g(name, v); });
  }

 private:
  struct ActCache {
    int n = 0;
    nn::MlpCache<float> mlp;
  };

  ActCache& act_cache(int n) {
    for (auto& c : act_caches_)
      if (c->n == n) return *c;
    auto c = std::make_unique<ActCache>();
    c->n = n;
    c->mlp = nn::MlpCache<float>(state_.actor.layout(), n);
    act_caches_.push_back(std::move(c));
    return *act_caches_.back();
  }

  void refresh_metrics() {
    // the actor loss is the last one computed (the actor steps every policy_frequency updates)
    if (m_.actor_updated || state_.n_updates == 0) actor_loss_ = m_.actor_loss;
    metrics_ = {{{"qf1_values", m_.qf1_values},
                 {"qf2_values", m_.qf2_values},
                 {"qf1_loss", m_.qf1_loss},
                 {"qf2_loss", m_.qf2_loss},
                 {"qf_loss", m_.qf_loss},
                 {"actor_loss", actor_loss_}}};
  }

  nn::Td3Params p_;
  nn::Td3State<float> state_;
  nn::Td3Workspace<float> ws_;
  nn::SquashSpec<float> squash_;
  nn::Td3Metrics m_;
  double exploration_noise_;
  double actor_loss_ = 0;
  std::vector<float> low_, high_;
  nn::Matrix<float> noise_next_;  // (act_dim x batch_size)
  std::vector<std::unique_ptr<ActCache>> act_caches_;
  std::array<Metric, 6> metrics_{};
  nn::NoiseAhead<float> noise_ahead_;  // last: destroyed first, waiting for its background draw
};

}  // namespace

std::unique_ptr<Agent> make_td3_agent(const AgentConfig& c, const TaskInfo& task, std::uint64_t seed) {
  return std::make_unique<Td3Agent>(c, task, seed);
}

}  // namespace curio
