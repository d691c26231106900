#include "algorithms/sac/update.hpp"

#include <cmath>

namespace curio::nn {
namespace {

template <class S>
SquashSpec<S> squash_of(const SacParams& p) {
  SquashSpec<S> sq = SquashSpec<S>::unit(p.act_dim);
  for (int j = 0; j < p.act_dim; ++j) {
    const double lo = p.action_low.empty() ? -1.0 : p.action_low[static_cast<size_t>(j)];
    const double hi = p.action_high.empty() ? 1.0 : p.action_high[static_cast<size_t>(j)];
    sq.scale(j) = static_cast<S>((hi - lo) / 2);
    sq.bias(j) = static_cast<S>((hi + lo) / 2);
  }
  return sq;
}

AdamConfig adam_of(const SacParams& p, double lr) { return {lr, p.adam_beta1, p.adam_beta2, p.adam_eps}; }

}  // namespace

MlpSpec sac_actor_spec(const SacParams& p) { return {p.obs_dim, p.hidden, 2 * p.act_dim, p.layer_norm}; }
MlpSpec sac_critic_spec(const SacParams& p) { return {p.obs_dim + p.act_dim, p.hidden, 1, p.layer_norm}; }

template <class S>
void SacState<S>::visit(const std::function<void(const std::string&, TensorRef<S>)>& f,
                        const std::function<void(const std::string&, std::int64_t&)>& g) {
  const auto net = [&](const std::string& name, Mlp<S>& m) {
    m.visit([&](const std::string& t, TensorRef<S> r) { f(name + "/" + t, r); });
  };
  net("actor", actor);
  net("qf1", qf1);
  net("qf2", qf2);
  net("qf1_target", qf1_target);
  net("qf2_target", qf2_target);
  actor_adam.visit("actor_adam/", f, g);
  qf1_adam.visit("qf1_adam/", f, g);
  qf2_adam.visit("qf2_adam/", f, g);
  f("log_alpha", {&log_alpha, 1, 1});
  alpha_adam.visit("alpha_adam/", f, g);
  g("n_updates", n_updates);
}

template <class S>
SacWorkspace<S>::SacWorkspace(const SacParams& p)
    : squash(squash_of<S>(p)),
      shards(detail::make_shards<S>(p.batch_size, p.n_shards, p.obs_dim, p.act_dim, MlpLayout(sac_actor_spec(p)),
                                    MlpLayout(sac_critic_spec(p)))) {
  for (const auto& sh : shards) {
    heads.emplace_back(p.act_dim, sh.cols);
    heads_pi.emplace_back(p.act_dim, sh.cols);
    actor_pi.emplace_back(MlpLayout(sac_actor_spec(p)), sh.cols);
    critic_in_actor.push_back(Matrix<S>::Zero(p.obs_dim + p.act_dim, sh.cols));
  }
  noise_next = Matrix<S>::Zero(p.act_dim, p.batch_size);
  noise_pi = Matrix<S>::Zero(p.act_dim, p.batch_size);
  noise = NoiseAhead<S>(2, p.act_dim, p.batch_size);
  if (shards.size() == 1) {
    lane0_sa = Matrix<S>::Zero(p.obs_dim + p.act_dim, p.batch_size);
    lane0_next = Matrix<S>::Zero(p.obs_dim + p.act_dim, p.batch_size);
    lane1_pi = Matrix<S>::Zero(p.obs_dim + p.act_dim, p.batch_size);
    const MlpLayout critic(sac_critic_spec(p));
    target_out = {MlpCache<S>(critic, p.batch_size), MlpCache<S>(critic, p.batch_size)};
  }
  const Index n_critic = MlpLayout(sac_critic_spec(p)).n_params();
  grad_qf = {Vector<S>::Zero(n_critic), Vector<S>::Zero(n_critic)};
  grad_actor = Vector<S>::Zero(MlpLayout(sac_actor_spec(p)).n_params());
}

template <class S>
SacState<S> sac_init(const SacParams& p, std::uint64_t seed) {
  SacState<S> st;
  st.actor = Mlp<S>(sac_actor_spec(p));
  st.qf1 = Mlp<S>(sac_critic_spec(p));
  st.qf2 = Mlp<S>(sac_critic_spec(p));
  Rng r0(seed, StreamPurpose::kInit, 0), r1(seed, StreamPurpose::kInit, 1), r2(seed, StreamPurpose::kInit, 2);
  st.actor.init(r0);
  st.qf1.init(r1);
  st.qf2.init(r2);
  st.qf1_target = st.qf1;
  st.qf2_target = st.qf2;
  st.actor_adam = AdamState<S>(st.actor.params().size());
  st.qf1_adam = AdamState<S>(st.qf1.params().size());
  st.qf2_adam = AdamState<S>(st.qf2.params().size());
  st.log_alpha = static_cast<S>(std::log(p.alpha));
  st.alpha_adam = AdamState<S>(1);
  return st;
}

namespace {

using detail::UpdateShard;

// The pieces of one update on shard s, shared by the sharded form (units on any thread) and the
// two-lane form (one shard, see sac_update_lanes).

// this update's noise from the caller's stream (drawn ahead when it could be)
template <class S>
NoiseAhead<S>& noise_ahead(SacWorkspace<S>& ws, const SacBatch<S>& b) {
  return b.noise_ahead ? *b.noise_ahead : ws.noise;
}
template <class S>
void take_noise(const SacBatch<S>& b, SacWorkspace<S>& ws) {
  Matrix<S>* const out[] = {&ws.noise_next, &ws.noise_pi};
  noise_ahead(ws, b).take(*b.noise_rng, out);
}

// a' ~ pi(.|s') for the target with its critic input [s'; a'], and the critic input [s; a]
template <class S>
void sample_next(const SacState<S>& st, SacWorkspace<S>& ws, const SacBatch<S>& b, ConstMatView<S> noise, int s) {
  UpdateShard<S>& sh = ws.shards[static_cast<size_t>(s)];
  TanhGaussianCache<S>& head = ws.heads[static_cast<size_t>(s)];
  const auto next_obs = cols(b.next_obs, sh.col0, sh.cols);
  mlp_forward(st.actor, next_obs, sh.actor);
  tanh_gaussian_forward(ws.squash, view(sh.actor.output()), cols(noise, sh.col0, sh.cols), head);
  detail::stack_rows(sh.critic_in_pi, next_obs, head.action);
  detail::stack_rows(sh.critic_in, cols(b.obs, sh.col0, sh.cols), cols(b.actions, sh.col0, sh.cols));
}

// a ~ pi(.|s) for the actor step (the actor before it changes) with its critic input [s; a]
template <class S>
void sample_pi(const SacState<S>& st, SacWorkspace<S>& ws, const SacBatch<S>& b, ConstMatView<S> noise, int s) {
  const UpdateShard<S>& sh = ws.shards[static_cast<size_t>(s)];
  const auto obs = cols(b.obs, sh.col0, sh.cols);
  TanhGaussianCache<S>& head = ws.heads_pi[static_cast<size_t>(s)];
  MlpCache<S>& cache = ws.actor_pi[static_cast<size_t>(s)];
  mlp_forward(st.actor, obs, cache);
  tanh_gaussian_forward(ws.squash, view(cache.output()), cols(noise, sh.col0, sh.cols), head);
  detail::stack_rows(ws.critic_in_actor[static_cast<size_t>(s)], obs, head.action);
}

// soft TD target of shard s from the target critics' outputs q1', q2' at a'
template <class S>
void td_target(SacWorkspace<S>& ws, const SacBatch<S>& b, int s, const Matrix<S>& q1, const Matrix<S>& q2, S gamma,
               S alpha) {
  UpdateShard<S>& sh = ws.shards[static_cast<size_t>(s)];
  TanhGaussianCache<S>& next = ws.heads[static_cast<size_t>(s)];
  if (b.reward_hook) {
    sh.reward = cols(b.rewards, sh.col0, sh.cols);
    (*b.reward_hook)(s, sh.col0, sh.cols, next, view(sh.reward));
    sac_target(cview(sh.reward), cols(b.dones, sh.col0, sh.cols), view(q1), view(q2), cview(next.log_prob), gamma, alpha,
               view(sh.y));
    return;
  }
  sac_target(cols(b.rewards, sh.col0, sh.cols), cols(b.dones, sh.col0, sh.cols), view(q1), view(q2),
             cview(next.log_prob), gamma, alpha, view(sh.y));
}

// J = (1/B) sum alpha log pi - min q and its gradients with respect to both critics' outputs
// (the critics' forward passes at [s; a ~ pi(.|s)] are in the shard's critic caches)
template <class S>
void actor_loss(SacWorkspace<S>& ws, int s, S alpha, S inv_batch) {
  UpdateShard<S>& sh = ws.shards[static_cast<size_t>(s)];
  TanhGaussianCache<S>& head = ws.heads_pi[static_cast<size_t>(s)];
  head.zero_grads();
  sh.actor_loss = static_cast<double>(sac_actor_loss(view(sh.critic[0].output()), view(sh.critic[1].output()), head,
                                                     alpha, inv_batch, view(sh.g_q[0]), view(sh.g_q[1])));
}

// dJ/da through critic i at x = [s; a] (no parameter gradient): the action rows of its input
// gradient, into the shard's dq_da[i]
template <class S>
void critic_action_grad(const SacParams& p, const Mlp<S>& q, ConstMatView<S> x, UpdateShard<S>& sh, int i) {
  MlpCache<S>& c = sh.critic[static_cast<size_t>(i)];
  mlp_backward(q, x, c, cview(sh.g_q[i]), static_cast<S*>(nullptr), true);
  sh.dq_da[static_cast<size_t>(i)] = c.grad_input.bottomRows(p.act_dim);
}

// dJ/da = the sum of both critics' dq_da, back through the head and the actor into the shard's
// actor gradient; the shard's part of the temperature loss
template <class S>
void actor_backward(const SacState<S>& st, SacWorkspace<S>& ws, const SacBatch<S>& b, int s, S target_entropy,
                    S inv_batch) {
  UpdateShard<S>& sh = ws.shards[static_cast<size_t>(s)];
  TanhGaussianCache<S>& head = ws.heads_pi[static_cast<size_t>(s)];
  head.g_action = sh.dq_da[0] + sh.dq_da[1];
  sh.extra_loss = b.actor_extra ? (*b.actor_extra)(s, sh.col0, sh.cols, head) : 0.0;
  tanh_gaussian_backward(ws.squash, head);
  mlp_backward(st.actor, cols(b.obs, sh.col0, sh.cols), ws.actor_pi[static_cast<size_t>(s)], cview(head.grad_raw),
               sh.grad_actor.data(), false);
  sh.log_prob_sum = static_cast<double>(head.log_prob.sum());
  sh.temperature_loss =
      static_cast<double>(temperature_loss(cview(head.log_prob), st.log_alpha, target_entropy, inv_batch));
}

template <class S>
S target_entropy_of(const SacParams& p) {
  return static_cast<S>(std::isnan(p.target_entropy) ? -static_cast<double>(p.act_dim) : p.target_entropy);
}

const auto actor_grad = [](auto& sh) -> const auto& { return sh.grad_actor; };

// One shard on two lanes (LanePlan): lane 0 (this thread) owns the actor and critic 1, lane 1
// owns critic 2, the noise and the target's sample. Each network's passes, Adam step and Polyak
// step run on its lane, so its parameters, moments and activations stay in that core's cache.
// What crosses is small, and each lane stacks its own copies of the critics' inputs from the
// batch: a cache line written on one core and read on the other costs ~0.1 us here (measured:
// a task that read a 4 x 100 input stacked on the other core took 2.6 us longer).
//
//   lane 0                                    lane 1
//   critic 1 forward at [s; a]                noise (drawn ahead by the last update)
//   sample_pi                 <- noise        sample_next
//   target q1 at [s'; a']     <- sample_next  target q2 at [s'; a']
//                                             critic 2 forward at [s; a]
//                                             td_target           <- target q1
//   critic 1 step             <- td_target    critic 2 step       <- sample_pi
//   actor_loss                <- critic 2 step
//   critic 1 dq/da                            critic 2 dq/da      <- actor_loss
//   actor_backward, Adam      <- critic 2 dq/da
//                                             the next update's noise, ahead; prefetch the actor
//
// sample_next -> target q1 -> td_target -> critic steps -> actor_loss -> dq/da -> actor_backward
// is the critical path; everything else is placed off it.
// The same arithmetic on the same inputs as the sharded form with one shard: the same bits.
// the two lanes' tasks (the diagram above), in the order of their ids in the plan
enum LaneTask {
  kFwd1, kNoise, kSampleNext, kSamplePi, kTarget1, kTarget2, kFwd2, kTdTarget, kCritic1, kCritic2, kLoss, kGrad1,
  kGrad2, kActor, kNoiseAhead
};

// each task's lane and the tasks of the other lane it waits for
inline void build_lane_plan(LanePlan& plan) {
  plan.add(0, {});             // kFwd1
  plan.add(1, {});             // kNoise
  plan.add(1, {});             // kSampleNext
  plan.add(0, {kNoise});       // kSamplePi
  plan.add(0, {kSampleNext});  // kTarget1
  plan.add(1, {});             // kTarget2
  plan.add(1, {});             // kFwd2
  plan.add(1, {kTarget1});     // kTdTarget
  plan.add(0, {kTdTarget});    // kCritic1
  plan.add(1, {kSamplePi});    // kCritic2
  plan.add(0, {kCritic2});     // kLoss
  plan.add(0, {});             // kGrad1
  plan.add(1, {kLoss});        // kGrad2
  plan.add(0, {kGrad2});       // kActor
  plan.add(1, {});             // kNoiseAhead
}

// the actor's step on one shard's gradient: backward, reduce, Adam
template <class S>
void lane_actor_step(const SacParams& p, SacState<S>& st, SacWorkspace<S>& ws, const SacBatch<S>& b, S inv_batch) {
  actor_backward(st, ws, b, 0, target_entropy_of<S>(p), inv_batch);
  const AdamStep<S> k = adam_begin(adam_of(p, p.policy_lr), st.actor_adam);
  const std::int64_t n = st.actor.params().size();
  detail::reduce_range(ws.grad_actor, ws.shards, actor_grad, 0, n);
  adam_update(k, st.actor.params().data(), ws.grad_actor.data(), st.actor_adam.m.data(), st.actor_adam.v.data(), 0, n);
}

template <class S>
void sac_update_lanes(const SacParams& p, SacState<S>& st, SacWorkspace<S>& ws, const SacBatch<S>& b, S alpha,
                      bool polyak_now, bool actor_step) {
  LanePlan& plan = ws.plan;
  if (plan.size() == 0) build_lane_plan(plan);
  // lane 1 reads the actor first in the next update (sample_next), lane 0 writes it last
  plan.set_tail(kActor, st.actor.params().data(), sizeof(S) * static_cast<size_t>(st.actor.params().size()));
  UpdateShard<S>& sh = ws.shards[0];
  const S inv_batch = S(1) / static_cast<S>(p.batch_size);
  const AdamConfig q_cfg = adam_of(p, p.q_lr);
  const std::array<Mlp<S>*, 2> qf{&st.qf1, &st.qf2}, target{&st.qf1_target, &st.qf2_target};
  const std::array<AdamState<S>*, 2> adam{&st.qf1_adam, &st.qf2_adam};
  const ConstMatView<S> noise_next = b.noise_rng ? cview(ws.noise_next) : b.noise_next;
  const ConstMatView<S> noise_pi = b.noise_rng ? cview(ws.noise_pi) : b.noise_pi;
  // each critic's inputs on its own lane: critic 1 reads lane 0's copies, critic 2 the shard's
  const std::array<ConstMatView<S>, 2> x_sa{cview(ws.lane0_sa), cview(sh.critic_in)};
  const std::array<ConstMatView<S>, 2> x_next{cview(ws.lane0_next), cview(sh.critic_in_pi)};
  const std::array<ConstMatView<S>, 2> x_pi{cview(ws.critic_in_actor[0]), cview(ws.lane1_pi)};
  run_plan(plan, [&](int task) {
    switch (task) {
      case kFwd1:
        detail::stack_rows(ws.lane0_sa, b.obs, b.actions);
        detail::critic_td_forward(st.qf1, x_sa[0], sh, 0);
        break;
      case kNoise:  // drawn ahead at the end of the last update, unless the stream moved since
        if (b.noise_rng) take_noise(b, ws);
        break;
      case kNoiseAhead:  // the next update's noise, while lane 0 finishes
        if (b.noise_rng) noise_ahead(ws, b).draw_ahead(*b.noise_rng);
        break;
      case kSampleNext:
        sample_next(st, ws, b, noise_next, 0);
        break;
      case kFwd2:  // after target q2: lane 0 waits for the sample, not for this
        detail::critic_td_forward(st.qf2, x_sa[1], sh, 1);
        break;
      case kSamplePi:
        if (actor_step) sample_pi(st, ws, b, noise_pi, 0);
        break;
      case kTarget1:
        detail::stack_rows(ws.lane0_next, b.next_obs, ws.heads[0].action);
        mlp_forward(*target[0], x_next[0], ws.target_out[0]);
        break;
      case kTarget2:
        mlp_forward(*target[1], x_next[1], ws.target_out[1]);
        break;
      case kTdTarget:
        td_target(ws, b, 0, ws.target_out[0].output(), ws.target_out[1].output(), static_cast<S>(p.gamma), alpha);
        break;
      case kCritic1:
      case kCritic2: {
        const int i = task == kCritic1 ? 0 : 1;
        detail::critic_td_backward(*qf[i], x_sa[i], sh, i, inv_batch);
        const AdamStep<S> k = adam_begin(q_cfg, *adam[i]);
        detail::critic_adam(k, *qf[i], polyak_now ? target[i] : nullptr, static_cast<S>(p.tau), *adam[i],
                            ws.grad_qf[i], ws.shards, i, 0, qf[i]->params().size());
        if (actor_step) {
          if (i == 1) detail::stack_rows(ws.lane1_pi, b.obs, ws.heads_pi[0].action);
          mlp_forward(*qf[i], x_pi[i], sh.critic[i]);
        }
        break;
      }
      case kLoss:
        if (actor_step) actor_loss(ws, 0, alpha, inv_batch);
        break;
      case kGrad1:
      case kGrad2: {
        const int i = task == kGrad1 ? 0 : 1;
        if (actor_step) critic_action_grad(p, *qf[i], x_pi[i], sh, i);
        break;
      }
      case kActor:
        if (actor_step) lane_actor_step(p, st, ws, b, inv_batch);
        break;
      default:
        break;
    }
  });
}

// Any number of shards: units of work are a network on a shard. The twin critics of a shard are
// separate units wherever both run on the same input (target, critic step, actor step), so that
// many shards balance over many cores.
template <class S>
void sac_update_shards(const SacParams& p, SacState<S>& st, SacWorkspace<S>& ws, const SacBatch<S>& b, S alpha,
                       bool polyak_now, bool actor_step) {
  const int n_shards = static_cast<int>(ws.shards.size());
  const S inv_batch = S(1) / static_cast<S>(p.batch_size);
  if (b.noise_rng) take_noise(b, ws);
  const ConstMatView<S> noise_next = b.noise_rng ? cview(ws.noise_next) : b.noise_next;
  const ConstMatView<S> noise_pi = b.noise_rng ? cview(ws.noise_pi) : b.noise_pi;
  // the actor's samples: a' for the target and, on actor updates, a for the actor step (two units
  // per shard)
  parallel_units((actor_step ? 2 : 1) * n_shards, [&](int unit) {
    const int s = actor_step ? unit / 2 : unit;
    if (actor_step && unit % 2 == 1)
      sample_pi(st, ws, b, noise_pi, s);
    else
      sample_next(st, ws, b, noise_next, s);
  });
  detail::twin_forward_pi(st.qf1_target, st.qf2_target, ws.shards);
  for (int s = 0; s < n_shards; ++s) {
    const UpdateShard<S>& sh = ws.shards[static_cast<size_t>(s)];
    td_target(ws, b, s, sh.critic[0].output(), sh.critic[1].output(), static_cast<S>(p.gamma), alpha);
  }
  // twin-critic TD step (the target critics' Polyak step is fused into its Adam pass; the actor
  // step does not read them)
  detail::critic_step(adam_of(p, p.q_lr), {&st.qf1, &st.qf2},
                      polyak_now ? std::array<Mlp<S>*, 2>{&st.qf1_target, &st.qf2_target} : std::array<Mlp<S>*, 2>{},
                      static_cast<S>(p.tau), {&st.qf1_adam, &st.qf2_adam}, {&ws.grad_qf[0], &ws.grad_qf[1]}, ws.shards,
                      inv_batch);
  if (!actor_step) return;
  // actor and temperature, with the updated critics at [s; a ~ pi(.|s)]
  const auto critic_of = [&](int unit) -> const Mlp<S>& { return unit % 2 == 0 ? st.qf1 : st.qf2; };
  parallel_units(2 * n_shards, [&](int unit) {
    mlp_forward(critic_of(unit), cview(ws.critic_in_actor[static_cast<size_t>(unit / 2)]),
                ws.shards[static_cast<size_t>(unit / 2)].critic[unit % 2]);
  });
  for (int s = 0; s < n_shards; ++s) actor_loss(ws, s, alpha, inv_batch);
  parallel_units(2 * n_shards, [&](int unit) {
    critic_action_grad(p, critic_of(unit), cview(ws.critic_in_actor[static_cast<size_t>(unit / 2)]),
                       ws.shards[static_cast<size_t>(unit / 2)], unit % 2);
  });
  parallel_units(n_shards, [&](int s) { actor_backward(st, ws, b, s, target_entropy_of<S>(p), inv_batch); });
  detail::reduce_adam(adam_of(p, p.policy_lr), st.actor_adam, st.actor.params(), ws.grad_actor, ws.shards,
                      actor_grad);
}

}  // namespace

template <class S>
void sac_update(const SacParams& p, SacState<S>& st, SacWorkspace<S>& ws, const SacBatch<S>& b, SacMetrics& m) {
  const S alpha = std::exp(st.log_alpha);
  m.alpha = static_cast<double>(alpha);
  m.actor_updated = st.n_updates % p.policy_frequency == 0;
  const bool polyak_now = st.n_updates % p.target_network_frequency == 0;
  // one shard: the two-lane dataflow (the form depends on the configuration, never on threads)
  if (ws.shards.size() == 1) {
    sac_update_lanes(p, st, ws, b, alpha, polyak_now, m.actor_updated);
  } else {
    sac_update_shards(p, st, ws, b, alpha, polyak_now, m.actor_updated);
    if (b.noise_rng) noise_ahead(ws, b).start(*b.noise_rng);  // the next update's noise, while the caller goes on
  }

  m.qf1_loss = m.qf2_loss = m.qf1_values = m.qf2_values = 0;
  for (const auto& sh : ws.shards) {
    m.qf1_loss += sh.qf_loss[0];
    m.qf2_loss += sh.qf_loss[1];
    m.qf1_values += sh.qf_value[0];
    m.qf2_values += sh.qf_value[1];
  }
  m.qf_loss = 0.5 * (m.qf1_loss + m.qf2_loss);
  if (m.actor_updated) {
    m.actor_loss = m.log_pi = m.alpha_loss = m.actor_extra = 0;
    for (const auto& sh : ws.shards) {
      m.actor_loss += sh.actor_loss;
      m.log_pi += sh.log_prob_sum;
      m.actor_extra += sh.extra_loss;
      m.alpha_loss += sh.temperature_loss;
    }
    m.log_pi /= p.batch_size;
    // temperature: dJ/d log alpha = J
    if (p.autotune) {
      ws.grad_log_alpha = static_cast<S>(m.alpha_loss);
      const AdamStep<S> k = adam_begin(adam_of(p, p.q_lr), st.alpha_adam);
      adam_update(k, &st.log_alpha, &ws.grad_log_alpha, st.alpha_adam.m.data(), st.alpha_adam.v.data(), 0, 1);
    }
  }
  st.n_updates += 1;
}

double sac_update_flops(const SacParams& p, bool actor_step) {
  const MlpSpec actor = sac_actor_spec(p), critic = sac_critic_spec(p);
  const int bs = p.batch_size;
  // target: actor and two target critics forward
  double f = mlp_forward_flops(actor, bs) + 2 * mlp_forward_flops(critic, bs);
  // critic step: two critics forward and backward (parameters)
  f += 2 * (mlp_forward_flops(critic, bs) + mlp_backward_flops(critic, bs, true, false));
  // actor step: actor forward, critics forward and backward to the input, actor backward
  if (actor_step)
    f += mlp_forward_flops(actor, bs) + 2 * (mlp_forward_flops(critic, bs) + mlp_backward_flops(critic, bs, false, true)) +
       mlp_backward_flops(actor, bs, true, false);
  return f;
}

template struct SacState<float>;
template struct SacState<double>;
template struct SacWorkspace<float>;
template struct SacWorkspace<double>;
template SacState<float> sac_init(const SacParams&, std::uint64_t);
template SacState<double> sac_init(const SacParams&, std::uint64_t);
template void sac_update(const SacParams&, SacState<float>&, SacWorkspace<float>&, const SacBatch<float>&, SacMetrics&);
template void sac_update(const SacParams&, SacState<double>&, SacWorkspace<double>&, const SacBatch<double>&,
                         SacMetrics&);

}  // namespace curio::nn
