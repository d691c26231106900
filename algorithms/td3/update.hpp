#pragma once
// One TD3 gradient update at kernel level (Fujimoto et al. 2018, "Addressing Function
// Approximation Error in Actor-Critic Methods"; CleanRL's td3_continuous_action.py).
//
//   a' = clip(mu'(s') + clip(policy_noise * eps, -noise_clip, noise_clip) * scale, low, high)
//   y  = r + gamma (1 - d) min_i Qbar_i(s', a')
//   J(psi_i) = (1/B) sum (Q_i(s, a) - y)^2, one Adam step on each critic
//   every policy_frequency updates (delayed), with the updated critics:
//     J(theta) = -(1/B) sum Q_1(s, mu(s)), one Adam step on the actor
//     mu' = tau mu + (1 - tau) mu',  Qbar_i = tau Q_i + (1 - tau) Qbar_i
//
// Implementation details: as sac_update.hpp (Params/State/Workspace/Metrics, fixed shards,
// bit-identical for any thread count, no allocation after the workspace is built). The actor is
// the deterministic tanh head: mu(s) = tanh(net(s)) * scale + bias.
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "engine/nn/heads.hpp"
#include "engine/nn/mlp.hpp"
#include "engine/nn/optim.hpp"
#include "algorithms/actor_critic.hpp"

namespace curio::nn {

struct Td3Params {
  int obs_dim = 0;
  int act_dim = 0;
  std::vector<int> hidden{256, 256};   // hidden widths of actor and critics
  bool layer_norm = false;
  int batch_size = 256;
  int n_shards = 4;                    // fixed shards of the mini-batch (not the thread count)
  double gamma = 0.99;
  double tau = 0.005;
  double learning_rate = 3e-4;         // actor and critics
  double policy_noise = 0.2;           // target policy smoothing, in units of the action scale
  double noise_clip = 0.5;
  int policy_frequency = 2;            // delayed actor and target updates
  std::vector<double> action_low;      // (act_dim) empty: -1
  std::vector<double> action_high;     // (act_dim) empty: +1
  double adam_beta1 = 0.9, adam_beta2 = 0.999, adam_eps = 1e-8;
};

template <class S>
struct Td3State {
  Mlp<S> actor, actor_target;    // obs_dim -> hidden -> act_dim (tanh head)
  Mlp<S> qf1, qf2, qf1_target, qf2_target;
  AdamState<S> actor_adam, qf1_adam, qf2_adam;
  std::int64_t n_updates = 0;
  void visit(const std::function<void(const std::string&, TensorRef<S>)>& f,
             const std::function<void(const std::string&, std::int64_t&)>& g);
};

template <class S>
struct Td3Batch {
  ConstMatView<S> obs;         // (obs_dim x B)
  ConstMatView<S> actions;     // (act_dim x B)
  ConstMatView<S> rewards;     // (1 x B)
  ConstMatView<S> next_obs;    // (obs_dim x B)
  ConstMatView<S> dones;       // (1 x B)
  ConstMatView<S> noise_next;  // (act_dim x B) N(0, 1) for the target policy smoothing
};

struct Td3Metrics {
  double qf1_values = 0, qf2_values = 0;
  double qf1_loss = 0, qf2_loss = 0, qf_loss = 0;
  double actor_loss = 0;
  bool actor_updated = false;
};

template <class S>
struct Td3Workspace {
  Td3Workspace() = default;
  explicit Td3Workspace(const Td3Params& p);
  SquashSpec<S> squash;
  Vector<S> low, high;                  // (act_dim) action bounds
  std::vector<detail::UpdateShard<S>> shards;
  std::vector<TanhCache<S>> heads;      // per shard
  std::array<Vector<S>, 2> grad_qf;     // (n_critic_params) reduced critic gradients
  Vector<S> grad_actor;                 // (n_actor_params)
};

MlpSpec td3_actor_spec(const Td3Params& p);
MlpSpec td3_critic_spec(const Td3Params& p);

template <class S>
Td3State<S> td3_init(const Td3Params& p, std::uint64_t seed);

template <class S>
void td3_update(const Td3Params& p, Td3State<S>& st, Td3Workspace<S>& ws, const Td3Batch<S>& batch, Td3Metrics& m);

// dense-product FLOPs of one update (2 m k n per product), with or without the actor step
double td3_update_flops(const Td3Params& p, bool actor_step = true);

}  // namespace curio::nn
