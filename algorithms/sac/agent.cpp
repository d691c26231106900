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
//  1. The gradient step itself is the kernel curio::nn::sac_update (update.hpp):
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
#include "algorithms/sac/agent.hpp"

#include <cmath>

#include "algorithms/registry.hpp"

namespace curio {

std::vector<ConfigKey> sac_keys() {
  return {
      config_real("sac.policy_lr", 3e-4, 0.0, 1.0, "SAC: Adam learning rate of the actor"),
      config_real("sac.q_lr", 1e-3, 0.0, 1.0, "SAC: Adam learning rate of the critics and the temperature"),
      config_real("sac.alpha", 1.0, 0.0, 1e6, "SAC: initial temperature (fixed when autotune = false)"),
      config_bool("sac.autotune", true, "SAC: learn the temperature towards the target entropy -|A|"),
      config_int("sac.policy_frequency", 1, 1, 1000, "SAC: actor and temperature step every k updates"),
  };
}

nn::SacParams sac_params(const AgentConfig& c, const TaskInfo& task) {
  const Settings& s = c.settings;
  nn::SacParams p;
  set_common_params(p, c, task);
  p.policy_lr = s.get_real("sac.policy_lr");
  p.q_lr = s.get_real("sac.q_lr");
  p.alpha = s.get_real("sac.alpha");
  p.autotune = s.get_bool("sac.autotune");
  p.policy_frequency = static_cast<int>(s.get_int("sac.policy_frequency"));
  return p;
}

double sac_flops(const AgentConfig& c, const TaskInfo& task) {
  const nn::SacParams p = sac_params(c, task);
  const double pf = p.policy_frequency;
  return (nn::sac_update_flops(p, true) + (pf - 1) * nn::sac_update_flops(p, false)) / pf;
}

SacAgent::SacAgent(std::string name, const AgentConfig& c, const TaskInfo& task, std::uint64_t seed)
    : name_(std::move(name)), p_(sac_params(c, task)) {
  state_ = nn::sac_init<float>(p_, seed);
  ws_ = nn::SacWorkspace<float>(p_);
  squash_ = ws_.squash;
  metrics_ = {{"qf1_values", 0}, {"qf2_values", 0}, {"qf1_loss", 0}, {"qf2_loss", 0},
              {"qf_loss", 0},    {"actor_loss", 0}, {"alpha", 0},    {"alpha_loss", 0}};
  refresh_metrics();
}

SacAgent::ActCache& SacAgent::act_forward(std::span<const float> obs, int n) {
  ActCache& c = act_caches_.get(n, [&](int cols) {
    return ActCache{nn::MlpCache<float>(state_.actor.layout(), cols), nn::TanhGaussianCache<float>(p_.act_dim, cols),
                    nn::Matrix<float>::Zero(p_.act_dim, cols)};
  });
  // raw = actor(s): (2 act_dim x n)
  nn::mlp_forward(state_.actor, col_view(obs.data(), p_.obs_dim, n), c.mlp);
  return c;
}

void SacAgent::act(std::span<const float> obs, int n, bool explore, Rng& rng, std::span<float> out) {
  ActCache& c = act_forward(obs, n);
  const nn::ConstMatView<float> raw(c.mlp.output().data(), 2 * p_.act_dim, n, Eigen::OuterStride<>(2 * p_.act_dim));
  nn::MatView<float> action = col_view(out.data(), p_.act_dim, n);
  if (explore) {
    // a = tanh(mu + sigma eps) * scale + bias
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < p_.act_dim; ++i) c.noise(i, j) = static_cast<float>(rng.normal());
    nn::tanh_gaussian_forward(squash_, raw, nn::cview(c.noise), c.head);
    action = c.head.action;
  } else {
    // deterministic: tanh(mu) * scale + bias
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < p_.act_dim; ++i) action(i, j) = std::tanh(raw(i, j)) * squash_.scale(i) + squash_.bias(i);
  }
}

void SacAgent::sac_step(const MiniBatch& b, const float* rewards, Rng& rng) {
  // the update takes its noise from rng itself, drawn ahead of time where it can be
  nn::SacBatch<float> batch{col_view(b.obs.data(), p_.obs_dim, b.batch_size),
                            col_view(b.action.data(), p_.act_dim, b.batch_size),
                            col_view(rewards, 1, b.batch_size),
                            col_view(b.next_obs.data(), p_.obs_dim, b.batch_size),
                            col_view(b.done.data(), 1, b.batch_size),
                            nn::cview(ws_.noise_next),
                            nn::cview(ws_.noise_pi)};
  batch.noise_rng = &rng;
  nn::sac_update(p_, state_, ws_, batch, m_);
  refresh_metrics();
}

void SacAgent::prepare_exploring(std::span<const float> obs, int n) {
  ActCache& t = act_forward(obs, n);
  const nn::ConstMatView<float> raw(t.mlp.output().data(), 2 * p_.act_dim, n, Eigen::OuterStride<>(2 * p_.act_dim));
  nn::tanh_gaussian_stats(squash_, raw, t.head);
  exploring_ = &t.head;
}

void SacAgent::sample_exploring(int j, Rng& rng, nn::MatView<float> action) const {
  sample_tanh_column(squash_, exploring_->mean, exploring_->std, j, rng, action);
}

void SacAgent::update_reporting(const MiniBatch& b, Rng& rng, nn::TanhGaussianCache<float> (&at)[2]) {
  sac_step(b, b.reward.data(), rng);
  if (m_.actor_updated) {
    // the kernel's own passes before its step: heads (s') and heads_pi (s), per shard
    for (size_t s = 0; s < ws_.shards.size(); ++s) {
      const auto& sh = ws_.shards[s];
      for (auto [k, h] : {std::pair{0, &ws_.heads_pi[s]}, std::pair{1, &ws_.heads[s]}}) {
        at[k].mean.middleCols(sh.col0, sh.cols) = h->mean;
        at[k].log_std.middleCols(sh.col0, sh.cols) = h->log_std;
        at[k].std.middleCols(sh.col0, sh.cols) = h->std;
      }
    }
  } else {
    // no actor step (sac.policy_frequency > 1): the actor is as it was, so recompute
    for (int k : {0, 1}) {
      const auto& raw = act_forward(k == 0 ? b.obs : b.next_obs, b.batch_size).mlp.output();
      nn::tanh_gaussian_stats(squash_, nn::cview(raw), at[k]);
    }
  }
}

void SacAgent::refresh_metrics() {
  const double v[] = {m_.qf1_values, m_.qf2_values, m_.qf1_loss,   m_.qf2_loss,
                      m_.qf_loss,    m_.actor_loss, m_.alpha,      m_.alpha_loss};
  for (size_t i = 0; i < 8; ++i) metrics_[i].value = v[i];
}

const AlgorithmEntry& sac_algorithm() {
  static const AlgorithmEntry entry{
      "sac", "Soft Actor-Critic (CleanRL's settings: automatic temperature, twin critics)", sac_keys(),
      [](const AgentConfig& c, const TaskInfo& t, std::uint64_t seed) -> std::unique_ptr<Agent> {
        return std::make_unique<SacAgent>("sac", c, t, seed);
      },
      sac_flops};
  return entry;
}

}  // namespace curio
