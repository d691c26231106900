#include <doctest/doctest.h>

#include <cmath>
#include <string>

#include "algorithms/trainer.hpp"
#include "envs/registry.hpp"

using namespace curio;

namespace {

TrainerConfig small(const std::string& env, const std::string& algo) {
  TrainerConfig c;
  c.env = env;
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
      int rows = 0, eval_rows = 0;
      LogRow row;
      while (!t.done()) {
        t.step();
        while (t.pop_row(row)) {
          ++rows;
          for (const auto& [name, value] : row.values) {
            if (name.rfind("eval/", 0) == 0 && !std::isnan(value)) ++eval_rows;
            // train/ metrics exist once updates ran; everything present is finite
            if (!std::isnan(value)) CHECK(std::isfinite(value));
          }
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

TEST_CASE("a run is a function of its seed, not of the learner's thread count") {
  auto run = [](int learner_threads, std::uint64_t seed) {
    TrainerConfig c = small("Pendulum-v1", "sac");
    c.learner_threads = learner_threads;
    c.seed = seed;
    Trainer t(c, short_task("Pendulum-v1"));
    while (!t.done()) t.step();
    std::vector<double> out(t.last_eval().returns);
    for (const Metric& m : t.agent().metrics()) out.push_back(m.value);
    return out;
  };
  const auto a = run(1, 5);
  CHECK(a == run(1, 5));
  CHECK(a == run(2, 5));
  CHECK(a != run(1, 6));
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
