#pragma once
// Checks shared by every task's tests (keep the task alive while using task->model():
// make_task(id)->model() dangles once the temporary task is gone): state completeness, time-limit truncation, a replica
// mjData stepped by hand (the test's own mj_step calls) to compare rewards and observations with, and the
// comparisons of a v5 task with its v4 task (model, reset, physics).
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <initializer_list>
#include <string>
#include <utility>
#include <vector>

#include "engine/env_pool.hpp"
#include "envs/registry.hpp"

namespace curio::test {

// actions drawn uniformly inside the bounds (n_steps x act_dim)
inline std::vector<float> random_actions(const TaskInfo& ti, int n_steps, std::uint64_t seed, double widen = 1.0) {
  Rng rng(seed, StreamPurpose::kEnvSample, 7);
  std::vector<float> a(static_cast<size_t>(n_steps) * ti.act_dim);
  for (size_t k = 0; k < a.size(); ++k) {
    const int j = static_cast<int>(k % ti.act_dim);
    a[k] = static_cast<float>(rng.uniform(widen * ti.act_low[j], widen * ti.act_high[j]));
  }
  return a;
}

inline std::span<const float> row(const std::vector<float>& a, int t, int act_dim) {
  return {a.data() + static_cast<size_t>(t) * act_dim, static_cast<size_t>(act_dim)};
}

inline double sumsq(std::span<const float> a) {
  double s = 0;
  for (float v : a) s += static_cast<double>(v) * v;
  return s;
}

// each named body's mass (docs/tasks.md's figures, to relative precision eps); returns their sum
inline double check_masses(const mjModel* m, std::initializer_list<std::pair<const char*, double>> bodies, double eps) {
  double total = 0;
  for (const auto& [name, mass] : bodies) {
    CAPTURE(name);
    const int id = mj_name2id(m, mjOBJ_BODY, name);
    REQUIRE(id > 0);
    CHECK(m->body_mass[id] == doctest::Approx(mass).epsilon(eps));
    total += m->body_mass[id];
  }
  return total;
}

// save a slot's state record, step, restore, step again: identical outputs and records
inline void check_state_completeness(const std::string& id, const std::vector<std::string>& overrides = {}) {
  CAPTURE(id);
  auto task = make_task(id, overrides);
  const TaskInfo& ti = task->info();
  EnvPool pool(task, {.n_env = 1, .n_threads = 1, .seed = 3});
  pool.reset();
  const auto acts = random_actions(ti, 60, 2);
  for (int t = 0; t < 20; ++t) pool.step(row(acts, t, ti.act_dim));
  const SlotRecord saved = pool.save_slot(0);
  std::vector<float> obs1, rew1;
  std::vector<int> done1;
  for (int t = 20; t < 60; ++t) {
    const Batch& b = pool.step(row(acts, t, ti.act_dim));
    obs1.insert(obs1.end(), b.obs.begin(), b.obs.end());
    rew1.push_back(b.reward[0]);
    done1.push_back(b.terminated[0] + 2 * b.truncated[0]);
  }
  const SlotRecord end1 = pool.save_slot(0);
  pool.load_slot(0, saved);
  CHECK(pool.save_slot(0) == saved);
  std::vector<float> obs2, rew2;
  std::vector<int> done2;
  for (int t = 20; t < 60; ++t) {
    const Batch& b = pool.step(row(acts, t, ti.act_dim));
    obs2.insert(obs2.end(), b.obs.begin(), b.obs.end());
    rew2.push_back(b.reward[0]);
    done2.push_back(b.terminated[0] + 2 * b.truncated[0]);
  }
  CHECK(obs1 == obs2);
  CHECK(rew1 == rew2);
  CHECK(done1 == done2);
  CHECK(pool.save_slot(0) == end1);
}

// the same seed and actions give the same batches (observations, rewards, flags, final
// observations) on 1 and 2 threads
inline void check_threads_independent(const std::string& id, const std::vector<std::string>& overrides, int n_env,
                                      int n_steps) {
  CAPTURE(id);
  auto task = make_task(id, overrides);
  const TaskInfo& ti = task->info();
  EnvPool p1(task, {.n_env = n_env, .n_threads = 1, .seed = 2}), p2(task, {.n_env = n_env, .n_threads = 2, .seed = 2});
  p1.reset();
  p2.reset();
  const auto acts = random_actions(ti, n_env * n_steps, 3);
  const size_t width = static_cast<size_t>(n_env) * ti.act_dim;
  for (int t = 0; t < n_steps; ++t) {
    const std::span<const float> a{acts.data() + static_cast<size_t>(t) * width, width};
    const Batch& b1 = p1.step(a);
    const Batch& b2 = p2.step(a);
    CHECK(b1.obs == b2.obs);
    CHECK(b1.reward == b2.reward);
    CHECK(b1.terminated == b2.terminated);
    CHECK(b1.truncated == b2.truncated);
    CHECK(b1.final_obs == b2.final_obs);
  }
}

// with a never-terminating policy region, an episode runs exactly to the time limit
inline void check_time_limit(const std::string& id, int limit, const std::vector<std::string>& overrides = {}) {
  CAPTURE(id);
  auto task = make_task(id, overrides);
  const TaskInfo& ti = task->info();
  CHECK(ti.max_episode_steps == limit);
  EnvPool pool(task, {.n_env = 1, .n_threads = 1, .seed = 1});
  pool.reset();
  std::vector<float> zero(static_cast<size_t>(ti.act_dim), 0.f);
  for (int t = 1; t <= limit; ++t) {
    const Batch& b = pool.step(zero);
    if (t < limit) {
      REQUIRE_FALSE(b.done(0));
    } else {
      CHECK(b.truncated[0] == 1);
      CHECK(b.terminated[0] == 0);
      CHECK(b.episode_length[0] == limit);
    }
  }
}

// reset_noise_scale = 0: every env starts exactly at qpos0 with zero velocity
inline void check_deterministic_centre(const std::string& id) {
  CAPTURE(id);
  auto task = make_task(id, {"reset_noise_scale=0"});
  const mjModel* m = task->model();
  EnvPool pool(task, {.n_env = 2, .n_threads = 1, .seed = 1});
  pool.reset();
  for (int e = 0; e < 2; ++e) {
    const SlotRecord r = pool.save_slot(e);
    for (int i = 0; i < m->nq; ++i) CHECK(r.mj_state[1 + i] == m->qpos0[i]);
    for (int i = 0; i < m->nv; ++i) CHECK(r.mj_state[1 + m->nq + i] == 0.0);
  }
}

// a replica of one env's simulation, stepped by the test itself from the same initial state
struct Replica {
  const mjModel* m;
  MjDataPtr d;
  int frame_skip;
  explicit Replica(const Task& task) : m(task.model()), d(mj_makeData(task.model())), frame_skip(task.info().frame_skip) {}
  // copy the pool slot's state record (taken right after a reset) and recompute derived quantities
  void load(const SlotRecord& r) {
    mj_state_load(m, d.get(), r.mj_state);
    mj_forward(m, d.get());
    mj_state_load(m, d.get(), r.mj_state);  // mj_forward overwrote qacc_warmstart
  }
  void step(std::span<const float> a, bool rne_post) {
    for (int j = 0; j < m->nu; ++j) {
      const double lo = m->actuator_ctrlrange[2 * j], hi = m->actuator_ctrlrange[2 * j + 1];
      d->ctrl[j] = std::min(hi, std::max(lo, static_cast<double>(a[j])));
    }
    for (int k = 0; k < frame_skip; ++k) mj_step(m, d.get());
    if (rne_post) mj_rnePostConstraint(m, d.get());
  }
};

// A one-env pool and a Replica of it stepped side by side on the same actions (random_actions of
// `steps` rows from `action_seed`, widened by `widen`): each task's hand computation of reward,
// termination and observation checks every step against the pool's batch.
struct SideBySide {
  std::shared_ptr<const Task> task;
  const TaskInfo& ti;
  EnvPool pool;
  Replica rep;
  MjDataPtr prev;  // the replica's state before the step being checked
  explicit SideBySide(const std::string& id, const std::vector<std::string>& overrides = {}, std::uint64_t seed = 9)
      : task(make_task(id, overrides)),
        ti(task->info()),
        pool(task, {.n_env = 1, .n_threads = 1, .seed = seed}),
        rep(*task),
        prev(mj_makeData(task->model())) {
    pool.reset();
    rep.load(pool.save_slot(0));
  }
  // fn(t, a, batch, d, prev) after the replica (rne_post: mj_rnePostConstraint after its step) and
  // the pool stepped t, d the replica's data after the step; it returns false to stop. Returns
  // the steps taken.
  template <class F>
  int run(int steps, std::uint64_t action_seed, double widen, bool rne_post, F&& fn) {
    const auto acts = random_actions(ti, steps, action_seed, widen);
    for (int t = 0; t < steps; ++t) {
      const auto a = row(acts, t, ti.act_dim);
      mj_copyData(prev.get(), rep.m, rep.d.get());
      rep.step(a, rne_post);
      const Batch& b = pool.step(a);
      CAPTURE(t);
      if (!fn(t, a, b, static_cast<const mjData*>(rep.d.get()), static_cast<const mjData*>(prev.get()))) return t + 1;
    }
    return steps;
  }
};

// The forward-reward tasks that never terminate (HalfCheetah, Swimmer): on random actions beyond
// the bounds, reward = forward_weight (x after - x before) / dt - ctrl_weight |a|^2 (x = qpos[0],
// the cost on the raw action), never terminated, observation = qpos[qpos_from:] then qvel. `each`
// (optional) adds checks of a step on the replica's data.
inline void check_forward_reward(const std::string& id, const std::vector<std::string>& overrides, int steps,
                                 double forward_weight, double ctrl_weight, int qpos_from,
                                 const std::function<void(const mjData*)>& each = {}) {
  SideBySide s(id, overrides);
  const int nq = s.rep.m->nq, nv = s.rep.m->nv;
  s.run(steps, 4, 1.5, false, [&](int, auto a, const Batch& b, const mjData* d, const mjData* prev) {
    const double expected = forward_weight * ((d->qpos[0] - prev->qpos[0]) / s.ti.dt) - ctrl_weight * sumsq(a);
    CHECK(b.reward[0] == static_cast<float>(expected));
    CHECK(b.terminated[0] == 0);
    CHECK(b.truncated[0] == 0);
    for (int i = qpos_from; i < nq; ++i) CHECK(b.obs[i - qpos_from] == static_cast<float>(d->qpos[i]));
    for (int i = 0; i < nv; ++i) CHECK(b.obs[nq - qpos_from + i] == static_cast<float>(d->qvel[i]));
    if (each) each(d);
    return true;
  });
}

// Hopper's and Walker2d's reward, termination and observation against the hand computation on
// random actions beyond the bounds (the cost reads the raw action, the physics the clamped one):
// reward = (x after - x before) / dt + bonus - 1e-3 |a|^2, x = qpos[0]; terminated when unhealthy
// unless terminate_when_unhealthy = 0; the bonus 1 is paid while healthy, and by v4 also on the
// terminal step (v4's quirk: healthy or terminate_when_unhealthy). The episode must end by a fall
// within 1000 steps when it can terminate, and must see unhealthy steps when it cannot.
template <class Healthy, class CheckObs>
void check_healthy_locomotion(const std::string& id, const std::vector<std::string>& overrides, Healthy healthy_of,
                              CheckObs check_obs) {
  SideBySide s(id, overrides);
  const bool v4 = id.ends_with("-v4");
  const bool terminates = s.task->params().get("terminate_when_unhealthy") != 0;
  check_obs(s.pool.batch().obs_row(0), s.rep.d.get());
  int unhealthy = 0;
  const int steps = s.run(terminates ? 1000 : 400, 4, 1.5, false,
                          [&](int t, auto a, const Batch& b, const mjData* d, const mjData* prev) {
                            const bool healthy = healthy_of(d);
                            unhealthy += !healthy;
                            const double bonus = healthy || (v4 && terminates) ? 1.0 : 0.0;
                            const double expected = (d->qpos[0] - prev->qpos[0]) / s.ti.dt + bonus - 1e-3 * sumsq(a);
                            CHECK(b.reward[0] == static_cast<float>(expected));
                            CHECK(b.terminated[0] == (terminates && !healthy));
                            CHECK(b.truncated[0] == 0);
                            const bool ended = terminates && !healthy;
                            // on the fall the pre-reset observation is kept; the new episode starts at once
                            check_obs(ended ? b.final_obs_row(0) : b.obs_row(0), d);
                            if (ended) CHECK(b.episode_length[0] == t + 1);
                            return !ended;
                          });
  if (terminates) {
    // random flailing makes it fall well within an episode (not on its first step)
    CHECK(steps > 1);
    CHECK(steps < 1000);
  } else {
    CHECK(unhealthy > 0);
  }
}

// ---- v5 against v4 (docs/tasks.md §1.8) ----

// the two compiled models agree in every fact the tasks' tests check (sizes, options, masses and
// inertias, geometry, contact bits, joints, actuators, qpos0); `friction` = false leaves
// geom_friction out (Walker2d-v5 changes one foot's)
inline void check_same_model(const mjModel* a, const mjModel* b, bool friction = true) {
  CHECK(a->nq == b->nq);
  CHECK(a->nv == b->nv);
  CHECK(a->nu == b->nu);
  CHECK(a->nbody == b->nbody);
  CHECK(a->ngeom == b->ngeom);
  CHECK(a->njnt == b->njnt);
  CHECK(a->nsite == b->nsite);
  CHECK(a->ntendon == b->ntendon);
  CHECK(a->opt.timestep == b->opt.timestep);
  CHECK(a->opt.integrator == b->opt.integrator);
  CHECK(a->opt.solver == b->opt.solver);
  CHECK(a->opt.iterations == b->opt.iterations);
  CHECK(a->opt.density == b->opt.density);
  CHECK(a->opt.viscosity == b->opt.viscosity);
  for (int k = 0; k < 3; ++k) CHECK(a->opt.gravity[k] == b->opt.gravity[k]);
  const auto same = [](const auto* x, const auto* y, int n, const char* what) {
    CAPTURE(what);
    for (int i = 0; i < n; ++i) CHECK(x[i] == y[i]);
  };
  if (a->nbody != b->nbody || a->ngeom != b->ngeom || a->njnt != b->njnt || a->nu != b->nu || a->nq != b->nq) return;
  same(a->qpos0, b->qpos0, a->nq, "qpos0");
  same(a->body_mass, b->body_mass, a->nbody, "body_mass");
  same(a->body_inertia, b->body_inertia, 3 * a->nbody, "body_inertia");
  same(a->body_pos, b->body_pos, 3 * a->nbody, "body_pos");
  same(a->geom_type, b->geom_type, a->ngeom, "geom_type");
  same(a->geom_size, b->geom_size, 3 * a->ngeom, "geom_size");
  same(a->geom_pos, b->geom_pos, 3 * a->ngeom, "geom_pos");
  same(a->geom_contype, b->geom_contype, a->ngeom, "geom_contype");
  same(a->geom_conaffinity, b->geom_conaffinity, a->ngeom, "geom_conaffinity");
  same(a->geom_condim, b->geom_condim, a->ngeom, "geom_condim");
  if (friction) same(a->geom_friction, b->geom_friction, 3 * a->ngeom, "geom_friction");
  same(a->jnt_type, b->jnt_type, a->njnt, "jnt_type");
  same(a->jnt_range, b->jnt_range, 2 * a->njnt, "jnt_range");
  same(a->jnt_stiffness, b->jnt_stiffness, a->njnt, "jnt_stiffness");
  same(a->dof_damping, b->dof_damping, a->nv, "dof_damping");
  same(a->dof_armature, b->dof_armature, a->nv, "dof_armature");
  same(a->actuator_gear, b->actuator_gear, 6 * a->nu, "actuator_gear");
  same(a->actuator_ctrlrange, b->actuator_ctrlrange, 2 * a->nu, "actuator_ctrlrange");
  same(a->actuator_trnid, b->actuator_trnid, 2 * a->nu, "actuator_trnid");
}

// the v5 task resets as its v4 task does: for the same seed every env starts from the same qpos and
// qvel, and its reset stream has made the same draws
inline void check_same_reset(const std::string& v4, const std::string& v5,
                             const std::vector<std::string>& v4_overrides = {},
                             const std::vector<std::string>& v5_overrides = {}) {
  CAPTURE(v5);
  auto t4 = make_task(v4, v4_overrides), t5 = make_task(v5, v5_overrides);
  const mjModel* m = t4->model();
  EnvPool p4(t4, {.n_env = 16, .n_threads = 1, .seed = 8}), p5(t5, {.n_env = 16, .n_threads = 1, .seed = 8});
  p4.reset();
  p5.reset();
  for (int e = 0; e < 16; ++e) {
    const SlotRecord r4 = p4.save_slot(e), r5 = p5.save_slot(e);
    for (int i = 1; i < 1 + m->nq + m->nv; ++i) CHECK(r4.mj_state[i] == r5.mj_state[i]);
    CHECK(r4.rng == r5.rng);
  }
}

// the v5 task's physics equals the v4 task's: the same seed and actions (up to 1.2x the bounds)
// give, after every step, the same state record (time, qpos, qvel, warm start, ...), the same
// termination and truncation flags, hence the same auto-resets; `also(b4, b5, env)` adds per-step
// checks of the outputs (observations, rewards); returns the number of terminations seen
inline int check_same_physics(const std::string& v4, const std::string& v5, int n_steps,
                              const std::vector<std::string>& v4_overrides = {},
                              const std::vector<std::string>& v5_overrides = {},
                              const std::function<void(const Batch&, const Batch&, int)>& also = {}) {
  CAPTURE(v5);
  auto t4 = make_task(v4, v4_overrides), t5 = make_task(v5, v5_overrides);
  const TaskInfo& ti = t4->info();
  REQUIRE(t5->info().act_dim == ti.act_dim);
  REQUIRE(t5->info().dt == ti.dt);
  constexpr int n_env = 2;
  EnvPool p4(t4, {.n_env = n_env, .n_threads = 1, .seed = 17}), p5(t5, {.n_env = n_env, .n_threads = 1, .seed = 17});
  p4.reset();
  p5.reset();
  const auto acts = random_actions(ti, n_env * n_steps, 31, 1.2);
  const size_t width = static_cast<size_t>(n_env) * ti.act_dim;
  int terminations = 0;
  for (int t = 0; t < n_steps; ++t) {
    CAPTURE(t);
    const std::span<const float> a{acts.data() + t * width, width};
    const Batch& b4 = p4.step(a);
    const Batch& b5 = p5.step(a);
    for (int e = 0; e < n_env; ++e) {
      CAPTURE(e);
      REQUIRE(b4.unstable[e] == 0);
      CHECK(b4.terminated[e] == b5.terminated[e]);
      CHECK(b4.truncated[e] == b5.truncated[e]);
      terminations += b4.terminated[e];
      const SlotRecord r4 = p4.save_slot(e), r5 = p5.save_slot(e);
      CHECK(r4.mj_state == r5.mj_state);
      CHECK(r4.rng == r5.rng);
      CHECK(r4.episode_step == r5.episode_step);
      if (also) also(b4, b5, e);
    }
  }
  return terminations;
}


}  // namespace curio::test
