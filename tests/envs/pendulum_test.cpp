#include <doctest/doctest.h>

#include <cmath>
#include <numbers>

#include "envs/task_checks.hpp"

using namespace curio;
using namespace curio::test;

TEST_CASE("Pendulum-v1: dynamics and reward equal Gymnasium's equations") {
  auto task = make_task("Pendulum-v1");
  const TaskInfo& ti = task->info();
  CHECK(ti.obs_dim == 3);
  CHECK(ti.act_dim == 1);
  CHECK(ti.act_low[0] == -2.f);
  CHECK(ti.act_high[0] == 2.f);
  CHECK(ti.max_episode_steps == 200);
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
