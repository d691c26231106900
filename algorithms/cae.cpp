// Curiosity Augmented Exploration (`--algo cae-sac`, `--algo cae-td3`): the seed paper's method
// as docs/method.md §7 corrects it.
//
//   target    pi_theta: exactly SAC (or TD3) on the extrinsic reward r (the evaluated policy)
//   explorer  pi_phi (tanh-Gaussian), its twin critics Q_psi and targets, trained on z~ with its
//             own temperature alpha_phi and the leash (1/beta) KL(pi_phi || pi_theta):
//               y    = z~ + gamma (1 - d) [ min_i Qbar_psi_i(s', a') - alpha_phi log pi_phi(a'|s') - (1/beta) KL(s') ]
//               J(phi) = mean [ alpha_phi log pi_phi(a|s) - min_i Q_psi_i(s, a) + (1/beta) KL(s) ]
//             (cae-td3: sigma_e^2 / beta in place of 1/beta, comment 10)
//   acting    each env's action from pi_phi with probability eta, else from pi_theta (SAC: a sample
//             of the policy; TD3: mu_theta(s) + N(0, sigma_e^2), clipped): drawn per step
//             (cae.mixing = step, the paper) or once per episode (episode); the component that
//             acted is recorded in the replay buffer (ReplaySource: 0 = pi_theta, 1 = pi_phi)
//   evaluate  the target's deterministic action, as SAC / TD3
//
// The leash's KL (cae.kl):
//   cae-sac, closed   KL(N_phi(.|s) || N_theta(.|s)) in closed form: the shared tanh bijection
//                     leaves the KL of the squashed policies equal to that of their Gaussians
//   cae-sac, sample   the one-sample log-ratio log N_phi(u) - log N_theta(u) at the explorer's
//                     pre-tanh sample u (never atanh of an action)
//   cae-td3           pi_theta is TD3's behaviour distribution N(mu_theta(s), sigma_e^2 I) in
//                     action space, sigma_e = td3.exploration_noise * scale (docs/method.md §7): no
//                     shared bijection, so the sample form log pi_phi(a|s) - log N(a; mu_theta, sigma_e^2)
//                     with pi_phi's tanh correction, at the explorer's sampled action a
//
// Implementation details:
//  1. The explorer is a SAC kernel state (nn::sac_update) trained on the reward
//     r_eff = z~ - gamma (1 - d) (1/beta) KL(s'), folded in by the kernel's reward_hook at its own
//     sample a' ~ pi_phi(.|s') (so the sample forms use exactly the critic target above, and no
//     extra pass of the explorer's actor is needed). The actor's KL term enters through the
//     kernel's actor_extra hook (its gradient into the explorer's head, per shard).
//  2. pi_theta in the leash is the target policy at the start of this update (no gradient): for
//     cae-sac the Gaussians the SAC kernel itself computed at s and s' (no extra forward pass;
//     after a step without an actor update, sac.policy_frequency > 1, they are recomputed), for
//     cae-td3 mu_theta at s and s' before its step.
//  3. cae-sac starts phi as a copy of theta (KL = 0); cae-td3 cannot (a deterministic actor has
//     no log-std) and starts phi at random. The explorer's critics are its own (seed-derived
//     init); its update noise comes from its own stream (seed, kLearner, 7). Its learning rates
//     are cae.policy_lr / cae.q_lr, its temperature cae.alpha (autotuned to -|A| by default).
//  4. eta = 0 leaves every draw of the sampler and learner streams as the base algorithm's: the
//     target policy, its critics and the evaluations are then bit-identical to `--algo sac`
//     (`--algo td3`) with the same seed.
//  5. z~ is the intrinsic model's (algorithms/intrinsic.hpp), recomputed on each mini-batch;
//     cae.intrinsic = none sets z = 0 (the mixture and the leash alone; the model is not trained).
//  6. explore/explorer_fraction: the explorer's share of the training loop's exploring actions
//     (act_training; not act(), which the checkpoint probe and benchmarks call) over the last
//     completed block of 1000 of them: a windowed rate that follows an anneal and does not jump
//     between 0 and 1 with a single env. Its counters are state (the checkpoint holds them).
//  7. Per-episode mixing draws env i's component of episode k from the stream (seed, kEpisode,
//     (i << 40) + k): a pure function of the seed and the episode, so the choice needs no state of
//     its own, resumes exactly and does not depend on threads. act() without episode ids (the
//     checkpoint probe, benchmarks) takes row j as episode 0 of env j.
//  8. eta anneals linearly to cae.eta_end over cae.eta_anneal updates when that is > 0 (a function
//     of the update count, which the checkpoint holds).
//  9. cae-sac runs the explorer's kernel in the SAC agent's own workspace (the scratch of one
//     update: activations, per-shard gradients, heads), after the agent has copied the target's
//     Gaussians out of it; the two updates are sequential, so one set of scratch serves both
//     (4.3 MB less resident memory at HalfCheetah shapes, `/usr/bin/time -v curio bench update
//     --algo cae-sac`; its effect on speed was within this VM's noise). Each keeps its own
//     drawn-ahead noise (SacBatch::noise_ahead). Nothing in the workspace outlives an update, so
//     the numbers are the same bits either way (a checkpoint after 1500 updates: every dataset equal).
// 10. cae-td3's leash is (sigma_e^2 / beta) KL, sigma_e^2 the mean over action dimensions of
//     TD3's exploring variance (docs/method.md §7): its pi_theta = N(mu_theta, sigma_e^2) has the
//     fixed width sigma_e = 0.1 x scale from the first step, so (1/beta) KL made a mean shift d
//     cost d^2 / (2 beta sigma_e^2) = 5 d^2 nats per step at beta = 10, and the leash's strength
//     a function of td3.exploration_noise. Weighed by sigma_e^2 a shift costs d^2 / (2 beta) in
//     units of the action range, whatever the noise, as cae-sac's leash does while its sigma_theta
//     is near 1: one cae.beta means the same for both. (cae-td3 MountainCar seed 0 with the
//     unweighed leash: KL -> 0.01, coverage stuck at 0.457, never reached the goal in 100k.)
//     explore/leash_weight logs the weight in use (1/beta, cae-td3 sigma_e^2/beta).
#include <algorithm>
#include <cmath>
#include <functional>
#include <memory>
#include <type_traits>

#include "algorithms/intrinsic.hpp"
#include "algorithms/registry.hpp"
#include "algorithms/sac.hpp"
#include "algorithms/td3.hpp"

namespace curio {
namespace {

enum class Leash { kClosed, kSample, kActionGaussian };

// the keys CAE adds to its base algorithm's (with_kl: the choice of KL form, cae-sac only)
std::vector<ConfigKey> cae_keys(std::vector<ConfigKey> keys, bool with_kl) {
  for (ConfigKey& k : intrinsic_keys()) keys.push_back(std::move(k));
  keys.push_back(config_real("cae.eta", 0.5, 0.0, 1.0, "CAE: probability that an action comes from the explorer pi_phi (else the target pi_theta)"));
  // beta = 10, not the method sheet's 1: the closed-form KL costs d^2 / (2 sigma_theta^2) for a mean
  // shift d, and a converged target's sigma_theta is small (MountainCar: ~0.09), so beta = 1 pinned
  // the explorer to the target (studies/mountaincar-cae-defaults.toml; docs/method.md §7)
  // (cae-td3 weighs its KL by sigma_e^2 as well: module comment 10)
  keys.push_back(config_real("cae.beta", 10.0, 1e-6, 1e6, "CAE: the leash (1/beta) KL(pi_phi || pi_theta); larger beta = weaker leash"));
  keys.push_back(config_real("cae.reward_decay", 0.99, 0.0, 1.0,
                             "CAE: weight of z's statistics so far at each mini-batch: 0.99 = about the last 100 batches, so z~ "
                             "stays at the unit scale the leash's beta is meant against; 1 = every batch alike (z~ fades)"));
  keys.push_back(config_real("cae.alpha", 0.2, 0.0, 1e6, "CAE: the explorer's initial (or, without autotune, fixed) temperature"));
  keys.push_back(config_bool("cae.autotune", true, "CAE: learn the explorer's temperature towards its target entropy"));
  keys.push_back(config_real("cae.target_entropy", -1.0, -100.0, 100.0,
                             "CAE: the explorer's target entropy per action dimension (nats): -1 = SAC's -|A|; higher keeps "
                             "the explorer wider as its temperature is learned"));
  keys.push_back(config_real("cae.policy_lr", 3e-4, 0.0, 1.0, "CAE: Adam learning rate of the explorer's actor"));
  keys.push_back(config_real("cae.q_lr", 1e-3, 0.0, 1.0, "CAE: Adam learning rate of the explorer's critics and temperature"));
  keys.push_back(config_enum("cae.mixing", "step", {"step", "episode"},
                             "CAE: draw the acting policy for every step (the paper) or once per episode and env"));
  if (with_kl)
    keys.push_back(config_enum("cae.kl", "closed", {"closed", "sample"},
                               "CAE: the leash's KL in closed form (Gaussians) or as the one-sample log-ratio at the explorer's pre-tanh sample"));
  keys.push_back(config_enum("cae.intrinsic", "model", {"model", "none"},
                             "CAE: the explorer's reward: model = z~ of the intrinsic.* model, none = 0 (the mixture and the leash alone)"));
  keys.push_back(config_real("cae.eta_end", 0.0, 0.0, 1.0, "CAE: eta at the end of the anneal (cae.eta_anneal > 0)"));
  keys.push_back(config_int("cae.eta_anneal", 0, 0, 1000000000000LL,
                            "CAE: updates over which eta falls linearly from cae.eta to cae.eta_end; 0 = constant eta"));
  return keys;
}

// the explorer's kernel parameters: the shared network shapes, its own rates and temperature
nn::SacParams explorer_params(const AgentConfig& c, const TaskInfo& task) {
  nn::SacParams p;
  set_common_params(p, c, task);
  p.policy_lr = c.settings.get_real("cae.policy_lr");
  p.q_lr = c.settings.get_real("cae.q_lr");
  p.alpha = c.settings.get_real("cae.alpha");
  p.autotune = c.settings.get_bool("cae.autotune");
  p.target_entropy = c.settings.get_real("cae.target_entropy") * static_cast<double>(task.act_dim);
  p.policy_frequency = 1;
  return p;
}

// the explorer, its intrinsic model, the mixture and the leash: everything CAE adds to a base agent
class CaeExplorer {
 public:
  static constexpr int kMetrics = 10;

  // shared: the base SAC agent's workspace, to run the explorer's kernel in (module comment 9;
  // explorer_params gives the base's shapes, only rates and temperature differ), or null for a
  // workspace of its own (cae-td3)
  CaeExplorer(const AgentConfig& c, const TaskInfo& task, std::uint64_t seed, Leash leash, nn::SacWorkspace<float>* shared)
      : eta_(c.settings.get_real("cae.eta")),
        eta_end_(c.settings.get_real("cae.eta_end")),
        eta_anneal_(c.settings.get_int("cae.eta_anneal")),
        inv_beta_(1.0 / c.settings.get_real("cae.beta")),
        per_episode_(c.settings.get_string("cae.mixing") == "episode"),
        intrinsic_(c.settings.get_string("cae.intrinsic") == "model"),
        leash_(leash),
        seed_(seed),
        p_(explorer_params(c, task)),
        model_(c.settings, task, c.batch_size, resolved_shards(c), seed, c.settings.get_real("cae.reward_decay")),
        rng_(seed, StreamPurpose::kLearner, 7) {
    state_ = nn::sac_init<float>(p_, seed ^ 0x6361655f65787031ULL);  // its own critics (and actor)
    if (!shared) own_ws_ = nn::SacWorkspace<float>(p_);
    ws_ = shared ? shared : &own_ws_;
    squash_ = ws_->squash;
    const int B = c.batch_size, A = p_.act_dim;
    noise_ = nn::NoiseAhead<float>(2, A, B);
    z_.assign(static_cast<size_t>(B), 0.f);
    for (auto& t : target_) t = nn::TanhGaussianCache<float>(A, B);
    kl_next_ = nn::Matrix<float>::Zero(1, B);
    for (const auto& sh : ws_->shards) {
      theta_pi_.emplace_back(A, sh.cols);
      theta_next_.emplace_back(A, sh.cols);
      kl_pi_.push_back(nn::Matrix<float>::Zero(1, sh.cols));
    }
    reward_hook_ = [this](int s, int col0, int cols, nn::TanhGaussianCache<float>& next, nn::MatView<float> r) {
      // the leash at the kernel's a' ~ pi_phi(.|s'), folded into the reward (module comment 1)
      auto kl = nn::MatView<float>(kl_next_.data() + col0, 1, cols, Eigen::OuterStride<>(1));
      leash_term(next, theta_next_[static_cast<size_t>(s)], 0.f, kl);
      const float g = static_cast<float>(p_.gamma), ib = static_cast<float>(inv_beta_);
      for (int j = 0; j < cols; ++j) r(0, j) -= g * (1.f - done_[static_cast<size_t>(col0 + j)]) * ib * kl(0, j);
    };
    actor_extra_ = [this](int s, int, int, nn::TanhGaussianCache<float>& head) {
      // (1/beta) KL at s, its gradient into the explorer's head
      const float coef = static_cast<float>(inv_beta_) / static_cast<float>(p_.batch_size);
      auto& theta = theta_pi_[static_cast<size_t>(s)];
      auto kl = nn::view(kl_pi_[static_cast<size_t>(s)]);
      leash_term(head, theta, coef, kl);
      return static_cast<double>(kl_pi_[static_cast<size_t>(s)].sum()) * inv_beta_ / p_.batch_size;
    };
  }

  nn::SacState<float>& state() { return state_; }
  // the leash's 1/beta times f (cae-td3's sigma_e^2: module comment 10)
  void weigh_leash(double f) { inv_beta_ *= f; }
  void observe(std::span<const float> obs, int n) {
    if (intrinsic_) model_.observe(obs, n);
  }

  // eta after u updates (module comment 8)
  double eta(std::int64_t u) const {
    if (eta_anneal_ <= 0) return eta_;
    const double t = std::min(1.0, static_cast<double>(u) / static_cast<double>(eta_anneal_));
    return eta_ + (eta_end_ - eta_) * t;
  }

  // ---- acting ----
  // the explorer's Gaussians on n observations
  void prepare(std::span<const float> obs, int n) {
    cache_ = &caches_.get(n, [&](int cols) {
      return Cache{nn::MlpCache<float>(state_.actor.layout(), cols), nn::TanhGaussianCache<float>(p_.act_dim, cols)};
    });
    nn::mlp_forward(state_.actor, col_view(obs.data(), p_.obs_dim, n), cache_->mlp);
    nn::tanh_gaussian_stats(squash_, nn::cview(cache_->mlp.output()), cache_->head);
  }
  // does the explorer act in column j (module comment 7)? count: the training loop's action,
  // counted into the logged fraction (module comment 6)
  bool choose(int j, std::span<const std::int64_t> episode, Rng& rng, double eta, bool count) {
    bool phi;
    if (per_episode_) {
      const std::int64_t k = episode.empty() ? 0 : episode[static_cast<size_t>(j)];
      const std::uint64_t index = (static_cast<std::uint64_t>(j) << 40) + static_cast<std::uint64_t>(k);
      phi = eta >= 1 || Rng(seed_, StreamPurpose::kEpisode, index).uniform() < eta;
    } else {
      phi = eta >= 1 || rng.uniform() < eta;
    }
    if (count) {
      block_explorer_ += phi;
      if (++block_actions_ == kBlock) {
        fraction_ = static_cast<double>(block_explorer_) / static_cast<double>(kBlock);
        block_explorer_ = block_actions_ = 0;
      }
    }
    return phi;
  }
  // a sample of the prepared explorer's policy for column j
  void sample(int j, Rng& rng, nn::MatView<float> action) const {
    sample_tanh_column(squash_, cache_->head.mean, cache_->head.std, j, rng, action);
  }

  // ---- the update ----
  // z~ of the mini-batch from the current model, before anything trains on it
  void intrinsic_rewards(const MiniBatch& b) {
    if (intrinsic_) model_.rewards(b, z_.data());
  }
  // the target policy's distribution at s (k = 0) and s' (k = 1) of the mini-batch, for the
  // leash: pre-tanh mean / log-std / std (cae-sac) or action-space mu_theta and log sigma_e (cae-td3);
  // the agent fills them after its own step
  nn::TanhGaussianCache<float>& target(int k) { return target_[k]; }

  void update(const MiniBatch& b) {
    const int B = b.batch_size;
    const auto obs_next = col_view(b.next_obs.data(), p_.obs_dim, B);
    done_ = b.done.data();
    // the target at s and s', per shard of the explorer's step
    for (size_t s = 0; s < ws_->shards.size(); ++s) {
      const auto& sh = ws_->shards[s];
      for (auto [k, out] : {std::pair{0, &theta_pi_[s]}, std::pair{1, &theta_next_[s]}}) {
        out->mean = target_[k].mean.middleCols(sh.col0, sh.cols);
        out->log_std = target_[k].log_std.middleCols(sh.col0, sh.cols);
        out->std = target_[k].std.middleCols(sh.col0, sh.cols);
      }
    }
    // the explorer: SAC on r_eff (reward_hook) with the leash in its actor loss (actor_extra)
    nn::SacBatch<float> eb{col_view(b.obs.data(), p_.obs_dim, B), col_view(b.action.data(), p_.act_dim, B),
                           col_view(static_cast<const float*>(z_.data()), 1, B), obs_next, col_view(b.done.data(), 1, B),
                           nn::cview(ws_->noise_next), nn::cview(ws_->noise_pi)};
    eb.noise_rng = &rng_;
    eb.noise_ahead = &noise_;
    eb.actor_extra = &actor_extra_;
    eb.reward_hook = &reward_hook_;
    nn::sac_update(p_, state_, *ws_, eb, m_);
    if (intrinsic_) model_.train();
  }

  // the explore/ metrics of the last update into out[first .. first + kMetrics)
  static void add_metric_names(std::vector<Metric>& out) {
    for (const char* name : {"explore/kl", "explore/explorer_entropy", "explore/explorer_fraction",
                             "explore/intrinsic_reward", "explore/intrinsic_reward_scaled", "explore/explorer_qf1_values",
                             "explore/explorer_qf_loss", "explore/explorer_actor_loss", "explore/explorer_alpha",
                             "explore/leash_weight"})
      out.push_back({name, 0});
  }
  void write_metrics(std::vector<Metric>& out, size_t first) {
    const int B = p_.batch_size;
    double kl = 0;
    for (int j = 0; j < B; ++j) kl += kl_next_(0, j);
    const double v[kMetrics] = {kl / B,
                                -m_.log_pi,
                                fraction_ < 0 ? std::nan("") : fraction_,
                                intrinsic_ ? model_.raw_mean() : 0.0,
                                intrinsic_ ? model_.scaled_mean() : 0.0,
                                m_.qf1_values,
                                m_.qf_loss,
                                m_.actor_loss + m_.actor_extra,
                                m_.alpha,
                                inv_beta_};
    for (int i = 0; i < kMetrics; ++i) out[first + static_cast<size_t>(i)].value = v[i];
  }

  void visit(const StateVisitor& v) {
    visit_kernel_state(state_, v, "explorer/");
    model_.visit(v);
    if (v.rng) v.rng("explorer/noise_rng", rng_.mutable_state());
    if (v.counter) {
      v.counter("explorer/block_explorer_actions", block_explorer_);
      v.counter("explorer/block_actions", block_actions_);
    }
    if (v.stats) v.stats("explorer/fraction", &fraction_, 1);
  }

  // FLOPs of one explorer update beyond the base algorithm's: its SAC step and the model (the
  // target's Gaussians come from the base update; cae-td3 adds its two forward passes itself;
  // cae.intrinsic = none trains no model)
  static double flops(const AgentConfig& c, const TaskInfo& t) {
    const nn::SacParams p = explorer_params(c, t);
    const bool model = c.settings.get_string("cae.intrinsic") == "model";
    return nn::sac_update_flops(p, true) + (model ? IntrinsicModel(c.settings, t, c.batch_size, 1, 0, 1.0).flops() : 0.0);
  }

 private:
  // the leash's per-sample KL of the explorer head p against the target q (module comment), coef
  // times its gradient into p
  void leash_term(nn::TanhGaussianCache<float>& p, nn::TanhGaussianCache<float>& q, float coef, nn::MatView<float> out) {
    switch (leash_) {
      case Leash::kClosed: nn::gaussian_kl(p, q, coef, false, out); break;
      case Leash::kSample: nn::gaussian_log_ratio(p, q, coef, out); break;
      case Leash::kActionGaussian: nn::action_gaussian_log_ratio(p, nn::cview(q.mean), nn::cview(q.log_std), coef, out); break;
    }
  }

  struct Cache {
    nn::MlpCache<float> mlp;
    nn::TanhGaussianCache<float> head;
  };

  double eta_, eta_end_;
  std::int64_t eta_anneal_;
  double inv_beta_;
  bool per_episode_, intrinsic_;
  Leash leash_;
  std::uint64_t seed_;
  nn::SacParams p_;
  IntrinsicModel model_;
  Rng rng_;  // the explorer kernel's update noise (drawn ahead in the background by the kernel)
  nn::SacState<float> state_;
  nn::SacWorkspace<float> own_ws_;   // unless it shares the base's (constructor)
  nn::SacWorkspace<float>* ws_ = nullptr;
  nn::NoiseAhead<float> noise_;      // its update noise drawn ahead (its own, even in a shared workspace)
  nn::SquashSpec<float> squash_;
  nn::SacMetrics m_;
  ActCaches<Cache> caches_;
  Cache* cache_ = nullptr;                              // the last prepare()'s
  std::vector<float> z_;                                // (batch_size)
  const float* done_ = nullptr;                         // the mini-batch's done flags, for reward_hook_
  nn::TanhGaussianCache<float> target_[2];              // the target at s and s' (act_dim x batch_size)
  std::vector<nn::TanhGaussianCache<float>> theta_pi_;  // per shard: the target at s
  std::vector<nn::TanhGaussianCache<float>> theta_next_;  // per shard: the target at s'
  std::vector<nn::Matrix<float>> kl_pi_;                // per shard: KL(s)
  nn::Matrix<float> kl_next_;                           // (1 x batch_size) KL(s') at the kernel's a'
  std::function<double(int, int, int, nn::TanhGaussianCache<float>&)> actor_extra_;
  std::function<void(int, int, int, nn::TanhGaussianCache<float>&, nn::MatView<float>)> reward_hook_;
  // the training loop's explorer actions and all its exploring actions in the current block, and
  // the last completed block's fraction (module comment 6; -1 before the first block, logged as
  // NaN: checkpoints hold finite statistics only)
  static constexpr std::int64_t kBlock = 1000;
  std::int64_t block_explorer_ = 0, block_actions_ = 0;
  double fraction_ = -1;
};

// ---- the agents: cae-sac and cae-td3 ----------------------------------------------------------

// CAE on a base agent (SacAgent or Td3Agent): the base trains and evaluates the target policy,
// CaeExplorer adds the rest; the two differ only in the target's distribution and its exploring
// action (module comment)
template <class Base>
class CaeAgent final : public Base {
  static constexpr bool kSac = std::is_same_v<Base, SacAgent>;

 public:
  CaeAgent(const AgentConfig& c, const TaskInfo& task, std::uint64_t seed)
      : Base(kSac ? "cae-sac" : "cae-td3", c, task, seed), x_(c, task, seed, leash_of(c), base_workspace(*this)) {
    if constexpr (kSac) {
      x_.state().actor = this->state_.actor;  // phi = theta: KL starts at 0
    } else {
      // pi_theta = N(mu_theta(s), sigma_e^2 I): the log-std is the same everywhere
      double var = 0;
      for (int i = 0; i < this->p_.act_dim; ++i) var += double(this->exploration_sigma(i)) * this->exploration_sigma(i);
      x_.weigh_leash(var / this->p_.act_dim);
      for (auto k : {0, 1}) {
        nn::TanhGaussianCache<float>& t = x_.target(k);
        for (int i = 0; i < this->p_.act_dim; ++i) {
          t.std.row(i).setConstant(this->exploration_sigma(i));
          t.log_std.row(i).setConstant(std::log(this->exploration_sigma(i)));
        }
      }
    }
    first_ = this->metrics_.size();
    CaeExplorer::add_metric_names(this->metrics_);
  }

  void act(std::span<const float> obs, int n, bool explore, Rng& rng, std::span<float> out) override {
    if (!explore) return Base::act(obs, n, explore, rng, out);
    mixed_act(obs, n, rng, out, {}, {});
  }
  void act_training(std::span<const float> obs, int n, Rng& rng, std::span<float> out, const ActStep& step) override {
    mixed_act(obs, n, rng, out, step.episode_id, step.source);
  }
  void observe(std::span<const float> obs, int n) override { x_.observe(obs, n); }

  void update(const MiniBatch& b, Rng& rng) override {
    const int B = b.batch_size;
    x_.intrinsic_rewards(b);
    // the target: the base algorithm on the extrinsic reward; its distribution at s and s' at the
    // start of this update (module comment 2), no gradient
    if constexpr (kSac) {
      this->sac_step(b, b.reward.data(), rng);
      if (this->m_.actor_updated) {
        // the SAC kernel's own passes: heads (s') and heads_pi (s), per shard, before its step
        for (size_t s = 0; s < this->ws_.shards.size(); ++s) {
          const auto& sh = this->ws_.shards[s];
          for (auto [k, h] : {std::pair{0, &this->ws_.heads_pi[s]}, std::pair{1, &this->ws_.heads[s]}}) {
            nn::TanhGaussianCache<float>& t = x_.target(k);
            t.mean.middleCols(sh.col0, sh.cols) = h->mean;
            t.log_std.middleCols(sh.col0, sh.cols) = h->log_std;
            t.std.middleCols(sh.col0, sh.cols) = h->std;
          }
        }
      } else {
        for (int k : {0, 1}) {
          const auto& raw = this->act_forward(k == 0 ? b.obs : b.next_obs, B).mlp.output();
          nn::tanh_gaussian_stats(this->squash_, nn::cview(raw), x_.target(k));
        }
      }
    } else {
      for (int k : {0, 1}) x_.target(k).mean = this->mu_forward(k == 0 ? b.obs : b.next_obs, B);
      this->td3_step(b, rng);
    }
    x_.update(b);
    x_.write_metrics(this->metrics_, first_);
  }

  void visit(const StateVisitor& v) override {
    Base::visit(v);
    x_.visit(v);
  }

 private:
  static nn::SacWorkspace<float>* base_workspace(CaeAgent& a) {
    if constexpr (kSac) return &a.ws_;
    else return nullptr;
  }
  static Leash leash_of(const AgentConfig& c) {
    if (!kSac) return Leash::kActionGaussian;
    return c.settings.get_string("cae.kl") == "sample" ? Leash::kSample : Leash::kClosed;
  }

  void mixed_act(std::span<const float> obs, int n, Rng& rng, std::span<float> out, std::span<const std::int64_t> episode,
                 std::span<std::uint8_t> source) {
    const double eta = x_.eta(this->updates());
    if (eta <= 0) {
      Base::act(obs, n, true, rng, out);  // every draw as the base algorithm's (module comment 4)
      if (!source.empty()) std::fill_n(source.begin(), n, static_cast<std::uint8_t>(ReplaySource::kPolicy));
      return;
    }
    const int act_dim = this->p_.act_dim;
    // the target's exploring distribution on the n observations, then the explorer's
    const nn::TanhGaussianCache<float>* theta = nullptr;
    const nn::Matrix<float>* mu = nullptr;
    if constexpr (kSac) {
      typename Base::ActCache& t = this->act_forward(obs, n);
      const nn::ConstMatView<float> raw(t.mlp.output().data(), 2 * act_dim, n, Eigen::OuterStride<>(2 * act_dim));
      nn::tanh_gaussian_stats(this->squash_, raw, t.head);
      theta = &t.head;
    } else {
      mu = &this->mu_forward(obs, n);
    }
    x_.prepare(obs, n);
    nn::MatView<float> action = col_view(out.data(), act_dim, n);
    for (int j = 0; j < n; ++j) {
      const bool phi = x_.choose(j, episode, rng, eta, !source.empty());
      if (!source.empty())
        source[static_cast<size_t>(j)] = static_cast<std::uint8_t>(phi ? ReplaySource::kExplorer : ReplaySource::kPolicy);
      if (phi) {
        x_.sample(j, rng, action);
      } else if constexpr (kSac) {
        sample_tanh_column(this->squash_, theta->mean, theta->std, j, rng, action);
      } else {
        this->explore_column(*mu, j, rng, action);
      }
    }
  }

  CaeExplorer x_;
  size_t first_ = 0;
};

}  // namespace

const AlgorithmEntry& cae_sac_algorithm() {
  static const AlgorithmEntry entry{
      "cae-sac",
      "Curiosity Augmented Exploration on SAC: an explorer trained on intrinsic reward with a KL leash to the target policy, mixed with it for acting",
      cae_keys(sac_keys(), true),
      [](const AgentConfig& c, const TaskInfo& t, std::uint64_t seed) -> std::unique_ptr<Agent> {
        return std::make_unique<CaeAgent<SacAgent>>(c, t, seed);
      },
      [](const AgentConfig& c, const TaskInfo& t) { return sac_flops(c, t) + CaeExplorer::flops(c, t); }};
  return entry;
}

const AlgorithmEntry& cae_td3_algorithm() {
  static const AlgorithmEntry entry{
      "cae-td3",
      "Curiosity Augmented Exploration on TD3: the explorer leashed to TD3's Gaussian behaviour distribution, mixed with it for acting",
      cae_keys(td3_keys(), false),
      [](const AgentConfig& c, const TaskInfo& t, std::uint64_t seed) -> std::unique_ptr<Agent> {
        return std::make_unique<CaeAgent<Td3Agent>>(c, t, seed);
      },
      [](const AgentConfig& c, const TaskInfo& t) {
        const double actor_fwd = nn::mlp_forward_flops(nn::td3_actor_spec(td3_params(c, t)), c.batch_size);
        return td3_flops(c, t) + CaeExplorer::flops(c, t) + 2 * actor_fwd;
      }};
  return entry;
}

}  // namespace curio
