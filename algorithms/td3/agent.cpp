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
//  1. The gradient step is the kernel curio::nn::td3_update (update.hpp); this file
//     adds acting, the target-smoothing noise of each update and the defaults.
//  2. Defaults follow CleanRL / sfujim's current code: Adam lr 3e-4 for actor and critics, batch
//     256, gamma 0.99, tau 0.005, exploration sigma 0.1, target noise 0.2 clipped at 0.5, delay 2.
//  3. Only termination stops bootstrapping; time-limit truncations bootstrap.
//  4. Evaluation uses mu(s) without noise.
//  5. All noise comes from the caller's stream; update() allocates nothing. The next update's
//     target noise is drawn in the background (NoiseAhead), with the same values.
#include "algorithms/td3/agent.hpp"

#include <algorithm>
#include <cmath>

#include "algorithms/registry.hpp"

namespace curio {

std::vector<ConfigKey> td3_keys() {
  return {
      config_real("td3.learning_rate", 3e-4, 0.0, 1.0, "TD3: Adam learning rate of actor and critics"),
      config_real("td3.exploration_noise", 0.1, 0.0, 10.0, "TD3: Gaussian exploration noise, in units of the action scale"),
      config_real("td3.policy_noise", 0.2, 0.0, 10.0, "TD3: target policy smoothing noise, in units of the action scale"),
      config_real("td3.noise_clip", 0.5, 0.0, 10.0, "TD3: clip of the target smoothing noise"),
      config_int("td3.policy_frequency", 2, 1, 1000, "TD3: actor and target update every k updates (delayed policy updates)"),
  };
}

nn::Td3Params td3_params(const AgentConfig& c, const TaskInfo& task) {
  const Settings& s = c.settings;
  nn::Td3Params p;
  set_common_params(p, c, task);
  p.learning_rate = s.get_real("td3.learning_rate");
  p.policy_noise = s.get_real("td3.policy_noise");
  p.noise_clip = s.get_real("td3.noise_clip");
  p.policy_frequency = static_cast<int>(s.get_int("td3.policy_frequency"));
  return p;
}

double td3_flops(const AgentConfig& c, const TaskInfo& task) {
  const nn::Td3Params p = td3_params(c, task);
  const double pf = p.policy_frequency;
  return (nn::td3_update_flops(p, true) + (pf - 1) * nn::td3_update_flops(p, false)) / pf;
}

Td3Agent::Td3Agent(std::string name, const AgentConfig& c, const TaskInfo& task, std::uint64_t seed)
    : name_(std::move(name)),
      p_(td3_params(c, task)),
      exploration_noise_(c.settings.get_real("td3.exploration_noise")),
      noise_ahead_(1, task.act_dim, c.batch_size) {
  low_ = task.act_low;
  high_ = task.act_high;
  state_ = nn::td3_init<float>(p_, seed);
  ws_ = nn::Td3Workspace<float>(p_);
  squash_ = ws_.squash;
  noise_next_ = nn::Matrix<float>::Zero(p_.act_dim, p_.batch_size);
  for (int i = 0; i < p_.act_dim; ++i) sigma_.push_back(static_cast<float>(exploration_noise_ * squash_.scale(i)));
  metrics_ = {{"qf1_values", 0}, {"qf2_values", 0}, {"qf1_loss", 0}, {"qf2_loss", 0}, {"qf_loss", 0}, {"actor_loss", 0}};
  refresh_metrics();
}

const nn::Matrix<float>& Td3Agent::mu_forward(std::span<const float> obs, int n) {
  MuCache& c = act_caches_.get(n, [&](int cols) {
    return MuCache{nn::MlpCache<float>(state_.actor.layout(), cols), nn::Matrix<float>::Zero(p_.act_dim, cols)};
  });
  nn::mlp_forward(state_.actor, col_view(obs.data(), p_.obs_dim, n), c.mlp);
  const auto& raw = c.mlp.output();  // (act_dim x n)
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < p_.act_dim; ++i) c.mu(i, j) = std::tanh(raw(i, j)) * squash_.scale(i) + squash_.bias(i);
  return c.mu;
}

void Td3Agent::explore_column(const nn::Matrix<float>& mu, int j, Rng& rng, nn::MatView<float> action) const {
  // Gaussian exploration in units of the action scale, clipped to the bounds
  for (int i = 0; i < p_.act_dim; ++i)
    action(i, j) = std::clamp(mu(i, j) + static_cast<float>(exploration_noise_ * squash_.scale(i) * rng.normal()), low_[i],
                              high_[i]);
}

void Td3Agent::act(std::span<const float> obs, int n, bool explore, Rng& rng, std::span<float> out) {
  const nn::Matrix<float>& mu = mu_forward(obs, n);
  nn::MatView<float> action = col_view(out.data(), p_.act_dim, n);
  for (int j = 0; j < n; ++j) {
    if (explore)
      explore_column(mu, j, rng, action);
    else
      action.col(j) = mu.col(j);
  }
}

void Td3Agent::td3_step(const MiniBatch& b, Rng& rng) {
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

void Td3Agent::update_reporting(const MiniBatch& b, Rng& rng, nn::TanhGaussianCache<float> (&at)[2]) {
  for (int k : {0, 1}) {
    at[k].mean = mu_forward(k == 0 ? b.obs : b.next_obs, b.batch_size);
    for (int i = 0; i < p_.act_dim; ++i) {
      at[k].std.row(i).setConstant(sigma_[static_cast<size_t>(i)]);
      at[k].log_std.row(i).setConstant(std::log(sigma_[static_cast<size_t>(i)]));
    }
  }
  td3_step(b, rng);
}

void Td3Agent::refresh_metrics() {
  // the actor loss is the last one computed (the actor steps every policy_frequency updates)
  if (m_.actor_updated || state_.n_updates == 0) actor_loss_ = m_.actor_loss;
  const double v[] = {m_.qf1_values, m_.qf2_values, m_.qf1_loss, m_.qf2_loss, m_.qf_loss, actor_loss_};
  for (size_t i = 0; i < 6; ++i) metrics_[i].value = v[i];
}

const AlgorithmEntry& td3_algorithm() {
  static const AlgorithmEntry entry{
      "td3", "Twin Delayed DDPG (CleanRL's settings: Gaussian exploration 0.1, delayed actor)", td3_keys(),
      [](const AgentConfig& c, const TaskInfo& t, std::uint64_t seed) -> std::unique_ptr<Agent> {
        return std::make_unique<Td3Agent>("td3", c, t, seed);
      },
      td3_flops};
  return entry;
}

}  // namespace curio
