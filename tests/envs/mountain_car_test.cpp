#include <doctest/doctest.h>

#include <cmath>

#include "envs/task_checks.hpp"

using namespace curio;
using namespace curio::test;

TEST_CASE("MountainCarContinuous-v0: dynamics, reward and termination") {
  auto task = make_task("MountainCarContinuous-v0");
  const TaskInfo& ti = task->info();
  CHECK(ti.obs_dim == 2);
  CHECK(ti.act_dim == 1);
  CHECK(ti.max_episode_steps == 999);
  EnvPool pool(task, {.n_env = 1, .n_threads = 1, .seed = 2});
  pool.reset();
  double p = pool.save_slot(0).carry[0], v = 0;
  CHECK(p >= -0.6);
  CHECK(p <= -0.4);
  // a bang-bang policy that pumps energy reaches the goal
  bool reached = false;
  for (int t = 0; t < 999 && !reached; ++t) {
    const float a = (v >= 0 ? 1.5f : -1.5f);  // beyond the bounds: force clipped, cost on raw
    v += std::clamp<double>(a, -1, 1) * 0.0015 - 0.0025 * std::cos(3 * p);
    v = std::clamp(v, -0.07, 0.07);
    p = std::clamp(p + v, -1.2, 0.6);
    if (p == -1.2 && v < 0) v = 0;
    const bool term = p >= 0.45 && v >= 0;
    const double reward = (term ? 100.0 : 0.0) - 0.1 * a * a;
    p = static_cast<float>(p);
    v = static_cast<float>(v);
    std::vector<float> act{a};
    const Batch& b = pool.step(act);
    CHECK(b.reward[0] == doctest::Approx(reward).epsilon(1e-6));
    CHECK(b.terminated[0] == term);
    const auto obs = b.done(0) ? b.final_obs_row(0) : b.obs_row(0);
    CHECK(obs[0] == static_cast<float>(p));
    CHECK(obs[1] == static_cast<float>(v));
    reached = term;
  }
  CHECK(reached);
  check_time_limit("MountainCarContinuous-v0", 999);
  auto centre = make_task("MountainCarContinuous-v0", {"reset_noise_scale=0"});
  EnvPool c(centre, {.n_env = 1, .n_threads = 1, .seed = 2});
  CHECK(c.reset().obs[0] == -0.5f);
}
