#include <doctest/doctest.h>

#include <cmath>
#include <set>
#include <string>
#include <vector>

#include "engine/env_pool.hpp"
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

TEST_CASE("the v5 tasks: registered after v4's with v4's time limits and thresholds") {
  const auto& tasks = task_registry();
  const auto index = [&](std::string_view id) {
    for (size_t i = 0; i < tasks.size(); ++i)
      if (tasks[i].id == id) return static_cast<int>(i);
    return -1;
  };
  const char* names[] = {"HalfCheetah", "Hopper",   "Walker2d", "Ant",     "Humanoid",
                         "InvertedPendulum", "InvertedDoublePendulum", "Reacher", "Swimmer", "Pusher"};
  for (const char* name : names) {
    const std::string v4 = std::string(name) + "-v4", v5 = std::string(name) + "-v5";
    CAPTURE(v5);
    REQUIRE(index(v5) >= 0);
    CHECK(index(v5) > index("Pusher-v4"));  // every v5 entry after every v4 one
    const TaskEntry& e4 = find_task(v4);
    const TaskEntry& e5 = find_task(v5);
    CHECK(e5.defaults().get("max_episode_steps") == e4.defaults().get("max_episode_steps"));
    if (std::isnan(e4.reward_threshold))
      CHECK(std::isnan(e5.reward_threshold));
    else
      CHECK(e5.reward_threshold == e4.reward_threshold);
    CHECK(e5.references.size() == e4.references.size());
    CHECK(e5.defaults().has("frame_skip"));
    CHECK_FALSE(e4.defaults().has("frame_skip"));
  }
  CHECK(find_task("Reacher-v5").reward_threshold == -3.75);
  CHECK(std::isnan(find_task("Walker2d-v5").reward_threshold));
  CHECK(std::isnan(find_task("Humanoid-v5").reward_threshold));
  CHECK(find_task("Pusher-v5").reward_threshold == 0.0);
  CHECK(find_task("Ant-v5").reward_threshold == 6000.0);
}
