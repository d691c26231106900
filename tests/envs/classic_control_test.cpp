// The classic-control tasks (Gymnasium classic_control): Pendulum-v1 and MountainCarContinuous-v0
// against their equations.
#include <doctest/doctest.h>

#include <cmath>
#include <numbers>

#include "envs/task_checks.hpp"

using namespace curio;
using namespace curio::test;

TEST_CASE("Pendulum-v1: dynamics and reward equal Gymnasium's equations") {
  auto task = make_task("Pendulum-v1");
  const TaskInfo& ti = task->info();
  EnvPool pool(task, {.n_env = 1, .n_threads = 1, .seed = 5});
  pool.reset();
  SlotRecord r = pool.save_slot(0);
  double th = r.carry[0], thdot = r.carry[1];
  CHECK(std::abs(th) <= std::numbers::pi);
  CHECK(std::abs(thdot) <= 1.0);
  const auto acts = random_actions(ti, 199, 3, 2.0);  // up to +-4: the cost uses the clipped torque
  for (int t = 0; t < 199; ++t) {
    const double u = std::clamp<double>(acts[t], -2, 2);
    const double norm = std::fmod(th + std::numbers::pi, 2 * std::numbers::pi);
    const double ang = (norm < 0 ? norm + 2 * std::numbers::pi : norm) - std::numbers::pi;
    const double cost = ang * ang + 0.1 * thdot * thdot + 0.001 * u * u;
    double nd = thdot + (3 * 10.0 / 2 * std::sin(th) + 3.0 * u) * 0.05;
    nd = std::clamp(nd, -8.0, 8.0);
    th = th + nd * 0.05;
    thdot = nd;
    const Batch& b = pool.step(row(acts, t, 1));
    CHECK(b.reward[0] == doctest::Approx(-cost).epsilon(1e-6));
    CHECK(b.reward[0] <= 0.f);
    CHECK(b.reward[0] >= -16.2736044f);
    CHECK(b.obs[0] == doctest::Approx(std::cos(th)).epsilon(1e-6));
    CHECK(b.obs[1] == doctest::Approx(std::sin(th)).epsilon(1e-6));
    CHECK(b.obs[2] == doctest::Approx(thdot).epsilon(1e-6));
    CHECK(b.terminated[0] == 0);
  }
  check_time_limit("Pendulum-v1", 200);
}

TEST_CASE("Pendulum-v1: reset noise 0 starts upright at rest; g is settable") {
  auto task = make_task("Pendulum-v1", {"reset_noise_scale=0", "g=9.81"});
  EnvPool pool(task, {.n_env = 1, .n_threads = 1, .seed = 5});
  const Batch& b = pool.reset();
  CHECK(b.obs[0] == 1.f);
  CHECK(b.obs[1] == 0.f);
  CHECK(b.obs[2] == 0.f);
  std::vector<float> a{0.f};
  const Batch& b1 = pool.step(a);
  CHECK(b1.reward[0] == 0.f);  // upright, at rest, no torque: zero cost
}

TEST_CASE("MountainCarContinuous-v0: dynamics, reward and termination") {
  auto task = make_task("MountainCarContinuous-v0");
  const TaskInfo& ti = task->info();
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
