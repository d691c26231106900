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
//  5. z~ is the intrinsic model's (algorithms/intrinsic/model.hpp), recomputed on each mini-batch;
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
//
// Files: this one holds the agent (the mixture of the two policies around a base agent); the
// explorer, its keys, its update and the leash are in explorer.hpp / explorer.cpp. The base (SAC
// or TD3) is reached only through TargetAgent (algorithms/target_agent.hpp).
#include <algorithm>
#include <cmath>
#include <memory>
#include <string>

#include "algorithms/cae/explorer.hpp"
#include "algorithms/registry.hpp"
#include "algorithms/sac/agent.hpp"
#include "algorithms/td3/agent.hpp"

namespace curio {
namespace {

// CAE on a base agent: the base trains and evaluates the target policy, cae::Explorer adds the
// rest. cae-sac and cae-td3 differ only in the base and its exploring distribution.
class CaeAgent final : public Agent {
 public:
  CaeAgent(std::string name, const AgentConfig& c, const TaskInfo& task, std::uint64_t seed, std::unique_ptr<TargetAgent> base)
      : name_(std::move(name)),
        base_(std::move(base)),
        x_(c, task, seed, leash_of(c, *base_), base_->shared_workspace()),
        act_dim_(task.act_dim) {
    if (base_->exploring() == TargetAgent::Exploring::kSquashed) {
      x_.state().actor = *base_->squashed_actor();  // phi = theta: KL starts at 0 (comment 3)
    } else {
      // pi_theta = N(mu_theta(s), sigma_e^2 I): the leash weighed by sigma_e^2 (comment 10)
      double var = 0;
      for (const float s : base_->fixed_exploring_std()) var += double(s) * s;
      x_.weigh_leash(var / act_dim_);
    }
    const std::span<const Metric> m = base_->metrics();
    metrics_.assign(m.begin(), m.end());
    first_ = metrics_.size();
    cae::Explorer::add_metric_names(metrics_);
  }

  const char* algo() const override { return name_.c_str(); }
  std::int64_t updates() const override { return base_->updates(); }
  std::span<const Metric> metrics() const override { return metrics_; }

  void act(std::span<const float> obs, int n, bool explore, Rng& rng, std::span<float> out) override {
    if (!explore) return base_->act(obs, n, explore, rng, out);
    mixed_act(obs, n, rng, out, {}, {});
  }
  void act_training(std::span<const float> obs, int n, Rng& rng, std::span<float> out, const ActStep& step) override {
    mixed_act(obs, n, rng, out, step.episode_id, step.source);
  }
  void observe(std::span<const float> obs, int n) override {
    base_->observe(obs, n);
    x_.observe(obs, n);
  }

  void update(const MiniBatch& b, Rng& rng) override {
    x_.intrinsic_rewards(b);
    // the target: the base algorithm on the extrinsic reward, reporting its distribution at s and
    // s' at the start of this update (comment 2); then the explorer
    base_->update_reporting(b, rng, x_.target());
    x_.update(b);
    const std::span<const Metric> m = base_->metrics();
    std::copy(m.begin(), m.end(), metrics_.begin());
    x_.write_metrics(metrics_, first_);
  }

  void visit(const StateVisitor& v) override {
    base_->visit(v);
    x_.visit(v);
  }

 private:
  static cae::Leash leash_of(const AgentConfig& c, const TargetAgent& base) {
    if (base.exploring() == TargetAgent::Exploring::kAction) return cae::Leash::kActionGaussian;
    return c.settings.get_string("cae.kl") == "sample" ? cae::Leash::kSample : cae::Leash::kClosed;
  }

  void mixed_act(std::span<const float> obs, int n, Rng& rng, std::span<float> out, std::span<const std::int64_t> episode,
                 std::span<std::uint8_t> source) {
    const double eta = x_.eta(updates());
    if (eta <= 0) {
      base_->act(obs, n, true, rng, out);  // every draw as the base algorithm's (comment 4)
      if (!source.empty()) std::fill_n(source.begin(), n, static_cast<std::uint8_t>(ReplaySource::kPolicy));
      return;
    }
    // the target's exploring distribution on the n observations, then the explorer's
    base_->prepare_exploring(obs, n);
    x_.prepare(obs, n);
    nn::MatView<float> action = col_view(out.data(), act_dim_, n);
    for (int j = 0; j < n; ++j) {
      const bool phi = x_.choose(j, episode, rng, eta, !source.empty());
      if (!source.empty())
        source[static_cast<size_t>(j)] = static_cast<std::uint8_t>(phi ? ReplaySource::kExplorer : ReplaySource::kPolicy);
      if (phi)
        x_.sample(j, rng, action);
      else
        base_->sample_exploring(j, rng, action);
    }
  }

  std::string name_;
  std::unique_ptr<TargetAgent> base_;
  cae::Explorer x_;
  int act_dim_;
  std::vector<Metric> metrics_;  // the base's, then the explorer's from first_
  size_t first_ = 0;
};

}  // namespace

const AlgorithmEntry& cae_sac_algorithm() {
  static const AlgorithmEntry entry{
      "cae-sac",
      "Curiosity Augmented Exploration on SAC: an explorer trained on intrinsic reward with a KL leash to the target policy, mixed with it for acting",
      cae::keys(sac_keys(), true),
      [](const AgentConfig& c, const TaskInfo& t, std::uint64_t seed) -> std::unique_ptr<Agent> {
        return std::make_unique<CaeAgent>("cae-sac", c, t, seed, std::make_unique<SacAgent>("sac", c, t, seed));
      },
      [](const AgentConfig& c, const TaskInfo& t) { return sac_flops(c, t) + cae::Explorer::flops(c, t); }};
  return entry;
}

const AlgorithmEntry& cae_td3_algorithm() {
  static const AlgorithmEntry entry{
      "cae-td3",
      "Curiosity Augmented Exploration on TD3: the explorer leashed to TD3's Gaussian behaviour distribution, mixed with it for acting",
      cae::keys(td3_keys(), false),
      [](const AgentConfig& c, const TaskInfo& t, std::uint64_t seed) -> std::unique_ptr<Agent> {
        return std::make_unique<CaeAgent>("cae-td3", c, t, seed, std::make_unique<Td3Agent>("td3", c, t, seed));
      },
      [](const AgentConfig& c, const TaskInfo& t) {
        const double actor_fwd = nn::mlp_forward_flops(nn::td3_actor_spec(td3_params(c, t)), c.batch_size);
        return td3_flops(c, t) + cae::Explorer::flops(c, t) + 2 * actor_fwd;
      }};
  return entry;
}

}  // namespace curio
