#include <doctest/doctest.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <map>
#include <set>
#include <string>

#include "algorithms/trainer.hpp"
#include "engine/error.hpp"
#include "envs/registry.hpp"

using namespace curio;

namespace {

TrainerConfig small(const std::string& env, const std::string& algo) {
  TrainerConfig c;
  c.seed = 3;
  c.total_steps = 240;
  c.n_env = 2;
  c.learning_starts = 100;
  c.eval_interval = 120;
  c.eval_episodes = 2;
  c.log_interval = 60;
  c.buffer_capacity = 1000;
  c.agent.algo = algo;
  c.agent.hidden = {32, 32};
  c.agent.batch_size = 32;
  return c;
}

// short episodes keep the evaluations of the smoke runs quick
std::shared_ptr<const Task> short_task(const std::string& env) { return make_task(env, {"max_episode_steps=40"}); }

}  // namespace

TEST_CASE("smoke training on every task gives finite metrics and the expected counters") {
  for (const auto& e : task_registry()) {
    for (const char* algo : {"sac", "td3"}) {
      const std::string env(e.id);
      CAPTURE(env);
      CAPTURE(algo);
      Trainer t(small(env, algo), short_task(env));
      const std::int64_t c_learning_starts = t.config().learning_starts;
      int rows = 0, eval_rows = 0;
      LogRow row;
      while (!t.done()) {
        t.step();
        while (t.pop_row(row)) {
          ++rows;
          int train_metrics = 0;
          for (const auto& [name, value] : row.values) {
            if (name.rfind("eval/", 0) == 0 && !std::isnan(value)) ++eval_rows;
            // every row after the first update has finite train/ metrics (NaN only before)
            if (name.rfind("train/", 0) == 0) {
              ++train_metrics;
              if (row.step > c_learning_starts) CHECK_MESSAGE(std::isfinite(value), name << " at step " << row.step);
              else CHECK(std::isnan(value));
            }
            // time/ and rollout/ values that are present are finite
            if (!std::isnan(value)) CHECK(std::isfinite(value));
          }
          CHECK(train_metrics >= 6);
        }
      }
      CHECK(t.env_steps() == 240);
      // updates start at step 100 (2 envs per iteration, one update per env step)
      CHECK(t.updates() == 240 - 100 + 2);
      CHECK(rows == 4);
      CHECK(eval_rows == 2 * 2);  // two evaluations, mean and std each
      CHECK(t.has_eval());
      CHECK(std::isfinite(t.last_eval().mean));
      CHECK(t.pool().unstable_count() == 0);
    }
  }
}

TEST_CASE("a run is a function of its seed, not of the learner's thread count (every algorithm)") {
  for (const std::string algo : {"sac", "td3", "sac-bonus", "oac", "cae-sac", "cae-td3"}) {
  CAPTURE(algo);
  auto run = [&](int learner_threads, std::uint64_t seed) {
    TrainerConfig c = small("Pendulum-v1", algo);
    c.learner_threads = learner_threads;
    c.seed = seed;
    Trainer t(c, short_task("Pendulum-v1"));
    while (!t.done()) t.step();
    std::vector<double> v(t.last_eval().returns);
    for (const Metric& m : t.agent().metrics()) v.push_back(m.value);
    // compared as bits: a metric may be NaN (CAE's explorer fraction before its first block)
    std::vector<std::uint64_t> out;
    for (double x : v) out.push_back(std::bit_cast<std::uint64_t>(x));
    return out;
  };
  const auto a = run(1, 5);
  CHECK(a == run(1, 5));
  CHECK(a == run(2, 5));
  CHECK(a != run(1, 6));
  }
}

TEST_CASE("the exploration algorithms train on MountainCar and Hopper with finite metrics and a visitation histogram") {
  for (const std::string env : {"MountainCarContinuous-v0", "Hopper-v4"}) {
    for (const std::string algo : {"sac-bonus", "oac", "cae-sac", "cae-td3"}) {
      CAPTURE(env);
      CAPTURE(algo);
      Trainer t(small(env, algo), short_task(env));
      LogRow row;
      std::map<std::string, double> last;
      std::size_t cells = 0;
      while (!t.done()) {
        t.step();
        while (t.pop_row(row)) {
          for (const auto& [name, value] : row.values) last[name] = value;
          cells = row.visitation.size();
        }
      }
      for (const auto& [name, value] : last)
        if (name.starts_with("train/") || name.starts_with("explore/intrinsic")) CHECK_MESSAGE(std::isfinite(value), name);
      if (algo == "sac-bonus") CHECK(last.count("explore/intrinsic_reward") == 1);
      // MountainCar has a default visitation plane (position x velocity, 50 x 50); Hopper none
      const bool mc = env == "MountainCarContinuous-v0";
      CHECK(cells == (mc ? 2500u : 0u));
      CHECK(last.count("explore/coverage") == (mc ? 1u : 0u));
      if (mc) {
        CHECK(last["explore/coverage"] > 0);
        CHECK(last["explore/coverage"] <= 1);
        std::int64_t total = 0;
        for (auto v : t.visitation().state().counts) total += v;
        CHECK(total + t.visitation().state().outside == t.env_steps());
      }
    }
  }
}

TEST_CASE("time-limit truncations bootstrap: they are stored as truncated, never as terminal") {
  TrainerConfig c = small("HalfCheetah-v4", "sac");
  Trainer t(c, make_task("HalfCheetah-v4", {"max_episode_steps=10"}));
  while (!t.done()) t.step();
  const ReplayBuffer& rb = t.replay();
  int truncations = 0;
  for (std::int64_t i = 0; i < rb.size(); ++i) {
    CHECK(rb.terminated()[i] == 0);
    truncations += rb.truncated()[i];
  }
  CHECK(truncations == 240 / 10);
  MiniBatch mb;
  mb.resize(64, rb.obs_dim(), rb.act_dim());
  t.replay().sample(mb);
  for (float d : mb.done) CHECK(d == 0.f);
}

TEST_CASE("the automatic shard count depends on the batch size only: one shard per 64 samples, 1 to 4") {
  CHECK(shards_for_batch(1) == 1);
  CHECK(shards_for_batch(63) == 1);
  CHECK(shards_for_batch(100) == 1);
  CHECK(shards_for_batch(128) == 2);
  CHECK(shards_for_batch(256) == 4);
  CHECK(shards_for_batch(4096) == 4);
  AgentConfig a;
  a.batch_size = 256;
  CHECK(a.n_shards == 0);
  CHECK(resolved_shards(a) == 4);
  a.n_shards = 3;
  CHECK(resolved_shards(a) == 3);
}

TEST_CASE("visitation: cells, edges, coverage, entropy, first goal, and the plane's resolution") {
  VisitationConfig c;
  c.enabled = true;
  c.x = 0;
  c.y = 1;
  c.x_lo = -1, c.x_hi = 1, c.y_lo = 0, c.y_hi = 2;
  c.bins = 4;
  c.termination_is_goal = true;
  Visitation v(c);
  // x = 1 (upper bound) is in the last cell; x = -1.5 is outside
  const std::vector<float> obs = {-1.f, 0.f, 1.f, 2.f, 0.1f, 1.1f, 0.1f, 1.2f, -1.5f, 1.f};
  v.add(obs, 5, 2);
  const auto& s = v.state();
  CHECK(s.counts[0 * 4 + 0] == 1);
  CHECK(s.counts[3 * 4 + 3] == 1);
  CHECK(s.counts[2 * 4 + 2] == 2);
  CHECK(s.outside == 1);
  CHECK(v.coverage() == doctest::Approx(3.0 / 16));
  CHECK(v.entropy() == doctest::Approx(-(0.25 * std::log(0.25) * 2 + 0.5 * std::log(0.5))));
  CHECK(v.max_x() == doctest::Approx(1.0));
  CHECK(std::isnan(v.first_goal_step()));
  v.terminated(300);
  v.terminated(500);
  CHECK(v.first_goal_step() == 300);
  // a state of the wrong size is rejected
  VisitationState bad = s;
  bad.counts.pop_back();
  CHECK_THROWS_AS(v.set_state(bad), Error);

  // resolution against tasks: MountainCar has a plane, Hopper none
  const TaskInfo mc = make_task("MountainCarContinuous-v0")->info(), hop = make_task("Hopper-v4")->info();
  const VisitationConfig a = resolve_visitation({}, mc);
  CHECK(a.enabled);
  CHECK(a.x_lo == -1.2);
  CHECK(a.y_hi == 0.07);
  CHECK(a.termination_is_goal);
  CHECK(!resolve_visitation({}, hop).enabled);
  CHECK(!resolve_visitation({.mode = "off"}, mc).enabled);
  CHECK_THROWS_AS(resolve_visitation({.mode = "on"}, hop), Error);
  CHECK_THROWS_AS(resolve_visitation({.x = 0, .y = 3}, hop), Error);  // no range given
  CHECK_THROWS_AS(resolve_visitation({.x = 0, .y = 40, .range = {0, 1, 0, 1}}, hop), Error);
  const VisitationConfig h = resolve_visitation({.x = 0, .y = 5, .range = {0, 2, -3, 3}, .bins = 20}, hop);
  CHECK(h.enabled);
  CHECK(h.bins == 20);
  CHECK(!h.termination_is_goal);
}

TEST_CASE("the replay buffer records which policy acted: random warm-up, then the policy (SAC) or CAE's two components") {
  for (const std::string algo : {"sac", "cae-sac"}) {
    for (const std::string mixing : {"step", "episode"}) {
      if (algo == "sac" && mixing == "episode") continue;
      CAPTURE(algo);
      CAPTURE(mixing);
      TrainerConfig c = small("Pendulum-v1", algo);
      c.agent.settings.set("cae.eta", 0.4);
      c.agent.settings.set("cae.mixing", mixing);
      c.total_steps = 2000;  // about 25 episodes of 40 steps per env
      c.buffer_capacity = 4000;
      Trainer t(c, short_task("Pendulum-v1"));
      while (!t.done()) t.step();
      const ReplayBuffer& rb = t.replay();
      REQUIRE(rb.size() == t.env_steps());  // no wrap, no unstable step: row = step order
      std::int64_t counts[3] = {0, 0, 0};
      // per (env, episode): the components seen
      std::map<std::pair<std::int32_t, std::int64_t>, std::set<int>> per_episode;
      for (std::int64_t r = 0; r < rb.size(); ++r) {
        const int s = rb.source()[r];
        REQUIRE(s <= 2);
        const bool warm_up = r < c.learning_starts;
        CHECK((s == 2) == warm_up);
        ++counts[s];
        if (!warm_up) per_episode[{rb.env_index()[r], rb.episode_id()[r]}].insert(s);
      }
      if (algo == "sac") {
        CHECK(counts[1] == 0);
      } else {
        const double n = static_cast<double>(counts[0] + counts[1]);
        if (mixing == "step") CHECK(std::abs(counts[1] / n - 0.4) < 4 * std::sqrt(0.24 / n));
        if (mixing == "episode") {
          for (const auto& [key, set] : per_episode) CHECK(set.size() == 1);
          CHECK(counts[1] > 0);
          CHECK(counts[0] > 0);
        }
      }
    }
  }
}

TEST_CASE("the asynchronous pool in training (run.async_envs): exact budget, every env's chain of transitions unbroken, drain") {
  TrainerConfig c = small("Hopper-v4", "sac");
  c.n_env = 6;
  c.env_threads = 2;
  c.async_envs = true;
  c.total_steps = 500;  // not a multiple of the batch of 3: the last one is clamped
  c.learning_starts = 200;
  Trainer t(c, short_task("Hopper-v4"));
  CHECK(t.pool().asynchronous());
  CHECK(t.pool().batch_size() == 3);
  while (t.env_steps() < 300) t.step();
  // drained, the loop state is complete: it round-trips, and every slot can be saved
  t.drain();
  CHECK(t.env_steps() % 3 == 0);
  t.set_loop_state(t.loop_state());
  for (int e = 0; e < c.n_env; ++e) CHECK_NOTHROW(t.pool().save_slot(e));
  while (!t.done()) t.step();
  t.drain();
  CHECK(t.env_steps() == 500);
  const ReplayBuffer& rb = t.replay();
  REQUIRE(rb.size() == 500);  // nothing unstable here, nothing past the budget
  // one update per env step from the batch that crosses learning_starts (198 -> 201) on, as the
  // synchronous loop counts them
  CHECK(t.updates() == 500 - 198);
  // per env, in storing order: each transition starts where the env's last one ended (the next
  // episode's first observation after a done one), with the episode id counting on
  const int od = rb.obs_dim();
  std::map<int, std::vector<std::int64_t>> rows_of;
  for (std::int64_t r = 0; r < rb.size(); ++r) rows_of[rb.env_index()[static_cast<size_t>(r)]].push_back(r);
  CHECK(rows_of.size() == static_cast<size_t>(c.n_env));
  int dones = 0;
  for (const auto& [env, rows] : rows_of) {
    CAPTURE(env);
    // every env makes progress (about 83 rows each; which envs come back first depends on timing,
    // and on a loaded machine one env has fallen to 39)
    CHECK(rows.size() >= 20);
    for (size_t k = 0; k + 1 < rows.size(); ++k) {
      const auto a = static_cast<size_t>(rows[k]), b = static_cast<size_t>(rows[k + 1]);
      const bool done = rb.terminated()[a] || rb.truncated()[a];
      CHECK(rb.episode_id()[b] == rb.episode_id()[a] + (done ? 1 : 0));
      if (done) {
        ++dones;
        continue;
      }
      bool same = true;
      for (int i = 0; i < od; ++i) same = same && rb.next_obs()[a * od + i] == rb.obs()[b * od + i];
      CHECK(same);
    }
  }
  CHECK(dones > 0);  // (40-step episodes: the resets are exercised)
  // the warm-up's random actions: every action sent before step 200, at most a batch later
  std::int64_t random = 0;
  for (std::int64_t r = 0; r < rb.size(); ++r) random += rb.source()[static_cast<size_t>(r)] == static_cast<std::uint8_t>(ReplaySource::kRandom);
  CHECK(random >= 200);
  CHECK(random <= 200 + c.n_env);
}

TEST_CASE("the asynchronous pool in training on one env thread is reproducible: no worker, recv() steps the envs") {
  // run.threads counts the training loop's thread: at 1 the pool has no worker thread, recv()
  // steps the envs in the order they were sent, and the run is a function of its seed again
  const auto run = [](std::uint64_t seed) {
    TrainerConfig c = small("Hopper-v4", "sac");
    c.n_env = 6;
    c.env_threads = 1;
    c.async_envs = true;
    c.total_steps = 300;
    c.learning_starts = 100;
    c.seed = seed;
    Trainer t(c, short_task("Hopper-v4"));
    while (!t.done()) t.step();
    t.drain();
    const ReplayBuffer& rb = t.replay();
    std::vector<float> v(rb.obs().begin(), rb.obs().begin() + rb.size() * rb.obs_dim());
    v.insert(v.end(), rb.action().begin(), rb.action().begin() + rb.size() * rb.act_dim());
    v.insert(v.end(), rb.reward().begin(), rb.reward().begin() + rb.size());
    for (std::int64_t r = 0; r < rb.size(); ++r) v.push_back(static_cast<float>(rb.env_index()[static_cast<size_t>(r)]));
    // the learner's state through its metrics, compared as bits (a metric may be NaN)
    std::vector<std::uint64_t> bits;
    for (const Metric& m : t.agent().metrics()) bits.push_back(std::bit_cast<std::uint64_t>(m.value));
    return std::make_pair(v, bits);
  };
  const auto a = run(3);
  REQUIRE(a.first.size() > 300);
  REQUIRE(!a.second.empty());
  CHECK(a == run(3));
  CHECK(a.first != run(4).first);
}

TEST_CASE("run.async_envs needs an even number of envs: a clear error otherwise") {
  TrainerConfig c = small("Hopper-v4", "sac");
  c.async_envs = true;
  c.n_env = 3;
  std::string what;
  try {
    Trainer t(c, short_task("Hopper-v4"));
  } catch (const Error& e) {
    what = e.what();
  }
  CHECK(what.find("needs an even number of envs >= 2 (env.envs = 3)") != std::string::npos);
}
