#pragma once
// CAE's explorer (explorer.cpp): the explorer policy pi_phi with its critics, its intrinsic model,
// the mixture with the target policy and the leash to it: everything CAE adds to a base agent.
// The numbered comments cited here are the module comment of algorithms/cae/agent.cpp.
#include <cstdint>
#include <functional>
#include <span>
#include <vector>

#include "algorithms/intrinsic/model.hpp"
#include "algorithms/nn_views.hpp"
#include "algorithms/sac/update.hpp"

namespace curio::cae {

// the leash's KL: closed-form Gaussians (cae-sac), the one-sample log-ratio at the explorer's
// pre-tanh sample (cae-sac), or against the base's action-space Gaussian (cae-td3)
enum class Leash { kClosed, kSample, kActionGaussian };

// the keys CAE adds to its base algorithm's (with_kl: the choice of KL form, cae-sac only)
std::vector<ConfigKey> keys(std::vector<ConfigKey> base_keys, bool with_kl);

class Explorer {
 public:
  static constexpr int kMetrics = 10;

  // shared: a base SAC agent's workspace, to run the explorer's kernel in (comment 9: the
  // explorer has the base's shapes, only rates and temperature differ), or null for a workspace
  // of its own (cae-td3)
  Explorer(const AgentConfig& c, const TaskInfo& task, std::uint64_t seed, Leash leash, nn::SacWorkspace<float>* shared);

  nn::SacState<float>& state() { return state_; }
  // the leash's 1/beta times f (cae-td3's sigma_e^2: comment 10)
  void weigh_leash(double f) { inv_beta_ *= f; }
  void observe(std::span<const float> obs, int n) {
    if (intrinsic_) model_.observe(obs, n);
  }

  // eta after u updates (comment 8)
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
  // does the explorer act in column j (comment 7)? count: the training loop's action, counted
  // into the logged fraction (comment 6)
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
  // the target policy's distribution at s (target()[0]) and s' ([1]) of the mini-batch, for the
  // leash (act_dim x batch_size): pre-tanh mean / log-std / std (cae-sac) or action-space
  // mu_theta and log sigma_e (cae-td3); the base's update fills them
  nn::TanhGaussianCache<float> (&target())[2] { return target_; }
  // the explorer's step on the mini-batch (after the base's, which filled target())
  void update(const MiniBatch& b);

  // the explore/ metrics of the last update into out[first .. first + kMetrics)
  static void add_metric_names(std::vector<Metric>& out);
  void write_metrics(std::vector<Metric>& out, size_t first);
  void visit(const StateVisitor& v);
  // FLOPs of one explorer update beyond the base algorithm's: its SAC step and the model (the
  // target's Gaussians come from the base update; cae-td3's two forward passes for them are the
  // caller's to add; cae.intrinsic = none trains no model)
  static double flops(const AgentConfig& c, const TaskInfo& t);

 private:
  // the leash's per-sample KL of the explorer head p against the target q, coef times its
  // gradient into p
  void leash_term(nn::TanhGaussianCache<float>& p, nn::TanhGaussianCache<float>& q, float coef, nn::MatView<float> out);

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
  // the last completed block's fraction (comment 6; -1 before the first block, logged as NaN:
  // checkpoints hold finite statistics only)
  static constexpr std::int64_t kBlock = 1000;
  std::int64_t block_explorer_ = 0, block_actions_ = 0;
  double fraction_ = -1;
};

}  // namespace curio::cae
