#pragma once
// One SAC gradient update at kernel level (Haarnoja et al. 2018, "Soft Actor-Critic Algorithms and
// Applications"; CleanRL's sac_continuous_action.py), for algorithms/sac to build on.
//
//   a' = tanh-Gaussian sample of pi(.|s') from noise_next           (no gradient)
//   y  = r + gamma (1 - d) (min_i Qbar_i(s', a') - alpha log pi(a'|s'))
//   J(psi_i) = (1/B) sum (Q_i(s, a) - y)^2, one Adam step on each critic
//   every policy_frequency updates, with the updated critics and a = sample of pi(.|s) from noise_pi:
//     J(theta) = (1/B) sum [alpha log pi(a|s) - min_i Q_i(s, a)], one Adam step on the actor
//     J(log alpha) = (1/B) sum -alpha (log pi(a|s) + H), H = -act_dim, one Adam step (autotune)
//   every target_network_frequency updates: Qbar_i = tau Q_i + (1 - tau) Qbar_i
//
// Implementation details:
//  1. Params (configuration), State (everything a checkpoint holds, listed once by visit),
//     Workspace (scratch, sized once) and Metrics (CleanRL's names) are separate.
//  2. The mini-batch is cut into n_shards fixed shards; each (network, shard) is one unit of work
//     on the kernels' threads, shard gradients are reduced in shard order: results are
//     bit-identical for any thread count (but depend on n_shards). With one shard (small batches)
//     the update is a two-lane dataflow instead (LanePlan): the actor and critic 1 on one core,
//     critic 2 and the target's sample on the other, with the same pieces and the same bits.
//  3. The critic input [s; a] is stacked per shard; dQ/da for the actor loss is the action rows of
//     the critics' input gradient. The critics' parameter gradients are not formed in the actor step.
//  4. The temperature loss reuses log pi of the actor step (CleanRL draws a fresh sample).
//  5. No allocation after the workspace is built; all noise comes from the caller's streams.
#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "engine/nn/heads.hpp"
#include "engine/nn/mlp.hpp"
#include "engine/nn/noise_ahead.hpp"
#include "engine/nn/optim.hpp"
#include "algorithms/actor_critic.hpp"

namespace curio::nn {

struct SacParams {
  int obs_dim = 0;
  int act_dim = 0;
  std::vector<int> hidden{256, 256};   // hidden widths of actor and critics
  bool layer_norm = false;             // LayerNorm in the hidden layers of actor and critics
  int batch_size = 256;
  int n_shards = 4;                    // fixed shards of the mini-batch (not the thread count)
  double gamma = 0.99;                 // discount
  double tau = 0.005;                  // target smoothing
  double policy_lr = 3e-4;             // actor Adam learning rate
  double q_lr = 1e-3;                  // critics' and temperature's Adam learning rate
  double alpha = 0.2;                  // initial (or, without autotune, fixed) temperature
  bool autotune = true;                // learn log alpha towards the target entropy
  double target_entropy = std::numeric_limits<double>::quiet_NaN();  // NaN: -act_dim
  int policy_frequency = 1;            // actor and temperature step every k updates
  int target_network_frequency = 1;    // Polyak step every k updates
  std::vector<double> action_low;      // (act_dim) empty: -1
  std::vector<double> action_high;     // (act_dim) empty: +1
  double adam_beta1 = 0.9, adam_beta2 = 0.999, adam_eps = 1e-8;
};

template <class S>
struct SacState {
  Mlp<S> actor;                 // obs_dim -> hidden -> 2 act_dim (mean, raw log-std)
  Mlp<S> qf1, qf2;              // obs_dim + act_dim -> hidden -> 1
  Mlp<S> qf1_target, qf2_target;
  AdamState<S> actor_adam, qf1_adam, qf2_adam;
  S log_alpha = 0;
  AdamState<S> alpha_adam;      // one element
  std::int64_t n_updates = 0;
  // every field with its name ("actor/W0", "qf1_adam/m", "log_alpha", ...); tensors column-major
  void visit(const std::function<void(const std::string&, TensorRef<S>)>& f,
             const std::function<void(const std::string&, std::int64_t&)>& g);
};

// mini-batch views, one column per sample (batch_view() reads row-major replay rows in place)
template <class S>
struct SacBatch {
  ConstMatView<S> obs;         // (obs_dim x B)
  ConstMatView<S> actions;     // (act_dim x B)
  ConstMatView<S> rewards;     // (1 x B)
  ConstMatView<S> next_obs;    // (obs_dim x B)
  ConstMatView<S> dones;       // (1 x B) 1 for true termination only
  ConstMatView<S> noise_next;  // (act_dim x B) N(0, 1) for the sample at s'
  ConstMatView<S> noise_pi;    // (act_dim x B) N(0, 1) for the actor step's sample at s
  // when set, the update takes both noises from this stream itself (per sample, per action
  // dimension: a' then a, each static_cast<S>(normal())) and ignores noise_next / noise_pi. It
  // draws the next update's ahead of time (NoiseAhead): on the second core at the end of a
  // two-lane update, in the background after a sharded one
  Rng* noise_rng = nullptr;
  // with noise_rng: where the next update's noise is drawn ahead (NoiseAhead of 2 matrices of
  // act_dim x B); null: the workspace's. A caller that runs two kernel states on one workspace (CAE's
  // target and explorer, which share it to halve the scratch memory an update streams through)
  // keeps one per stream here, so that neither discards the other's draw
  NoiseAhead<S>* noise_ahead = nullptr;
  // when set, called for each shard s (columns [col0, col0 + cols)) of the actor step after the
  // SAC actor loss, with the policy head at [s; a ~ pi(.|s)]: adds an extra loss term's gradients
  // to the head's accumulators (g_mean, g_log_std, g_u) and returns the term's part of the loss
  // (already divided by the batch size). Called concurrently for different shards: it must touch
  // only that shard's data. (CAE's KL leash to the target policy.)
  std::function<double(int shard, int col0, int cols, TanhGaussianCache<S>& head)>* actor_extra = nullptr;
  // when set, called for each shard s before its TD target, with the policy head at
  // [s'; a' ~ pi(.|s')] (mean, log-std, std, the sample u', a' and log pi) and the shard's rewards
  // (1 x cols, a copy of rewards' columns): it may rewrite them, and the TD target uses them. Called
  // concurrently for different shards. (CAE folds its leash at s' into the explorer's reward here,
  // at the kernel's own a'.)
  // (The head's gradient accumulators are unused at s': the hook may use functions that add to them.)
  std::function<void(int shard, int col0, int cols, TanhGaussianCache<S>& next_head, MatView<S> rewards)>* reward_hook =
      nullptr;
};

struct SacMetrics {
  double qf1_values = 0, qf2_values = 0;  // mean Q on the batch
  double qf1_loss = 0, qf2_loss = 0;
  double qf_loss = 0;                     // (qf1_loss + qf2_loss) / 2, as CleanRL logs it
  double actor_loss = 0;                  // of the last actor step
  double alpha = 0;                       // temperature used in this update
  double alpha_loss = 0;
  double log_pi = 0;                      // mean log pi of the last actor step
  double actor_extra = 0;                 // the extra actor term (SacBatch::actor_extra), if any
  bool actor_updated = false;
};

template <class S>
struct SacWorkspace {
  SacWorkspace() = default;
  explicit SacWorkspace(const SacParams& p);
  SquashSpec<S> squash;
  std::vector<detail::UpdateShard<S>> shards;
  std::vector<TanhGaussianCache<S>> heads;  // per shard: the sample a' ~ pi(.|s') of the target
  // per shard, the actor step's sample a ~ pi(.|s), drawn alongside the target's (both read the
  // actor before it changes): its head, actor activations and critic input [s; a]
  std::vector<TanhGaussianCache<S>> heads_pi;
  std::vector<MlpCache<S>> actor_pi;
  std::vector<Matrix<S>> critic_in_actor;
  std::array<Vector<S>, 2> grad_qf;         // (n_critic_params) reduced critic gradients
  Vector<S> grad_actor;                     // (n_actor_params) reduced actor gradient
  S grad_log_alpha = 0;
  Matrix<S> noise_next, noise_pi;           // (act_dim x B) noise drawn by the update (noise_rng)
  // the two-lane form (one shard): its dataflow, lane 0's copies of [s; a] and [s'; a'], lane 1's
  // copy of [s; a ~ pi(.|s)], and the target critics' passes (kept apart from the critics' own)
  LanePlan plan;
  Matrix<S> lane0_sa, lane0_next, lane1_pi;
  std::array<MlpCache<S>, 2> target_out;
  // with noise_rng: the next update's (noise_next, noise_pi), drawn ahead by lane 1 at the end of
  // a two-lane update, in the background after a sharded one
  NoiseAhead<S> noise;
};

MlpSpec sac_actor_spec(const SacParams& p);
MlpSpec sac_critic_spec(const SacParams& p);

// fresh state: actor, qf1, qf2 initialised from streams (seed, kInit, 0 / 1 / 2); targets copied
template <class S>
SacState<S> sac_init(const SacParams& p, std::uint64_t seed);

template <class S>
void sac_update(const SacParams& p, SacState<S>& st, SacWorkspace<S>& ws, const SacBatch<S>& batch, SacMetrics& m);

// dense-product FLOPs of one update (2 m k n per product), with or without the actor step
double sac_update_flops(const SacParams& p, bool actor_step = true);

}  // namespace curio::nn
