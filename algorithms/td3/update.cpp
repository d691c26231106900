#include "algorithms/td3/update.hpp"

#include <algorithm>

namespace curio::nn {
namespace {

AdamConfig adam_of(const Td3Params& p) { return {p.learning_rate, p.adam_beta1, p.adam_beta2, p.adam_eps}; }

}  // namespace

MlpSpec td3_actor_spec(const Td3Params& p) { return {p.obs_dim, p.hidden, p.act_dim, p.layer_norm}; }
MlpSpec td3_critic_spec(const Td3Params& p) { return {p.obs_dim + p.act_dim, p.hidden, 1, p.layer_norm}; }

template <class S>
void Td3State<S>::visit(const std::function<void(const std::string&, TensorRef<S>)>& f,
                        const std::function<void(const std::string&, std::int64_t&)>& g) {
  const auto net = [&](const std::string& name, Mlp<S>& m) {
    m.visit([&](const std::string& t, TensorRef<S> r) { f(name + "/" + t, r); });
  };
  net("actor", actor);
  net("actor_target", actor_target);
  net("qf1", qf1);
  net("qf2", qf2);
  net("qf1_target", qf1_target);
  net("qf2_target", qf2_target);
  actor_adam.visit("actor_adam/", f, g);
  qf1_adam.visit("qf1_adam/", f, g);
  qf2_adam.visit("qf2_adam/", f, g);
  g("n_updates", n_updates);
}

template <class S>
Td3Workspace<S>::Td3Workspace(const Td3Params& p)
    : squash(SquashSpec<S>::unit(p.act_dim)),
      low(Vector<S>::Constant(p.act_dim, S(-1))),
      high(Vector<S>::Constant(p.act_dim, S(1))),
      shards(detail::make_shards<S>(p.batch_size, p.n_shards, p.obs_dim, p.act_dim, MlpLayout(td3_actor_spec(p)),
                                    MlpLayout(td3_critic_spec(p)))) {
  for (int j = 0; j < p.act_dim; ++j) {
    if (!p.action_low.empty()) low(j) = static_cast<S>(p.action_low[static_cast<size_t>(j)]);
    if (!p.action_high.empty()) high(j) = static_cast<S>(p.action_high[static_cast<size_t>(j)]);
    squash.scale(j) = (high(j) - low(j)) / S(2);
    squash.bias(j) = (high(j) + low(j)) / S(2);
  }
  for (const auto& sh : shards) heads.emplace_back(p.act_dim, sh.cols);
  const Index n_critic = MlpLayout(td3_critic_spec(p)).n_params();
  grad_qf = {Vector<S>::Zero(n_critic), Vector<S>::Zero(n_critic)};
  grad_actor = Vector<S>::Zero(MlpLayout(td3_actor_spec(p)).n_params());
}

template <class S>
Td3State<S> td3_init(const Td3Params& p, std::uint64_t seed) {
  Td3State<S> st;
  st.actor = Mlp<S>(td3_actor_spec(p));
  st.qf1 = Mlp<S>(td3_critic_spec(p));
  st.qf2 = Mlp<S>(td3_critic_spec(p));
  Rng r0(seed, StreamPurpose::kInit, 0), r1(seed, StreamPurpose::kInit, 1), r2(seed, StreamPurpose::kInit, 2);
  st.actor.init(r0);
  st.qf1.init(r1);
  st.qf2.init(r2);
  st.actor_target = st.actor;
  st.qf1_target = st.qf1;
  st.qf2_target = st.qf2;
  st.actor_adam = AdamState<S>(st.actor.params().size());
  st.qf1_adam = AdamState<S>(st.qf1.params().size());
  st.qf2_adam = AdamState<S>(st.qf2.params().size());
  return st;
}

template <class S>
void td3_update(const Td3Params& p, Td3State<S>& st, Td3Workspace<S>& ws, const Td3Batch<S>& b, Td3Metrics& m) {
  using detail::UpdateShard;
  const int n_shards = static_cast<int>(ws.shards.size());
  const S inv_batch = S(1) / static_cast<S>(p.batch_size);
  const S gamma = static_cast<S>(p.gamma);
  const S policy_noise = static_cast<S>(p.policy_noise);
  const S noise_clip = static_cast<S>(p.noise_clip);

  // TD target at the smoothed target action, no gradient
  parallel_units(n_shards, [&](int s) {
    UpdateShard<S>& sh = ws.shards[static_cast<size_t>(s)];
    TanhCache<S>& head = ws.heads[static_cast<size_t>(s)];
    const auto next_obs = cols(b.next_obs, sh.col0, sh.cols);
    const auto noise = cols(b.noise_next, sh.col0, sh.cols);
    mlp_forward(st.actor_target, next_obs, sh.actor);
    tanh_forward(ws.squash, view(sh.actor.output()), head);
    // a' = clip(mu'(s') + clip(policy_noise eps, -c, c) scale, low, high)
    for (Index j = 0; j < sh.cols; ++j)
      for (Index i = 0; i < p.act_dim; ++i) {
        const S n = std::clamp(policy_noise * noise(i, j), -noise_clip, noise_clip) * ws.squash.scale(i);
        head.action(i, j) = std::clamp(head.action(i, j) + n, ws.low(i), ws.high(i));
      }
    detail::stack_rows(sh.critic_in_pi, next_obs, head.action);
    detail::stack_rows(sh.critic_in, cols(b.obs, sh.col0, sh.cols), cols(b.actions, sh.col0, sh.cols));
  });
  // the target critics as separate units (target critic i on the core that updates it)
  detail::twin_forward_pi(st.qf1_target, st.qf2_target, ws.shards);
  for (int s = 0; s < n_shards; ++s) {
    UpdateShard<S>& sh = ws.shards[static_cast<size_t>(s)];
    td3_target(cols(b.rewards, sh.col0, sh.cols), cols(b.dones, sh.col0, sh.cols), view(sh.critic[0].output()),
               view(sh.critic[1].output()), gamma, view(sh.y));
  }

  // twin-critic TD step
  // (on delayed steps the target critics' Polyak step is fused into the critics' Adam pass: the
  // actor step does not change the critics, so this equals CleanRL's update after the actor step)
  m.actor_updated = st.n_updates % p.policy_frequency == 0;
  detail::critic_step(adam_of(p), {&st.qf1, &st.qf2},
                      m.actor_updated ? std::array<Mlp<S>*, 2>{&st.qf1_target, &st.qf2_target} : std::array<Mlp<S>*, 2>{},
                      static_cast<S>(p.tau), {&st.qf1_adam, &st.qf2_adam}, {&ws.grad_qf[0], &ws.grad_qf[1]}, ws.shards,
                      inv_batch);
  m.qf1_loss = m.qf2_loss = m.qf1_values = m.qf2_values = 0;
  for (const auto& sh : ws.shards) {
    m.qf1_loss += sh.qf_loss[0];
    m.qf2_loss += sh.qf_loss[1];
    m.qf1_values += sh.qf_value[0];
    m.qf2_values += sh.qf_value[1];
  }
  m.qf_loss = 0.5 * (m.qf1_loss + m.qf2_loss);

  // delayed actor step and target updates
  if (m.actor_updated) {
    parallel_units(n_shards, [&](int s) {
      UpdateShard<S>& sh = ws.shards[static_cast<size_t>(s)];
      TanhCache<S>& head = ws.heads[static_cast<size_t>(s)];
      const auto obs = cols(b.obs, sh.col0, sh.cols);
      // J = -(1/B) sum q1(s, mu(s)); dJ/da through qf1's input gradient
      mlp_forward(st.actor, obs, sh.actor);
      tanh_forward(ws.squash, view(sh.actor.output()), head);
      detail::stack_rows(sh.critic_in_pi, obs, head.action);
      const auto x_pi = cview(sh.critic_in_pi);
      mlp_forward(st.qf1, x_pi, sh.critic[0]);
      sh.actor_loss = static_cast<double>(td3_actor_loss(view(sh.critic[0].output()), inv_batch, view(sh.g_q[0])));
      mlp_backward(st.qf1, x_pi, sh.critic[0], cview(sh.g_q[0]), static_cast<S*>(nullptr),
                   true);
      head.g_action = sh.critic[0].grad_input.bottomRows(p.act_dim);
      tanh_backward(ws.squash, head);
      mlp_backward(st.actor, obs, sh.actor, cview(head.grad_raw), sh.grad_actor.data(),
                   false);
    });
    detail::reduce_adam(adam_of(p), st.actor_adam, st.actor.params(), ws.grad_actor, ws.shards,
                        [](UpdateShard<S>& sh) -> const Vector<S>& { return sh.grad_actor; });
    m.actor_loss = 0;
    for (const auto& sh : ws.shards) m.actor_loss += sh.actor_loss;
    detail::polyak<S>({{&st.actor, &st.actor_target}}, static_cast<S>(p.tau));
  }
  st.n_updates += 1;
}

double td3_update_flops(const Td3Params& p, bool actor_step) {
  const MlpSpec actor = td3_actor_spec(p), critic = td3_critic_spec(p);
  const int bs = p.batch_size;
  double f = mlp_forward_flops(actor, bs) + 2 * mlp_forward_flops(critic, bs);
  f += 2 * (mlp_forward_flops(critic, bs) + mlp_backward_flops(critic, bs, true, false));
  if (actor_step)
    f += mlp_forward_flops(actor, bs) + mlp_forward_flops(critic, bs) + mlp_backward_flops(critic, bs, false, true) +
       mlp_backward_flops(actor, bs, true, false);
  return f;
}

template struct Td3State<float>;
template struct Td3State<double>;
template struct Td3Workspace<float>;
template struct Td3Workspace<double>;
template Td3State<float> td3_init(const Td3Params&, std::uint64_t);
template Td3State<double> td3_init(const Td3Params&, std::uint64_t);
template void td3_update(const Td3Params&, Td3State<float>&, Td3Workspace<float>&, const Td3Batch<float>&, Td3Metrics&);
template void td3_update(const Td3Params&, Td3State<double>&, Td3Workspace<double>&, const Td3Batch<double>&,
                         Td3Metrics&);

}  // namespace curio::nn
