// Soft Actor-Critic (Haarnoja et al. 2018: "Soft Actor-Critic: Off-Policy Maximum Entropy Deep
// Reinforcement Learning with a Stochastic Actor", arXiv 1801.01290, and "Soft Actor-Critic
// Algorithms and Applications", arXiv 1812.05905), as CleanRL's sac_continuous_action.py does it.
//
//   policy    a = tanh(mu(s) + sigma(s) eps) * scale + bias,  eps ~ N(0, I),
//             log sigma = -5 + 3.5 (tanh(raw) + 1)  (bounded in [-5, 2])
//   critics   y = r + gamma (1 - terminated) (min_i Qbar_i(s', a') - alpha log pi(a'|s')),  a' ~ pi(.|s')
//             J(Q_i) = mean (Q_i(s, a) - y)^2
//   actor     J(pi) = mean (alpha log pi(a|s) - min_i Q_i(s, a)),  a ~ pi(.|s) reparameterised
//   alpha     J(alpha) = mean (-alpha (log pi(a|s) - |A|)),  target entropy -|A|
//   targets   Qbar_i <- tau Q_i + (1 - tau) Qbar_i after every update
//
// Implementation details:
//  1. The gradient step itself is the kernel curio::nn::sac_update (engine/nn/sac_update.hpp):
//     twin critics and targets, fixed mini-batch shards, Adam, Polyak; bit-identical for any
//     thread count. This file adds acting, the noise of each update and the defaults.
//  2. Defaults follow CleanRL: Adam, actor lr 3e-4, critics and temperature lr 1e-3, batch 256,
//     gamma 0.99, tau 0.005, autotuned alpha from 1 (log alpha = 0), one actor step per update.
//  3. Only termination stops bootstrapping (the replay's done flag); time-limit truncations
//     bootstrap from the stored true final observation.
//  4. Exploration samples the policy; evaluation uses the deterministic action tanh(mu(s)).
//  5. All noise (two N(0, I) blocks per update, one per acting call) comes from the caller's
//     stream, so a run is a function of its seed.
//  6. Buffers for acting are sized on the first call for a given number of observations and
//     reused; update() allocates nothing.
#include <algorithm>
#include <array>
#include <cmath>

#include "algorithms/agent.hpp"
#include "algorithms/nn_views.hpp"
#include "engine/error.hpp"
#include "engine/nn/sac_update.hpp"

namespace curio {
namespace {

class SacAgent final : public Agent {
 public:
  SacAgent(const AgentConfig& c, const TaskInfo& task, std::uint64_t seed) {
    p_.obs_dim = task.obs_dim;
    p_.act_dim = task.act_dim;
    p_.hidden = c.hidden;
    p_.batch_size = c.batch_size;
    p_.n_shards = resolved_shards(c);
    p_.gamma = c.gamma;
    p_.tau = c.tau;
    p_.policy_lr = c.policy_lr;
    p_.q_lr = c.q_lr;
    p_.alpha = c.alpha;
    p_.autotune = c.autotune;
    p_.policy_frequency = c.policy_frequency;
    p_.action_low.assign(task.act_low.begin(), task.act_low.end());
    p_.action_high.assign(task.act_high.begin(), task.act_high.end());
    state_ = nn::sac_init<float>(p_, seed);
    ws_ = nn::SacWorkspace<float>(p_);
    squash_ = ws_.squash;
    refresh_metrics();
  }

  const char* algo() const override { return "sac"; }
  std::int64_t updates() const override { return state_.n_updates; }

  void act(std::span<const float> obs, int n, bool explore, Rng& rng, std::span<float> out) override {
    ActCache& c = act_cache(n);
    // raw = actor(s): (2 act_dim x n)
    nn::mlp_forward(state_.actor, col_view(obs.data(), p_.obs_dim, n), c.mlp);
    const nn::ConstMatView<float> raw(c.mlp.output().data(), 2 * p_.act_dim, n, Eigen::OuterStride<>(2 * p_.act_dim));
    nn::MatView<float> action(out.data(), p_.act_dim, n, Eigen::OuterStride<>(p_.act_dim));
    if (explore) {
      // a = tanh(mu + sigma eps) * scale + bias
      for (int j = 0; j < n; ++j)
        for (int i = 0; i < p_.act_dim; ++i) c.noise(i, j) = static_cast<float>(rng.normal());
      nn::tanh_gaussian_forward(squash_, raw, nn::cview(c.noise), c.head);
      action = c.head.action;
    } else {
      // deterministic: tanh(mu) * scale + bias
      for (int j = 0; j < n; ++j)
        for (int i = 0; i < p_.act_dim; ++i)
          action(i, j) = std::tanh(raw(i, j)) * squash_.scale(i) + squash_.bias(i);
    }
  }

  void update(const MiniBatch& b, Rng& rng) override {
    // the update takes its noise from rng itself, drawn ahead of time where it can be
    nn::SacBatch<float> batch{col_view(b.obs.data(), p_.obs_dim, b.batch_size),
                              col_view(b.action.data(), p_.act_dim, b.batch_size),
                              col_view(b.reward.data(), 1, b.batch_size),
                              col_view(b.next_obs.data(), p_.obs_dim, b.batch_size),
                              col_view(b.done.data(), 1, b.batch_size),
                              nn::cview(ws_.noise_next),
                              nn::cview(ws_.noise_pi)};
    batch.noise_rng = &rng;
    nn::sac_update(p_, state_, ws_, batch, m_);
    refresh_metrics();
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
    nn::TanhGaussianCache<float> head;
    nn::Matrix<float> noise;  // (act_dim x n)
  };

  ActCache& act_cache(int n) {
    for (auto& c : act_caches_)
      if (c->n == n) return *c;
    auto c = std::make_unique<ActCache>();
    c->n = n;
    c->mlp = nn::MlpCache<float>(state_.actor.layout(), n);
    c->head = nn::TanhGaussianCache<float>(p_.act_dim, n);
    c->noise = nn::Matrix<float>::Zero(p_.act_dim, n);
    act_caches_.push_back(std::move(c));
    return *act_caches_.back();
  }

  void refresh_metrics() {
    metrics_ = {{{"qf1_values", m_.qf1_values},
                 {"qf2_values", m_.qf2_values},
                 {"qf1_loss", m_.qf1_loss},
                 {"qf2_loss", m_.qf2_loss},
                 {"qf_loss", m_.qf_loss},
                 {"actor_loss", m_.actor_loss},
                 {"alpha", m_.alpha},
                 {"alpha_loss", m_.alpha_loss}}};
  }

  nn::SacParams p_;
  nn::SacState<float> state_;
  nn::SacWorkspace<float> ws_;
  nn::SquashSpec<float> squash_;
  nn::SacMetrics m_;
  std::vector<std::unique_ptr<ActCache>> act_caches_;
  std::array<Metric, 8> metrics_{};
};

}  // namespace

std::unique_ptr<Agent> make_sac_agent(const AgentConfig& c, const TaskInfo& task, std::uint64_t seed) {
  return std::make_unique<SacAgent>(c, task, seed);
}

}  // namespace curio
