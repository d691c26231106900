#include <doctest/doctest.h>

#include <cmath>
#include <set>
#include <vector>

#include "engine/env_pool.hpp"
#include "engine/replay.hpp"
#include "envs/registry.hpp"

using namespace curio;

namespace {
std::vector<float> fill(int n, float v) { return std::vector<float>(static_cast<size_t>(n), v); }
}  // namespace

TEST_CASE("ring wraps around and keeps chronological order") {
  ReplayBuffer rb(5, 2, 1, 0);
  for (int t = 0; t < 8; ++t) {
    const auto o = fill(2, static_cast<float>(t));
    const auto n = fill(2, static_cast<float>(t) + 0.5f);
    const float a = -static_cast<float>(t);
    rb.add_one(o.data(), &a, static_cast<float>(10 * t), n.data(), t == 3, t == 4, t % 2, t / 3);
  }
  CHECK(rb.size() == 5);
  CHECK(rb.cursor() == 3);
  // the oldest stored transition is t = 3, the newest t = 7
  for (int i = 0; i < 5; ++i) {
    const auto r = rb.chronological_row(i);
    CHECK(rb.obs()[r * 2] == static_cast<float>(3 + i));
    CHECK(rb.next_obs()[r * 2 + 1] == static_cast<float>(3 + i) + 0.5f);
    CHECK(rb.reward()[r] == static_cast<float>(10 * (3 + i)));
    CHECK(rb.terminated()[r] == (3 + i == 3));
    CHECK(rb.truncated()[r] == (3 + i == 4));
    CHECK(rb.env_index()[r] == (3 + i) % 2);
    CHECK(rb.episode_id()[r] == (3 + i) / 3);
  }
}

TEST_CASE("sampling is uniform over stored rows and bootstraps through truncation") {
  ReplayBuffer rb(100, 1, 1, 7);
  for (int t = 0; t < 40; ++t) {
    const float o = static_cast<float>(t), a = 0.f;
    rb.add_one(&o, &a, 0.f, &o, t % 10 == 9 /*terminated*/, t % 10 == 4 /*truncated*/, 0, 0);
  }
  MiniBatch mb;
  mb.resize(64, 1, 1);
  std::vector<int> counts(40, 0);
  for (int rep = 0; rep < 1000; ++rep) {
    rb.sample(mb);
    for (int k = 0; k < 64; ++k) {
      const int row = static_cast<int>(mb.index[k]);
      REQUIRE(row >= 0);
      REQUIRE(row < 40);
      counts[row]++;
      CHECK(mb.obs[k] == static_cast<float>(row));
      // only termination stops bootstrapping; a time-limit truncation does not
      CHECK(mb.done[k] == (row % 10 == 9 ? 1.f : 0.f));
    }
  }
  // 64000 draws over 40 rows: 1600 expected each, binomial sd ~ 39.5
  for (int c : counts) CHECK(std::abs(c - 1600) < 200);
  // the same seed gives the same samples
  ReplayBuffer a(10, 1, 1, 3), b(10, 1, 1, 3);
  for (int t = 0; t < 10; ++t) {
    const float o = static_cast<float>(t), z = 0;
    a.add_one(&o, &z, 0, &o, false, false, 0, 0);
    b.add_one(&o, &z, 0, &o, false, false, 0, 0);
  }
  MiniBatch ma, mbb;
  ma.resize(16, 1, 1);
  mbb.resize(16, 1, 1);
  a.sample(ma);
  b.sample(mbb);
  CHECK(ma.index == mbb.index);
}

TEST_CASE("adding pool steps stores the true final observation and skips unstable rows") {
  auto task = make_task("HalfCheetah-v4", {"max_episode_steps=3"});
  const TaskInfo& ti = task->info();
  EnvPool pool(task, {.n_env = 2, .n_threads = 1, .seed = 0});
  ReplayBuffer rb(100, ti.obs_dim, ti.act_dim, 0);
  std::vector<float> obs_before(pool.reset().obs);
  std::vector<float> acts(static_cast<size_t>(2) * ti.act_dim, 0.2f);
  for (int t = 0; t < 3; ++t) {
    const Batch& b = pool.step(acts);
    CHECK(rb.add(obs_before, acts, b) == 2);
    if (t == 2) {
      // the last transition's next_obs is the pre-reset observation, flagged truncated
      for (int i = 0; i < 2; ++i) {
        const auto row = rb.size() - 2 + i;
        CHECK(rb.truncated()[row] == 1);
        CHECK(rb.terminated()[row] == 0);
        for (int j = 0; j < ti.obs_dim; ++j) CHECK(rb.next_obs()[row * ti.obs_dim + j] == b.final_obs[i * ti.obs_dim + j]);
      }
    }
    obs_before = b.obs;
  }
  // an unstable step never becomes a sample
  SlotRecord r = pool.save_slot(0);
  for (int k = 0; k < task->model()->nv; ++k) r.mj_state[1 + task->model()->nq + k] = 1e30;
  pool.load_slot(0, r);
  obs_before = pool.batch().obs;
  const Batch& b = pool.step(acts);
  REQUIRE(b.unstable[0] == 1);
  const auto before = rb.size();
  CHECK(rb.add(obs_before, acts, b) == 1);
  CHECK(rb.size() == before + 1);
  CHECK(rb.env_index()[rb.size() - 1] == 1);
}

TEST_CASE("memory is within 1.1x of the raw bytes stored (Humanoid shapes)") {
  const int obs_dim = 376, act_dim = 17;
  // 100k rows here (1M would be ~3 GiB, slow under the sanitizers); the layout scales linearly
  const std::int64_t capacity = 100000;
  ReplayBuffer rb(capacity, obs_dim, act_dim, 0);
  const double raw = static_cast<double>(ReplayBuffer::raw_bytes_per_transition(obs_dim, act_dim)) * capacity;
  const double held = static_cast<double>(rb.allocated_bytes());
  MESSAGE("Humanoid: " << held / capacity << " bytes held per transition, " << raw / capacity
                         << " raw; a 1M-transition buffer holds " << held * 10 / (1 << 20) << " MiB");
  CHECK(held <= 1.1 * raw);
  CHECK(held >= raw);
}
