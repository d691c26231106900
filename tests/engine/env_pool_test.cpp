#include <doctest/doctest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "engine/env_pool.hpp"
#include "engine/error.hpp"
#include "envs/registry.hpp"

using namespace curio;

namespace {

// a deterministic action sequence (n_steps x n_env x act_dim), independent of the pool
std::vector<float> actions_for(const TaskInfo& ti, int n_env, int n_steps, std::uint64_t seed) {
  Rng rng(seed, StreamPurpose::kEnvSample, 99);
  std::vector<float> a(static_cast<size_t>(n_steps) * n_env * ti.act_dim);
  for (size_t k = 0; k < a.size(); ++k) {
    const int j = static_cast<int>(k % ti.act_dim);
    // a little beyond the bounds, so clamping is exercised
    a[k] = static_cast<float>(rng.uniform(1.2 * ti.act_low[j], 1.2 * ti.act_high[j]));
  }
  return a;
}

struct Trace {
  std::vector<float> obs, reward, final_obs;
  std::vector<std::uint8_t> flags;
  bool operator==(const Trace&) const = default;
};

Trace run(const std::shared_ptr<const Task>& task, int n_env, int threads, std::uint64_t seed, int n_steps) {
  EnvPool pool(task, {.n_env = n_env, .n_threads = threads, .seed = seed});
  const TaskInfo& ti = task->info();
  const auto acts = actions_for(ti, n_env, n_steps, 5);
  Trace t;
  const Batch& b0 = pool.reset();
  t.obs.insert(t.obs.end(), b0.obs.begin(), b0.obs.end());
  for (int s = 0; s < n_steps; ++s) {
    const Batch& b = pool.step({acts.data() + static_cast<size_t>(s) * n_env * ti.act_dim, static_cast<size_t>(n_env) * ti.act_dim});
    t.obs.insert(t.obs.end(), b.obs.begin(), b.obs.end());
    t.reward.insert(t.reward.end(), b.reward.begin(), b.reward.end());
    for (int i = 0; i < n_env; ++i) {
      t.flags.push_back(static_cast<std::uint8_t>(b.terminated[i] | (b.truncated[i] << 1) | (b.unstable[i] << 2)));
      if (b.done(i)) {
        const auto f = b.final_obs_row(i);
        t.final_obs.insert(t.final_obs.end(), f.begin(), f.end());
      }
    }
  }
  return t;
}

}  // namespace

TEST_CASE("same seed gives bit-identical batches for 1, 2 and 7 threads") {
  for (const char* id : {"HalfCheetah-v4", "Pendulum-v1", "MountainCarContinuous-v0"}) {
    CAPTURE(id);
    auto task = make_task(id, {"max_episode_steps=37"});
    const Trace t1 = run(task, 13, 1, 11, 120);
    const Trace t2 = run(task, 13, 2, 11, 120);
    const Trace t7 = run(task, 13, 7, 11, 120);
    CHECK(t1 == t2);
    CHECK(t1 == t7);
    CHECK(!t1.final_obs.empty());  // episodes did end and restart inside the run
    const Trace other = run(task, 13, 2, 12, 120);
    CHECK_FALSE(other.obs == t1.obs);  // a different seed gives different episodes
  }
}

TEST_CASE("time limit truncates with the true final observation and resets in the same step") {
  auto task = make_task("HalfCheetah-v4", {"max_episode_steps=5"});
  const TaskInfo& ti = task->info();
  EnvPool pool(task, {.n_env = 3, .n_threads = 2, .seed = 4});
  // a reference env stepped alone, to know the observation before the reset
  EnvPool ref(task, {.n_env = 3, .n_threads = 1, .seed = 4});
  pool.reset();
  ref.reset();
  const auto acts = actions_for(ti, 3, 5, 1);
  double returns[3] = {0, 0, 0};
  for (int s = 0; s < 5; ++s) {
    const std::span<const float> a{acts.data() + static_cast<size_t>(s) * 3 * ti.act_dim, static_cast<size_t>(3) * ti.act_dim};
    const Batch& b = pool.step(a);
    for (int i = 0; i < 3; ++i) returns[i] += b.reward[i];
    if (s < 4) {
      for (int i = 0; i < 3; ++i) CHECK_FALSE(b.done(i));
      ref.step(a);
    } else {
      // compare with the reference's 5th step taken without its time limit
      auto long_task = make_task("HalfCheetah-v4", {"max_episode_steps=1000"});
      for (int i = 0; i < 3; ++i) {
        CHECK(b.truncated[i] == 1);
        CHECK(b.terminated[i] == 0);  // a time limit never terminates
        CHECK(b.episode_length[i] == 5);
        CHECK(b.episode_return[i] == doctest::Approx(returns[i]).epsilon(1e-6));
        CHECK(b.episode_id[i] == 0);
      }
      // the final observation equals the one a limit-free env reaches with the same actions
      EnvPool free_pool(long_task, {.n_env = 3, .n_threads = 1, .seed = 4});
      free_pool.reset();
      for (int k = 0; k < 5; ++k)
        free_pool.step({acts.data() + static_cast<size_t>(k) * 3 * ti.act_dim, static_cast<size_t>(3) * ti.act_dim});
      CHECK(std::vector<float>(b.final_obs.begin(), b.final_obs.end()) == free_pool.batch().obs);
      // the returned row is the first observation of a new episode: it differs from the final one
      CHECK(b.obs != b.final_obs);
      const Batch& next = pool.step(a);
      for (int i = 0; i < 3; ++i) CHECK(next.episode_id[i] == 1);
    }
  }
}

TEST_CASE("an unstable simulation is truncated, flagged, counted and reset") {
  auto task = make_task("HalfCheetah-v4");
  const TaskInfo& ti = task->info();
  EnvPool pool(task, {.n_env = 2, .n_threads = 1, .seed = 0});
  pool.reset();
  // blow env 1 up: an absurd velocity makes MuJoCo flag bad qacc/qvel
  SlotRecord r = pool.save_slot(1);
  const int qvel_offset = 1 + task->model()->nq;
  for (int k = 0; k < task->model()->nv; ++k) r.mj_state[qvel_offset + k] = 1e30;
  pool.load_slot(1, r);
  std::vector<float> a(2 * ti.act_dim, 0.f);
  const Batch& b = pool.step(a);
  CHECK(b.unstable[1] == 1);
  CHECK(b.truncated[1] == 1);
  CHECK(b.terminated[1] == 0);
  CHECK(b.unstable[0] == 0);
  CHECK(pool.unstable_count() == 1);
  for (float v : b.obs) CHECK(std::isfinite(v));
  for (float v : b.final_obs_row(1)) CHECK(std::isfinite(v));
  // the env keeps running normally afterwards
  const Batch& b2 = pool.step(a);
  CHECK(b2.unstable[1] == 0);
  CHECK(pool.unstable_count() == 1);
}

TEST_CASE("NaN actions are not passed to the simulation") {
  auto task = make_task("HalfCheetah-v4");
  EnvPool pool(task, {.n_env = 1, .n_threads = 1, .seed = 0});
  pool.reset();
  std::vector<float> a(6, std::numeric_limits<float>::quiet_NaN());
  const Batch& b = pool.step(a);
  for (float v : b.obs) CHECK(std::isfinite(v));
}

TEST_CASE("bad arguments are rejected with a message") {
  auto task = make_task("Pendulum-v1");
  CHECK_THROWS_AS(EnvPool(task, {.n_env = 0, .n_threads = 1, .seed = 0}), Error);
  EnvPool pool(task, {.n_env = 2, .n_threads = 1, .seed = 0});
  pool.reset();
  std::vector<float> a(3);
  CHECK_THROWS_WITH_AS(pool.step(a), doctest::Contains("expected n_env x act_dim = 2 x 1"), Error);
}

TEST_CASE("MuJoCo errors are reported, not fatal") {
  install_mujoco_handlers();
  mju_error("something broke");
  CHECK(take_mujoco_error() == "something broke");
  CHECK(take_mujoco_error().empty());
  CHECK_THROWS_WITH_AS(SharedModel::from_xml("broken", "<mujoco><worldbody><geom type='nonsense'/></worldbody></mujoco>"),
                       doctest::Contains("model broken: MuJoCo could not compile it"), Error);
}

TEST_CASE("mj_reset_state continues exactly like mj_resetData, for every MuJoCo task") {
  for (const auto& e : task_registry()) {
    auto task = e.make(e.defaults());
    const mjModel* m = task->model();
    if (!m) continue;
    CAPTURE(std::string(e.id));
    MjDataPtr a(mj_makeData(m)), b(mj_makeData(m));
    // dirty both with some stepping under random controls
    Rng rng(1, StreamPurpose::kEnvSample, 0);
    for (int t = 0; t < 30; ++t) {
      for (int j = 0; j < m->nu; ++j) a->ctrl[j] = b->ctrl[j] = rng.uniform(-1, 1);
      mj_step(m, a.get());
      mj_step(m, b.get());
    }
    mj_resetData(m, a.get());
    mj_reset_state(m, b.get());
    mj_forward(m, a.get());
    mj_forward(m, b.get());
    for (int t = 0; t < 50; ++t) {
      for (int j = 0; j < m->nu; ++j) a->ctrl[j] = b->ctrl[j] = rng.uniform(-1, 1);
      mj_step(m, a.get());
      mj_step(m, b.get());
    }
    std::vector<double> sa(static_cast<size_t>(mj_state_size(m))), sb(sa.size());
    mj_state_save(m, a.get(), sa);
    mj_state_save(m, b.get(), sb);
    CHECK(sa == sb);
    for (int i = 0; i < 3 * m->nbody; ++i) CHECK(a->xpos[i] == b->xpos[i]);
  }
}
