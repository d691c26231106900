// CAE's explorer: its keys, its kernel parameters, its SAC step on the intrinsic reward with the
// leash, its metrics and state (explorer.hpp; the numbered comments are algorithms/cae/agent.cpp's).
#include "algorithms/cae/explorer.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

namespace curio::cae {
namespace {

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

}  // namespace

std::vector<ConfigKey> keys(std::vector<ConfigKey> out, bool with_kl) {
  for (ConfigKey& k : intrinsic_keys()) out.push_back(std::move(k));
  out.push_back(config_real("cae.eta", 0.5, 0.0, 1.0, "CAE: probability that an action comes from the explorer pi_phi (else the target pi_theta)"));
  // beta = 10, not the method sheet's 1: the closed-form KL costs d^2 / (2 sigma_theta^2) for a mean
  // shift d, and a converged target's sigma_theta is small (MountainCar: ~0.09), so beta = 1 pinned
  // the explorer to the target (studies/mountaincar-cae-defaults.toml; docs/method.md §7)
  // (cae-td3 weighs its KL by sigma_e^2 as well: comment 10)
  out.push_back(config_real("cae.beta", 10.0, 1e-6, 1e6, "CAE: the leash (1/beta) KL(pi_phi || pi_theta); larger beta = weaker leash"));
  out.push_back(config_real("cae.reward_decay", 0.99, 0.0, 1.0,
                             "CAE: weight of z's statistics so far at each mini-batch: 0.99 = about the last 100 batches, so z~ "
                             "stays at the unit scale the leash's beta is meant against; 1 = every batch alike (z~ fades)"));
  out.push_back(config_real("cae.alpha", 0.2, 0.0, 1e6, "CAE: the explorer's initial (or, without autotune, fixed) temperature"));
  out.push_back(config_bool("cae.autotune", true, "CAE: learn the explorer's temperature towards its target entropy"));
  out.push_back(config_real("cae.target_entropy", -1.0, -100.0, 100.0,
                             "CAE: the explorer's target entropy per action dimension (nats): -1 = SAC's -|A|; higher keeps "
                             "the explorer wider as its temperature is learned"));
  out.push_back(config_real("cae.policy_lr", 3e-4, 0.0, 1.0, "CAE: Adam learning rate of the explorer's actor"));
  out.push_back(config_real("cae.q_lr", 1e-3, 0.0, 1.0, "CAE: Adam learning rate of the explorer's critics and temperature"));
  out.push_back(config_enum("cae.mixing", "step", {"step", "episode"},
                             "CAE: draw the acting policy for every step (the paper) or once per episode and env"));
  if (with_kl)
    out.push_back(config_enum("cae.kl", "closed", {"closed", "sample"},
                               "CAE: the leash's KL in closed form (Gaussians) or as the one-sample log-ratio at the explorer's pre-tanh sample"));
  out.push_back(config_enum("cae.intrinsic", "model", {"model", "none"},
                             "CAE: the explorer's reward: model = z~ of the intrinsic.* model, none = 0 (the mixture and the leash alone)"));
  out.push_back(config_real("cae.eta_end", 0.0, 0.0, 1.0, "CAE: eta at the end of the anneal (cae.eta_anneal > 0)"));
  out.push_back(config_int("cae.eta_anneal", 0, 0, 1000000000000LL,
                            "CAE: updates over which eta falls linearly from cae.eta to cae.eta_end; 0 = constant eta"));
  return out;
}

Explorer::Explorer(const AgentConfig& c, const TaskInfo& task, std::uint64_t seed, Leash leash, nn::SacWorkspace<float>* shared)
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
    // the leash at the kernel's a' ~ pi_phi(.|s'), folded into the reward (comment 1)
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

void Explorer::update(const MiniBatch& b) {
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

void Explorer::add_metric_names(std::vector<Metric>& out) {
  for (const char* name : {"explore/kl", "explore/explorer_entropy", "explore/explorer_fraction",
                           "explore/intrinsic_reward", "explore/intrinsic_reward_scaled", "explore/explorer_qf1_values",
                           "explore/explorer_qf_loss", "explore/explorer_actor_loss", "explore/explorer_alpha",
                           "explore/leash_weight"})
    out.push_back({name, 0});
}

void Explorer::write_metrics(std::vector<Metric>& out, size_t first) {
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

void Explorer::visit(const StateVisitor& v) {
  visit_kernel_state(state_, v, "explorer/");
  model_.visit(v);
  if (v.rng) v.rng("explorer/noise_rng", rng_.mutable_state());
  if (v.counter) {
    v.counter("explorer/block_explorer_actions", block_explorer_);
    v.counter("explorer/block_actions", block_actions_);
  }
  if (v.stats) v.stats("explorer/fraction", &fraction_, 1);
}

double Explorer::flops(const AgentConfig& c, const TaskInfo& t) {
  const nn::SacParams p = explorer_params(c, t);
  const bool model = c.settings.get_string("cae.intrinsic") == "model";
  return nn::sac_update_flops(p, true) + (model ? IntrinsicModel(c.settings, t, c.batch_size, 1, 0, 1.0).flops() : 0.0);
}

void Explorer::leash_term(nn::TanhGaussianCache<float>& p, nn::TanhGaussianCache<float>& q, float coef, nn::MatView<float> out) {
  switch (leash_) {
    case Leash::kClosed: nn::gaussian_kl(p, q, coef, false, out); break;
    case Leash::kSample: nn::gaussian_log_ratio(p, q, coef, out); break;
    case Leash::kActionGaussian: nn::action_gaussian_log_ratio(p, nn::cview(q.mean), nn::cview(q.log_std), coef, out); break;
  }
}

}  // namespace curio::cae
