#include <doctest/doctest.h>

#include <set>
#include <string>

#include "engine/error.hpp"
#include "envs/registry.hpp"

using namespace curio;

TEST_CASE("every registered task builds with its defaults and declares the common parameters") {
  std::set<std::string> ids;
  for (const auto& e : task_registry()) {
    CAPTURE(std::string(e.id));
    auto task = e.make(e.defaults());
    CHECK(task->info().id == e.id);
    CHECK(ids.insert(std::string(e.id)).second);
    CHECK(task->params().has("reset_noise_scale"));
    CHECK(task->params().has("max_episode_steps"));
    CHECK(task->info().obs_dim > 0);
    CHECK(task->info().act_low.size() == static_cast<size_t>(task->info().act_dim));
  }
}

TEST_CASE("unknown ids and parameters are rejected with what is valid") {
  CHECK_THROWS_WITH_AS(make_task("Hoper-v4"), doctest::Contains("env 'Hoper-v4' is unknown; known:"), Error);
  CHECK_THROWS_WITH_AS(make_task("Hoper-v4"), doctest::Contains("HalfCheetah-v4"), Error);
  CHECK_THROWS_WITH_AS(make_task("HalfCheetah-v4", {"ctrl_cost=1"}), doctest::Contains("unknown parameter 'ctrl_cost'"),
                       Error);
  CHECK_THROWS_WITH_AS(make_task("HalfCheetah-v4", {"ctrl_cost_weight=-1"}), doctest::Contains("out of range"), Error);
  CHECK(make_task("HalfCheetah-v4", {"max_episode_steps=7"})->info().max_episode_steps == 7);
}
