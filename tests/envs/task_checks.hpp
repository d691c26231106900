#pragma once
// Checks shared by every task's tests (keep the task alive while using task->model():
// make_task(id)->model() dangles once the temporary task is gone): state completeness, time-limit truncation, and a replica
// mjData stepped by hand (the test's own mj_step calls) to compare rewards and observations with.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <string>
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

inline double sumsq(std::span<const float> a) {
  double s = 0;
  for (float v : a) s += static_cast<double>(v) * v;
  return s;
}

}  // namespace curio::test
