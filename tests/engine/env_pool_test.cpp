#include <doctest/doctest.h>

#include <cmath>
#include <filesystem>
#include <limits>
#include <functional>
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

namespace {

// env i's k-th action, whatever order the envs are stepped in
void action_of(const TaskInfo& ti, int env, int k, float* out) {
  Rng rng(1000 + static_cast<std::uint64_t>(env), StreamPurpose::kEnvSample, static_cast<std::uint64_t>(k));
  for (int j = 0; j < ti.act_dim; ++j) out[j] = static_cast<float>(rng.uniform(1.2 * ti.act_low[j], 1.2 * ti.act_high[j]));
}

// per env: its reset observation, then per step obs, reward, flags and final obs, as floats
using PerEnv = std::vector<std::vector<float>>;

void record(PerEnv& t, const Batch& b, int row, int env, bool step) {
  std::vector<float>& v = t[static_cast<size_t>(env)];
  const auto o = b.obs_row(row);
  v.insert(v.end(), o.begin(), o.end());
  if (!step) return;
  v.push_back(b.reward[row]);
  v.push_back(static_cast<float>(b.terminated[row] | (b.truncated[row] << 1) | (b.unstable[row] << 2)));
  v.push_back(static_cast<float>(b.episode_id[row]));
  if (b.done(row)) {
    const auto f = b.final_obs_row(row);
    v.insert(v.end(), f.begin(), f.end());
    v.push_back(b.episode_return[row]);
    v.push_back(static_cast<float>(b.episode_length[row]));
  }
}

PerEnv sync_trace(const std::shared_ptr<const Task>& task, int n_env, int steps) {
  const TaskInfo& ti = task->info();
  EnvPool pool(task, {.n_env = n_env, .n_threads = 1, .seed = 4});
  PerEnv t(static_cast<size_t>(n_env));
  const Batch& b0 = pool.reset();
  for (int i = 0; i < n_env; ++i) record(t, b0, i, i, false);
  std::vector<float> a(static_cast<size_t>(n_env) * ti.act_dim);
  for (int k = 0; k < steps; ++k) {
    for (int i = 0; i < n_env; ++i) action_of(ti, i, k, a.data() + static_cast<size_t>(i) * ti.act_dim);
    const Batch& b = pool.step(a);
    for (int i = 0; i < n_env; ++i) record(t, b, i, i, true);
  }
  return t;
}

// active(env): the envs that are sent again after each recv (the others stay idle once returned);
// one_by_one: one send() per env instead of one for the whole batch
PerEnv async_trace(const std::shared_ptr<const Task>& task, int n_env, int batch, int threads, int steps,
                   const std::function<bool(int)>& active = {}, bool one_by_one = false) {
  const TaskInfo& ti = task->info();
  EnvPool pool(task, {.n_env = n_env, .n_threads = threads, .seed = 4, .batch_size = batch});
  REQUIRE(pool.asynchronous());
  PerEnv t(static_cast<size_t>(n_env));
  std::vector<int> sent(static_cast<size_t>(n_env), 0);
  std::vector<float> a(static_cast<size_t>(batch) * ti.act_dim);
  std::vector<std::int32_t> ids(static_cast<size_t>(batch));
  pool.async_reset();
  const auto is_active = [&](int env) { return !active || active(env); };
  for (;;) {
    const Batch& b = pool.recv();
    REQUIRE(b.n_env == batch);
    int k = 0;
    for (int r = 0; r < batch; ++r) {
      const int env = b.env_id[r];
      // the k-th result of env is the outcome of its (k-1)-th action; results past `steps` are ignored
      if (sent[env] <= steps) record(t, b, r, env, sent[env] > 0);
      if (!is_active(env)) {
        sent[env] = steps + 1;
        continue;
      }
      ids[k] = env;
      action_of(ti, env, sent[env], a.data() + static_cast<size_t>(k) * ti.act_dim);
      ++sent[env];
      ++k;
    }
    bool all = true;
    for (int i = 0; i < n_env; ++i) all = all && sent[i] > steps;
    if (all) break;
    if (one_by_one) {
      for (int j = 0; j < k; ++j)
        pool.send({a.data() + static_cast<size_t>(j) * ti.act_dim, static_cast<size_t>(ti.act_dim)}, {&ids[j], 1});
    } else {
      pool.send({a.data(), static_cast<size_t>(k) * ti.act_dim}, {ids.data(), static_cast<size_t>(k)});
    }
  }
  return t;
}

}  // namespace

TEST_CASE("asynchronous pool: each env's trajectory equals the synchronous pool's, for 1, 2 and 3 threads") {
  for (const char* id : {"Hopper-v4", "Pendulum-v1"}) {
    CAPTURE(id);
    auto task = make_task(id, {"max_episode_steps=23"});
    const int n_env = 7, steps = 60;
    const PerEnv ref = sync_trace(task, n_env, steps);
    for (int threads : {1, 2, 3})
      for (int batch : {1, 3, 6}) {
        CAPTURE(threads);
        CAPTURE(batch);
        const PerEnv got = async_trace(task, n_env, batch, threads, steps);
        for (int i = 0; i < n_env; ++i) CHECK(got[i] == ref[i]);
      }
  }
}

TEST_CASE("asynchronous pool: envs whose home worker is busy are stolen by the idle one, same trajectories") {
  // 6 envs on 2 stepping threads (one worker, and the caller in recv()), batch 2; only envs 0-2
  // are sent again, so after the reset's ready envs are drained every env in flight has the
  // worker as its home (env * 2 / 6 = 0): the caller steps only what it steals
  auto task = make_task("Hopper-v4", {"max_episode_steps=17"});
  const int n_env = 6, steps = 50;
  const PerEnv ref = sync_trace(task, n_env, steps);
  for (bool one_by_one : {false, true}) {
    CAPTURE(one_by_one);
    const PerEnv got = async_trace(task, n_env, 2, 2, steps, [](int env) { return env < 3; }, one_by_one);
    for (int i = 0; i < 3; ++i) CHECK(got[i] == ref[i]);
    for (int i = 3; i < n_env; ++i) CHECK(got[i] == std::vector<float>(ref[i].begin(), ref[i].begin() + task->info().obs_dim));
  }
}

TEST_CASE("asynchronous pool: more workers than cores, every batch size, one send per env; destroyed with envs in flight") {
  auto task = make_task("Pendulum-v1", {"max_episode_steps=11"});
  const int n_env = 8, steps = 40;
  const PerEnv ref = sync_trace(task, n_env, steps);
  for (int batch = 1; batch < n_env; ++batch)
    for (bool one_by_one : {false, true}) {
      CAPTURE(batch);
      CAPTURE(one_by_one);
      const PerEnv got = async_trace(task, n_env, batch, 4, steps, {}, one_by_one);
      for (int i = 0; i < n_env; ++i) CHECK(got[i] == ref[i]);
    }
  // the destructor stops the workers with envs pending and ready (and returns: the test ends)
  for (int round = 0; round < 20; ++round) {
    EnvPool pool(task, {.n_env = n_env, .n_threads = 4, .seed = 2, .batch_size = 3});
    pool.async_reset();
    const Batch& b = pool.recv();
    const std::vector<std::int32_t> ids(b.env_id.begin(), b.env_id.end());
    pool.send(std::vector<float>(3, 0.25f), ids);
    CHECK(pool.asynchronous());
  }
}

TEST_CASE("asynchronous pool on one thread: recv() steps the envs itself, in the order they were sent") {
  // n_threads counts the caller: one thread means no worker, so nothing steps an env unless
  // recv() does (a recv that only waited would never return), and which envs it returns is then
  // a function of the sends alone
  auto task = make_task("Hopper-v4", {"max_episode_steps=9"});
  const int n_env = 5, batch = 2;
  const auto threads_now = [] {
    int n = 0;
    for ([[maybe_unused]] const auto& e : std::filesystem::directory_iterator("/proc/self/task")) ++n;
    return n;
  };
  const int before = threads_now();
  EnvPool pool(task, {.n_env = n_env, .n_threads = 1, .seed = 3, .batch_size = batch});
  CHECK(threads_now() == before);  // no worker thread
  pool.async_reset();
  const auto ids_of = [](const Batch& b) { return std::vector<std::int32_t>(b.env_id.begin(), b.env_id.end()); };
  CHECK(ids_of(pool.recv()) == std::vector<std::int32_t>{0, 1});
  CHECK(ids_of(pool.recv()) == std::vector<std::int32_t>{2, 3});
  const std::vector<float> a(static_cast<size_t>(2 * task->info().act_dim), 0.1f);
  pool.send(a, std::vector<std::int32_t>{3, 1});
  pool.send(a, std::vector<std::int32_t>{0, 2});
  // env 4 was ready since the reset; then the sent ones, oldest send first
  CHECK(ids_of(pool.recv()) == std::vector<std::int32_t>{4, 3});
  for (double l : pool.recv_latency()) CHECK(l >= 0.0);
  CHECK(ids_of(pool.recv()) == std::vector<std::int32_t>{1, 0});
  CHECK(pool.recv_latency()[0] > 0.0);  // stepped after its send
  CHECK_THROWS_WITH_AS(pool.recv(), doctest::Contains("only 1 envs are sent or ready"), Error);
}

TEST_CASE("asynchronous pool: recv returns batch_size distinct ready envs; misuse is named") {
  auto task = make_task("Pendulum-v1");
  EnvPool pool(task, {.n_env = 6, .n_threads = 2, .seed = 1, .batch_size = 4});
  pool.async_reset();
  const Batch& b = pool.recv();
  std::vector<std::int32_t> ids(b.env_id.begin(), b.env_id.end());
  CHECK(ids == std::vector<std::int32_t>{0, 1, 2, 3});  // after a reset: every env ready, in id order
  const std::vector<float> a(4, 0.5f);
  // env 4 was never returned by a recv since the reset: ready, not idle
  const std::vector<std::int32_t> wrong{0, 1, 2, 4};
  CHECK_THROWS_WITH_AS(pool.send(a, wrong), doctest::Contains("env 4 is not idle"), Error);
  CHECK_THROWS_WITH_AS(pool.send(a, std::vector<std::int32_t>{0, 0, 1, 2}), doctest::Contains("env 0 is not idle"), Error);
  CHECK_THROWS_WITH_AS(pool.send(a, std::vector<std::int32_t>{0, 1, 2, 9}), doctest::Contains("env id 9 out of range"), Error);
  CHECK_THROWS_WITH_AS(pool.step(std::vector<float>(6, 0.f)), doctest::Contains("asynchronous"), Error);
  pool.send(a, ids);
  CHECK_THROWS_WITH_AS(pool.send(std::vector<float>(1, 0.f), std::vector<std::int32_t>{0}), doctest::Contains("not idle"),
                       Error);
  const Batch& c = pool.recv();  // envs 4 and 5 are ready, two of 0..3 finish first
  std::vector<int> seen(6, 0);
  for (int r = 0; r < 4; ++r) ++seen[c.env_id[r]];
  CHECK(c.env_id[0] == 4);  // the ready ones first, in the order they became ready
  CHECK(c.env_id[1] == 5);
  for (int x : seen) CHECK(x <= 1);
  // two envs left in flight (stepping or ready), fewer than batch_size: recv would never return
  CHECK_THROWS_WITH_AS(pool.recv(), doctest::Contains("fewer than batch_size 4"), Error);
  CHECK_THROWS_WITH_AS(EnvPool(task, {.n_env = 3, .n_threads = 1, .seed = 1, .batch_size = 4}),
                       doctest::Contains("batch_size = 4 must be in [1, n_env = 3]"), Error);
}
