// Curiosity Augmented Exploration with SAC as the base algorithm (`--algo cae-sac`): the seed
// paper's method as docs/method.md §7 corrects it.
//
//   target    pi_theta: exactly SAC on the extrinsic reward r (the evaluated policy)
//   explorer  pi_phi, its twin critics Q_psi and targets, trained on z~ with its own temperature
//             alpha_phi and the leash (1/beta) KL(pi_phi || pi_theta):
//               y    = z~ + gamma (1 - d) [ min_i Qbar_psi_i(s', a') - alpha_phi log pi_phi(a'|s') - (1/beta) KL(s') ]
//               J(phi) = mean [ alpha_phi log pi_phi(a|s) - min_i Q_psi_i(s, a) + (1/beta) KL(s) ]
//             KL(s) = KL(N_phi(.|s) || N_theta(.|s)) in closed form: the shared tanh bijection
//             leaves the KL of the squashed policies equal to that of their Gaussians
//   acting    each env's action from pi_phi with probability eta, else from pi_theta: drawn per
//             step (cae.mixing = step, the paper) or once per episode (episode); the component
//             that acted is recorded in the replay buffer (ReplaySource: 0 = pi_theta, 1 = pi_phi)
//   evaluate  tanh(mu_theta(s)) scale + bias, as SAC
//
// Implementation details:
//  1. The explorer is a SAC kernel state (nn::sac_update) trained on the reward
//     r_eff = z~ - gamma (1 - d) (1/beta) KL(s'): with the closed-form KL the leash's bootstrapped
//     part depends on s' only, so folding it into the reward gives exactly the critic target above.
//     The actor's KL term enters through the kernel's actor_extra hook (its gradient into the
//     explorer's mean and log-std, per shard).
//  2. pi_theta in the leash is the target policy after this update's SAC step (no gradient).
//  3. phi starts as a copy of theta (KL = 0); the explorer's critics are its own, initialised
//     from streams (seed, kInit, 10 / 11 / 12); its update noise comes from its own stream.
//  4. eta = 0 leaves every draw of the sampler and learner streams as SAC's: the target policy,
//     its critics and the evaluations are then bit-identical to `--algo sac` with the same seed.
//  5. z~ is the intrinsic model's (algorithms/intrinsic.hpp), recomputed on each mini-batch.
//  6. explore/explorer_fraction: the explorer's share of the exploring actions taken since the
//     previous update (those of a checkpoint's probe included).
//  7. Per-episode mixing draws env i's component of episode k from the stream (seed, kEpisode,
//     (i << 40) + k): a pure function of the seed and the episode, so the choice needs no state of
//     its own, resumes exactly and does not depend on threads. act() without episode ids (the
//     checkpoint probe, benchmarks) takes row j as episode 0 of env j.
//  8. cae.kl = sample: the leash is the one-sample log-ratio log N_phi(u) - log N_theta(u) at the
//     explorer's pre-tanh sample u (never atanh of an action): in the actor loss at the kernel's
//     reparameterised sample, in the critic target at a sample of pi_phi(.|s') drawn from the
//     explorer's stream (an unbiased estimate of KL(s'), independent of the kernel's a').
//  9. cae.intrinsic = none sets z = 0: the mixture and the leash alone (the model is not trained).
// 10. eta anneals linearly to cae.eta_end over cae.eta_anneal updates when that is > 0 (a function
//     of the update count, which the checkpoint holds).
#include <algorithm>
#include <cmath>
#include <functional>
#include <memory>

#include "algorithms/intrinsic.hpp"
#include "algorithms/registry.hpp"
#include "algorithms/sac.hpp"

namespace curio {
namespace {

std::vector<ConfigKey> cae_keys() {
  std::vector<ConfigKey> keys = sac_keys();
  for (ConfigKey& k : intrinsic_keys()) keys.push_back(std::move(k));
  keys.push_back(config_real("cae.eta", 0.5, 0.0, 1.0, "CAE: probability that an action comes from the explorer pi_phi (else the target pi_theta)"));
  keys.push_back(config_real("cae.beta", 1.0, 1e-6, 1e6, "CAE: the leash (1/beta) KL(pi_phi || pi_theta); larger beta = weaker leash"));
  keys.push_back(config_real("cae.alpha", 0.2, 0.0, 1e6, "CAE: the explorer's initial (or, without autotune, fixed) temperature"));
  keys.push_back(config_bool("cae.autotune", true, "CAE: learn the explorer's temperature towards the target entropy -|A|"));
  keys.push_back(config_enum("cae.mixing", "step", {"step", "episode"},
                             "CAE: draw the acting policy for every step (the paper) or once per episode and env"));
  keys.push_back(config_enum("cae.kl", "closed", {"closed", "sample"},
                             "CAE: the leash's KL in closed form (Gaussians) or as the one-sample log-ratio at the explorer's pre-tanh sample"));
  keys.push_back(config_enum("cae.intrinsic", "model", {"model", "none"},
                             "CAE: the explorer's reward: model = z~ of the intrinsic.* model, none = 0 (the mixture and the leash alone)"));
  keys.push_back(config_real("cae.eta_end", 0.0, 0.0, 1.0, "CAE: eta at the end of the anneal (cae.eta_anneal > 0)"));
  keys.push_back(config_int("cae.eta_anneal", 0, 0, 1000000000000LL,
                            "CAE: updates over which eta falls linearly from cae.eta to cae.eta_end; 0 = constant eta"));
  return keys;
}

class CaeSacAgent final : public SacAgent {
 public:
  CaeSacAgent(const AgentConfig& c, const TaskInfo& task, std::uint64_t seed)
      : SacAgent("cae-sac", c, task, seed),
        eta_(c.settings.get_real("cae.eta")),
        eta_end_(c.settings.get_real("cae.eta_end")),
        eta_anneal_(c.settings.get_int("cae.eta_anneal")),
        inv_beta_(1.0 / c.settings.get_real("cae.beta")),
        per_episode_(c.settings.get_string("cae.mixing") == "episode"),
        sample_kl_(c.settings.get_string("cae.kl") == "sample"),
        intrinsic_(c.settings.get_string("cae.intrinsic") == "model"),
        seed_(seed),
        model_(c.settings, task, c.batch_size, resolved_shards(c), seed),
        explorer_rng_(seed, StreamPurpose::kLearner, 7) {
    ep_ = p_;
    ep_.alpha = c.settings.get_real("cae.alpha");
    ep_.autotune = c.settings.get_bool("cae.autotune");
    explorer_ = nn::sac_init<float>(ep_, seed ^ 0x6361655f65787031ULL);  // its own critics
    explorer_.actor = state_.actor;                                       // phi = theta: KL starts at 0
    ews_ = nn::SacWorkspace<float>(ep_);
    const int B = c.batch_size;
    z_.assign(static_cast<size_t>(B), 0.f);
    reward_.assign(static_cast<size_t>(B), 0.f);
    theta_next_ = nn::TanhGaussianCache<float>(p_.act_dim, B);
    phi_next_ = nn::TanhGaussianCache<float>(p_.act_dim, B);
    mlp_next_ = nn::MlpCache<float>(state_.actor.layout(), B);
    kl_next_ = nn::Matrix<float>::Zero(1, B);
    noise_next_ = nn::Matrix<float>::Zero(p_.act_dim, B);
    for (const auto& sh : ews_.shards) {
      theta_pi_.emplace_back(p_.act_dim, sh.cols);
      kl_pi_.push_back(nn::Matrix<float>::Zero(1, sh.cols));
    }
    mlp_pi_ = nn::MlpCache<float>(state_.actor.layout(), B);
    theta_all_ = nn::TanhGaussianCache<float>(p_.act_dim, B);
    actor_extra_ = [this](int s, int col0, int cols, nn::TanhGaussianCache<float>& head) {
      // (1/beta) KL(N_phi || N_theta) at s, its gradient into the explorer's head
      const float coef = static_cast<float>(inv_beta_) / static_cast<float>(ep_.batch_size);
      auto& theta = theta_pi_[static_cast<size_t>(s)];
      auto kl = nn::view(kl_pi_[static_cast<size_t>(s)]);
      if (sample_kl_)
        nn::gaussian_log_ratio(head, theta, coef, kl);
      else
        nn::gaussian_kl(head, theta, coef, false, kl);
      (void)col0;
      (void)cols;
      return static_cast<double>(kl_pi_[static_cast<size_t>(s)].sum()) * inv_beta_ / ep_.batch_size;
    };
    first_ = metrics_.size();
    for (const char* name : {"explore/kl", "explore/explorer_entropy", "explore/explorer_fraction",
                             "explore/intrinsic_reward", "explore/intrinsic_reward_scaled", "explore/explorer_qf1_values",
                             "explore/explorer_qf_loss", "explore/explorer_actor_loss", "explore/explorer_alpha"})
      metrics_.push_back({name, 0});
  }

  void act(std::span<const float> obs, int n, bool explore, Rng& rng, std::span<float> out) override {
    if (!explore) return SacAgent::act(obs, n, explore, rng, out);
    mixed_act(obs, n, rng, out, {}, {});
  }

  void act_training(std::span<const float> obs, int n, Rng& rng, std::span<float> out, const ActStep& step) override {
    mixed_act(obs, n, rng, out, step.episode_id, step.source);
  }

  // eta after u updates
  double eta_at(std::int64_t u) const {
    if (eta_anneal_ <= 0) return eta_;
    const double t = std::min(1.0, static_cast<double>(u) / static_cast<double>(eta_anneal_));
    return eta_ + (eta_end_ - eta_) * t;
  }

  void observe(std::span<const float> obs, int n) override {
    if (intrinsic_) model_.observe(obs, n);
  }

  void update(const MiniBatch& b, Rng& rng) override {
    const int B = b.batch_size;
    // the target: SAC on the extrinsic reward
    if (intrinsic_) model_.rewards(b, z_.data());
    sac_step(b, b.reward.data(), rng);
    // the target's and the explorer's Gaussians at s' (no gradient): KL(s') for the critic target
    const auto obs_next = col_view(b.next_obs.data(), p_.obs_dim, B);
    nn::mlp_forward(state_.actor, obs_next, mlp_next_);
    nn::tanh_gaussian_stats(squash_, nn::cview(mlp_next_.output()), theta_next_);
    nn::mlp_forward(explorer_.actor, obs_next, mlp_next_);
    if (sample_kl_) {
      for (int j = 0; j < B; ++j)
        for (int i = 0; i < p_.act_dim; ++i) noise_next_(i, j) = static_cast<float>(explorer_rng_.normal());
      nn::tanh_gaussian_forward(squash_, nn::cview(mlp_next_.output()), nn::cview(noise_next_), phi_next_);
      phi_next_.zero_grads();
      nn::gaussian_log_ratio(phi_next_, theta_next_, 0.f, nn::view(kl_next_));
    } else {
      nn::tanh_gaussian_stats(squash_, nn::cview(mlp_next_.output()), phi_next_);
      phi_next_.zero_grads();
      nn::gaussian_kl(phi_next_, theta_next_, 0.f, false, nn::view(kl_next_));
    }
    const float g = static_cast<float>(p_.gamma), ib = static_cast<float>(inv_beta_);
    for (int j = 0; j < B; ++j) reward_[j] = z_[j] - g * (1.f - b.done[j]) * ib * kl_next_(0, j);
    // the target's Gaussian at s, per shard of the explorer's actor step
    nn::mlp_forward(state_.actor, col_view(b.obs.data(), p_.obs_dim, B), mlp_pi_);
    nn::tanh_gaussian_stats(squash_, nn::cview(mlp_pi_.output()), theta_all_);
    for (size_t s = 0; s < ews_.shards.size(); ++s) {
      const auto& sh = ews_.shards[s];
      theta_pi_[s].mean = theta_all_.mean.middleCols(sh.col0, sh.cols);
      theta_pi_[s].log_std = theta_all_.log_std.middleCols(sh.col0, sh.cols);
      theta_pi_[s].std = theta_all_.std.middleCols(sh.col0, sh.cols);
    }
    // the explorer: SAC on r_eff with the KL term in its actor loss
    nn::SacBatch<float> eb{col_view(b.obs.data(), p_.obs_dim, B), col_view(b.action.data(), p_.act_dim, B),
                           col_view(static_cast<const float*>(reward_.data()), 1, B), obs_next, col_view(b.done.data(), 1, B),
                           nn::cview(ews_.noise_next), nn::cview(ews_.noise_pi)};
    eb.noise_rng = &explorer_rng_;
    eb.actor_extra = &actor_extra_;
    nn::sac_update(ep_, explorer_, ews_, eb, em_);
    if (intrinsic_) model_.train();
    double kl = 0;
    for (int j = 0; j < B; ++j) kl += kl_next_(0, j);
    const double v[] = {kl / B,
                        -em_.log_pi,
                        actions_ > 0 ? static_cast<double>(explorer_actions_) / static_cast<double>(actions_) : fraction_,
                        intrinsic_ ? model_.raw_mean() : 0.0,
                        intrinsic_ ? model_.scaled_mean() : 0.0,
                        em_.qf1_values,
                        em_.qf_loss,
                        em_.actor_loss + em_.actor_extra,
                        em_.alpha};
    for (size_t i = 0; i < 9; ++i) metrics_[first_ + i].value = v[i];
    fraction_ = v[2];
    explorer_actions_ = actions_ = 0;
  }

  void visit(const StateVisitor& v) override {
    SacAgent::visit(v);
    visit_kernel_state(explorer_, v, "explorer/");
    model_.visit(v);
    if (v.rng) v.rng("explorer/noise_rng", explorer_rng_.mutable_state());
  }

 private:
  // the exploring actions: per env pi_phi or pi_theta (module comment 1 and 7); sources, when
  // given, gets each env's ReplaySource
  void mixed_act(std::span<const float> obs, int n, Rng& rng, std::span<float> out, std::span<const std::int64_t> episode,
                 std::span<std::uint8_t> source) {
    const double eta = eta_at(updates());
    if (eta <= 0) {
      // every draw as SAC's (module comment 4)
      SacAgent::act(obs, n, true, rng, out);
      if (!source.empty()) std::fill_n(source.begin(), n, static_cast<std::uint8_t>(ReplaySource::kPolicy));
      return;
    }
    ActCache& t = act_forward(obs, n);
    ActCache& e = explorer_cache(obs, n);
    const nn::ConstMatView<float> rt(t.mlp.output().data(), 2 * p_.act_dim, n, Eigen::OuterStride<>(2 * p_.act_dim));
    const nn::ConstMatView<float> re(e.mlp.output().data(), 2 * p_.act_dim, n, Eigen::OuterStride<>(2 * p_.act_dim));
    nn::tanh_gaussian_stats(squash_, rt, t.head);
    nn::tanh_gaussian_stats(squash_, re, e.head);
    nn::MatView<float> action = col_view(out.data(), p_.act_dim, n);
    for (int j = 0; j < n; ++j) {
      bool phi;
      if (per_episode_) {
        const std::int64_t k = episode.empty() ? 0 : episode[static_cast<size_t>(j)];
        const std::uint64_t index = (static_cast<std::uint64_t>(j) << 40) + static_cast<std::uint64_t>(k);
        phi = eta >= 1 || Rng(seed_, StreamPurpose::kEpisode, index).uniform() < eta;
      } else {
        phi = eta >= 1 || rng.uniform() < eta;
      }
      const nn::TanhGaussianCache<float>& h = phi ? e.head : t.head;
      explorer_actions_ += phi;
      ++actions_;
      if (!source.empty())
        source[static_cast<size_t>(j)] = static_cast<std::uint8_t>(phi ? ReplaySource::kExplorer : ReplaySource::kPolicy);
      for (int i = 0; i < p_.act_dim; ++i) {
        const float u = h.mean(i, j) + h.std(i, j) * static_cast<float>(rng.normal());
        action(i, j) = std::tanh(u) * squash_.scale(i) + squash_.bias(i);
      }
    }
  }

  ActCache& explorer_cache(std::span<const float> obs, int n) {
    ActCache& c = explorer_caches_.get(n, [&](int cols) {
      return ActCache{nn::MlpCache<float>(explorer_.actor.layout(), cols), nn::TanhGaussianCache<float>(p_.act_dim, cols),
                      nn::Matrix<float>::Zero(p_.act_dim, cols)};
    });
    nn::mlp_forward(explorer_.actor, col_view(obs.data(), p_.obs_dim, n), c.mlp);
    return c;
  }

  double eta_, eta_end_;
  std::int64_t eta_anneal_;
  double inv_beta_;
  bool per_episode_, sample_kl_, intrinsic_;
  std::uint64_t seed_;
  IntrinsicModel model_;
  Rng explorer_rng_;
  nn::SacParams ep_;
  nn::SacState<float> explorer_;
  nn::SacWorkspace<float> ews_;
  nn::SacMetrics em_;
  ActCaches<ActCache> explorer_caches_;
  std::vector<float> z_, reward_;                       // (batch_size)
  nn::MlpCache<float> mlp_next_, mlp_pi_;
  nn::TanhGaussianCache<float> theta_next_, phi_next_, theta_all_;
  std::vector<nn::TanhGaussianCache<float>> theta_pi_;  // per shard: the target's Gaussian at s
  std::vector<nn::Matrix<float>> kl_pi_;                // per shard: KL(s)
  nn::Matrix<float> kl_next_;                           // (1 x batch_size) KL(s')
  nn::Matrix<float> noise_next_;                        // (act_dim x batch_size) cae.kl = sample: the draw at s'
  std::function<double(int, int, int, nn::TanhGaussianCache<float>&)> actor_extra_;
  // explorer actions among the exploring actions since the previous update (a logging statistic,
  // not state: a checkpoint's probe acts too, and must not change what the run does or logs)
  std::int64_t explorer_actions_ = 0, actions_ = 0;
  double fraction_ = 0;
  size_t first_ = 0;
};

}  // namespace

const AlgorithmEntry& cae_sac_algorithm() {
  static const AlgorithmEntry entry{
      "cae-sac",
      "Curiosity Augmented Exploration on SAC: an explorer trained on intrinsic reward with a KL leash to the target policy, mixed with it for acting",
      cae_keys(),
      [](const AgentConfig& c, const TaskInfo& t, std::uint64_t seed) -> std::unique_ptr<Agent> {
        return std::make_unique<CaeSacAgent>(c, t, seed);
      },
      [](const AgentConfig& c, const TaskInfo& t) {
        const nn::SacParams p = sac_params(c, t);
        const double actor_fwd = nn::mlp_forward_flops(nn::sac_actor_spec(p), c.batch_size);
        return 2 * sac_flops(c, t) + IntrinsicModel(c.settings, t, c.batch_size, 1, 0).flops() + 3 * actor_fwd;
      }};
  return entry;
}

}  // namespace curio
