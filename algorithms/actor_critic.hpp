#pragma once
// Pieces shared by the actor-critic updates (sac_update, td3_update): the per-shard workspace,
// the twin-critic TD step, and the reduction of shard gradients fused with Adam.
//
// Determinism: the mini-batch is cut into a fixed number of shards; a unit of work is one network
// on one shard and writes only its own buffers; shard gradients are summed in shard order; the
// elementwise passes (reduction + Adam, Polyak) do not depend on how [0, n) is cut. So the thread
// count changes the speed, never a bit of the result.
#include <algorithm>
#include <array>
#include <vector>

#include "engine/nn/losses.hpp"
#include "engine/nn/mlp.hpp"
#include "engine/nn/optim.hpp"
#include "engine/nn/threads.hpp"

namespace curio::nn::detail {

// elements per range of the elementwise passes (a multiple of 16: whole cache lines per thread)
constexpr std::int64_t kGrain = 2048;

template <class S>
struct UpdateShard {
  UpdateShard() = default;
  UpdateShard(int col0_, int cols_, int obs_dim, int act_dim, const MlpLayout& actor_layout,
              const MlpLayout& critic_layout)
      : col0(col0_),
        cols(cols_),
        critic_in(Matrix<S>::Zero(obs_dim + act_dim, cols_)),
        critic_in_pi(Matrix<S>::Zero(obs_dim + act_dim, cols_)),
        actor(actor_layout, cols_),
        critic{MlpCache<S>(critic_layout, cols_), MlpCache<S>(critic_layout, cols_)},
        y(Matrix<S>::Zero(1, cols_)),
        reward(Matrix<S>::Zero(1, cols_)),
        g_q{Matrix<S>::Zero(1, cols_), Matrix<S>::Zero(1, cols_)},
        dq_da{Matrix<S>::Zero(act_dim, cols_), Matrix<S>::Zero(act_dim, cols_)},
        grad_critic{Vector<S>::Zero(critic_layout.n_params()), Vector<S>::Zero(critic_layout.n_params())},
        grad_actor(Vector<S>::Zero(actor_layout.n_params())) {}
  int col0 = 0;                           // first column of the shard in the mini-batch
  int cols = 0;                           // samples in the shard
  Matrix<S> critic_in;                    // (obs_dim + act_dim x cols) [s; a] of the mini-batch
  Matrix<S> critic_in_pi;                 // (obs_dim + act_dim x cols) [s'; a'] then [s; pi(s)]
  MlpCache<S> actor;                      // actor activations
  std::array<MlpCache<S>, 2> critic;      // critic (and target critic) activations
  Matrix<S> y;                            // (1 x cols) TD target
  Matrix<S> reward;                       // (1 x cols) the reward after SacBatch::reward_hook
  std::array<Matrix<S>, 2> g_q;           // (1 x cols) d loss / d q_i
  std::array<Matrix<S>, 2> dq_da;         // (act_dim x cols) the action rows of critic i's input
                                          // gradient, copied out of its cache (a small tensor to
                                          // hand to another core instead of the whole cache)
  std::array<Vector<S>, 2> grad_critic;   // (n_critic_params) this shard's critic gradients
  Vector<S> grad_actor;                   // (n_actor_params) this shard's actor gradient
  std::array<double, 2> qf_loss{};        // shard parts of the losses and means
  std::array<double, 2> qf_value{};
  double actor_loss = 0;
  double log_prob_sum = 0;                // sum over the shard of log pi (SAC)
  double temperature_loss = 0;
  double extra_loss = 0;                  // an extra actor term's part (SAC's actor_extra hook)
};

// shard s covers columns [s B / n_shards, (s + 1) B / n_shards)
template <class S>
std::vector<UpdateShard<S>> make_shards(int batch_size, int n_shards, int obs_dim, int act_dim,
                                        const MlpLayout& actor_layout, const MlpLayout& critic_layout) {
  std::vector<UpdateShard<S>> shards;
  shards.reserve(static_cast<size_t>(n_shards));
  for (int s = 0; s < n_shards; ++s) {
    const int c0 = static_cast<int>(static_cast<long>(s) * batch_size / n_shards);
    const int c1 = static_cast<int>(static_cast<long>(s + 1) * batch_size / n_shards);
    shards.emplace_back(c0, c1 - c0, obs_dim, act_dim, actor_layout, critic_layout);
  }
  return shards;
}

// [top; bottom] into dst, column counts equal
template <class S, class A, class B>
void stack_rows(Matrix<S>& dst, const A& top, const B& bottom) {
  dst.topRows(top.rows()) = top;
  dst.bottomRows(bottom.rows()) = bottom;
}

// sum the shards' gradients (in shard order) into sum on [b, e)
template <class S, class GradOf>
void reduce_range(Vector<S>& sum, std::vector<UpdateShard<S>>& shards, GradOf grad_of, std::int64_t b, std::int64_t e) {
  S* out = sum.data();
  const S* g0 = grad_of(shards[0]).data();
  for (std::int64_t i = b; i < e; ++i) out[i] = g0[i];
  for (size_t s = 1; s < shards.size(); ++s) {
    const S* g = grad_of(shards[s]).data();
    for (std::int64_t i = b; i < e; ++i) out[i] += g[i];
  }
}

// sum the shards' gradients (in shard order) into sum, then one Adam step on params
template <class S, class GradOf>
void reduce_adam(const AdamConfig& cfg, AdamState<S>& st, Vector<S>& params, Vector<S>& sum,
                 std::vector<UpdateShard<S>>& shards, GradOf grad_of) {
  const AdamStep<S> k = adam_begin(cfg, st);
  parallel_ranges(params.size(), kGrain, [&](std::int64_t b, std::int64_t e) {
    reduce_range(sum, shards, grad_of, b, e);
    adam_update(k, params.data(), sum.data(), st.m.data(), st.v.data(), b, e);
  });
}

// both (target) critics on every shard's critic_in_pi into the shards' critic caches, as units
// (shard s, critic i) = 2 s + i, so critic i runs on the core that runs its other passes and Adam
template <class S>
void twin_forward_pi(const Mlp<S>& q1, const Mlp<S>& q2, std::vector<UpdateShard<S>>& shards) {
  parallel_units(2 * static_cast<int>(shards.size()), [&](int unit) {
    UpdateShard<S>& sh = shards[static_cast<size_t>(unit / 2)];
    mlp_forward(unit % 2 == 0 ? q1 : q2, cview(sh.critic_in_pi), sh.critic[static_cast<size_t>(unit % 2)]);
  });
}

// critic i's TD pass on one shard, in two halves: the forward pass on x = [s; a] (which does not
// need the target), then J = (1/B) sum (q_i - y)^2 and the backward pass into the shard's
// gradient of critic i (which needs y). critic_td is both.
template <class S>
void critic_td_forward(const Mlp<S>& qf, ConstMatView<S> x, UpdateShard<S>& sh, int i) {
  mlp_forward(qf, x, sh.critic[static_cast<size_t>(i)]);
}
template <class S>
void critic_td_backward(const Mlp<S>& qf, ConstMatView<S> x, UpdateShard<S>& sh, int i, S inv_batch) {
  MlpCache<S>& c = sh.critic[static_cast<size_t>(i)];
  sh.qf_loss[static_cast<size_t>(i)] = mse_td_loss(view(c.output()), cview(sh.y), inv_batch, view(sh.g_q[i]));
  sh.qf_value[static_cast<size_t>(i)] = static_cast<double>(c.output().sum() * inv_batch);
  mlp_backward(qf, x, c, cview(sh.g_q[i]), sh.grad_critic[static_cast<size_t>(i)].data(), false);
}
template <class S>
void critic_td(const Mlp<S>& qf, ConstMatView<S> x, UpdateShard<S>& sh, int i, S inv_batch) {
  critic_td_forward(qf, x, sh, i);
  critic_td_backward(qf, x, sh, i, inv_batch);
}

// critic i's parameters [b, e): the shard reduction of its gradient, its Adam step (k from
// adam_begin) and, when target is given, the Polyak step of its target (one pass over memory)
template <class S>
void critic_adam(const AdamStep<S>& k, Mlp<S>& qf, Mlp<S>* target, S tau, AdamState<S>& adam, Vector<S>& grad_sum,
                 std::vector<UpdateShard<S>>& shards, int i, std::int64_t b, std::int64_t e) {
  reduce_range(grad_sum, shards,
               [i](UpdateShard<S>& sh) -> const Vector<S>& { return sh.grad_critic[static_cast<size_t>(i)]; }, b, e);
  adam_update(k, qf.params().data(), grad_sum.data(), adam.m.data(), adam.v.data(), b, e);
  if (target) polyak_update(qf.params().data(), target->params().data(), tau, b, e);
}

// twin-critic TD step: critic_td per (critic, shard), then critic_adam over ranges of each
// critic's parameters (fused: one pass over memory, one barrier)
template <class S>
void critic_step(const AdamConfig& cfg, std::array<Mlp<S>*, 2> qf, std::array<Mlp<S>*, 2> target, S tau,
                 std::array<AdamState<S>*, 2> adam, std::array<Vector<S>*, 2> grad_sum,
                 std::vector<UpdateShard<S>>& shards, S inv_batch) {
  const int n_shards = static_cast<int>(shards.size());
  parallel_units(2 * n_shards, [&](int unit) {
    UpdateShard<S>& sh = shards[static_cast<size_t>(unit / 2)];
    critic_td(*qf[unit % 2], cview(sh.critic_in), sh, unit % 2, inv_batch);
  });
  const std::array<AdamStep<S>, 2> k{adam_begin(cfg, *adam[0]), adam_begin(cfg, *adam[1])};
  // units (critic i, range r of R): with unit u on thread u mod T, critic i's parameters, moments
  // and targets stay on the core that ran its forward and backward passes (units 2 s + i above),
  // instead of every range crossing both critics and both cores
  const std::int64_t n = qf[0]->params().size();
  const int n_ranges = std::max(1, threads() / 2);
  const std::int64_t n_grains = (n + kGrain - 1) / kGrain;
  const std::int64_t per = (n_grains + n_ranges - 1) / n_ranges;
  parallel_units(2 * n_ranges, [&](int unit) {
    const int i = unit % 2;
    const std::int64_t r = unit / 2;
    const std::int64_t b = std::min(n, r * per * kGrain), e = std::min(n, (r + 1) * per * kGrain);
    if (b < e) critic_adam(k[i], *qf[i], target[i], tau, *adam[i], *grad_sum[i], shards, i, b, e);
  });
}

// target = tau source + (1 - tau) target for several networks
template <class S>
void polyak(std::initializer_list<std::pair<const Mlp<S>*, Mlp<S>*>> pairs, S tau) {
  for (const auto& pair : pairs) {
    const Mlp<S>* src = pair.first;  // named copies: clang 14 cannot capture structured bindings
    Mlp<S>* dst = pair.second;
    parallel_ranges(src->params().size(), kGrain, [&](std::int64_t b, std::int64_t e) {
      polyak_update(src->params().data(), dst->params().data(), tau, b, e);
    });
  }
}

}  // namespace curio::nn::detail
