#include <doctest/doctest.h>

#include "envs/task_checks.hpp"

using namespace curio;
using namespace curio::test;

TEST_CASE("HalfCheetah-v4: dimensions, bounds and limits") {
  auto task = make_task("HalfCheetah-v4");
  const TaskInfo& ti = task->info();
  CHECK(ti.obs_dim == 17);
  CHECK(ti.act_dim == 6);
  CHECK(ti.max_episode_steps == 1000);
  CHECK(ti.dt == doctest::Approx(0.05));
  for (int j = 0; j < 6; ++j) {
    CHECK(ti.act_low[j] == -1.f);
    CHECK(ti.act_high[j] == 1.f);
  }
  CHECK(make_task("HalfCheetah-v4", {"exclude_current_positions_from_observation=0"})->info().obs_dim == 18);
}

TEST_CASE("HalfCheetah-v4: compiled model facts equal docs/tasks.md") {
  auto task = make_task("HalfCheetah-v4");
  const mjModel* m = task->model();
  CHECK(m->nq == 9);
  CHECK(m->nv == 9);
  CHECK(m->nu == 6);
  CHECK(m->nbody == 8);
  CHECK(m->opt.timestep == 0.01);
  CHECK(m->opt.integrator == mjINT_EULER);
  CHECK(m->opt.gravity[2] == doctest::Approx(-9.81));
  const char* bodies[] = {"torso", "bthigh", "bshin", "bfoot", "fthigh", "fshin", "ffoot"};
  const double masses[] = {6.250, 1.544, 1.587, 1.095, 1.438, 1.201, 0.885};
  double total = 0;
  for (int b = 0; b < 7; ++b) {
    CAPTURE(bodies[b]);
    const int id = mj_name2id(m, mjOBJ_BODY, bodies[b]);
    REQUIRE(id > 0);
    CHECK(m->body_mass[id] == doctest::Approx(masses[b]).epsilon(1e-3));
    total += m->body_mass[id];
  }
  CHECK(total == doctest::Approx(14.0).epsilon(1e-9));
  const double gears[] = {120, 90, 60, 120, 60, 30};
  for (int j = 0; j < 6; ++j) CHECK(m->actuator_gear[6 * j] == gears[j]);
  const char* joints[] = {"bthigh", "bshin", "bfoot", "fthigh", "fshin", "ffoot"};
  const double ranges[][2] = {{-.52, 1.05}, {-.785, .785}, {-.4, .785}, {-1, .7}, {-1.2, .87}, {-.5, .5}};
  const double stiff[] = {240, 180, 120, 180, 120, 60};
  for (int j = 0; j < 6; ++j) {
    const int id = mj_name2id(m, mjOBJ_JOINT, joints[j]);
    REQUIRE(id >= 0);
    CHECK(m->jnt_range[2 * id] == doctest::Approx(ranges[j][0]));
    CHECK(m->jnt_range[2 * id + 1] == doctest::Approx(ranges[j][1]));
    CHECK(m->jnt_stiffness[id] == stiff[j]);
    CHECK(m->dof_armature[m->jnt_dofadr[id]] == doctest::Approx(0.1));
  }
  // only robot-floor contacts: robot geoms have conaffinity 0
  for (int g = 1; g < m->ngeom; ++g) CHECK(m->geom_conaffinity[g] == 0);
}

TEST_CASE("HalfCheetah-v4: reward and observation equal a hand computation from mjData") {
  auto task = make_task("HalfCheetah-v4");
  const TaskInfo& ti = task->info();
  EnvPool pool(task, {.n_env = 1, .n_threads = 1, .seed = 9});
  pool.reset();
  Replica rep(*task);
  rep.load(pool.save_slot(0));
  const auto acts = random_actions(ti, 50, 4, 1.5);  // beyond the bounds: cost on raw, sim on clamped
  for (int t = 0; t < 50; ++t) {
    const auto a = row(acts, t, ti.act_dim);
    const double x_before = rep.d->qpos[0];
    rep.step(a, false);
    const double expected = (rep.d->qpos[0] - x_before) / 0.05 - 0.1 * sumsq(a);
    const Batch& b = pool.step(a);
    CHECK(b.reward[0] == static_cast<float>(expected));
    CHECK(b.terminated[0] == 0);
    for (int i = 0; i < 8; ++i) CHECK(b.obs[i] == static_cast<float>(rep.d->qpos[i + 1]));
    for (int i = 0; i < 9; ++i) CHECK(b.obs[8 + i] == static_cast<float>(rep.d->qvel[i]));
  }
}

TEST_CASE("HalfCheetah-v4: reset noise, deterministic centre, state completeness, time limit") {
  auto task = make_task("HalfCheetah-v4", {"reset_noise_scale=0"});
  EnvPool pool(task, {.n_env = 2, .n_threads = 1, .seed = 1});
  pool.reset();
  const SlotRecord r = pool.save_slot(0);
  const mjModel* m = task->model();
  for (int i = 0; i < m->nq; ++i) CHECK(r.mj_state[1 + i] == m->qpos0[i]);
  for (int i = 0; i < m->nv; ++i) CHECK(r.mj_state[1 + m->nq + i] == 0.0);
  // default noise: qpos within +-0.1 of qpos0
  auto noisy = make_task("HalfCheetah-v4");
  EnvPool p2(noisy, {.n_env = 4, .n_threads = 1, .seed = 1});
  p2.reset();
  for (int e = 0; e < 4; ++e) {
    const SlotRecord s = p2.save_slot(e);
    for (int i = 0; i < m->nq; ++i) {
      CHECK(std::abs(s.mj_state[1 + i] - m->qpos0[i]) <= 0.1);
      CHECK(s.mj_state[1 + i] != m->qpos0[i]);
    }
  }
  check_time_limit("HalfCheetah-v4", 1000);
}

// ---- HalfCheetah-v5 (docs/tasks.md §2.1): v4's observation, reward and reset; frame_skip a parameter

TEST_CASE("HalfCheetah-v5: dimensions, parameters and model equal v4's") {
  auto task = make_task("HalfCheetah-v5");
  auto v4 = make_task("HalfCheetah-v4");
  const TaskInfo& ti = task->info();
  CHECK(ti.id == "HalfCheetah-v5");
  CHECK(ti.obs_dim == 17);
  CHECK(ti.act_dim == 6);
  CHECK(ti.max_episode_steps == 1000);
  CHECK(ti.frame_skip == 5);
  CHECK(ti.dt == v4->info().dt);
  CHECK(make_task("HalfCheetah-v5", {"exclude_current_positions_from_observation=0"})->info().obs_dim == 18);
  CHECK(make_task("HalfCheetah-v5", {"frame_skip=2"})->info().dt == doctest::Approx(0.02));
  // v4's parameters with their defaults, plus frame_skip (5)
  const ParamSet& p = task->params();
  CHECK(p.get("frame_skip") == 5);
  for (const auto& d : v4->params().defs()) CHECK(p.get(d.name) == d.value);
  CHECK(p.defs().size() == v4->params().defs().size() + 1);
  CHECK_FALSE(v4->params().has("frame_skip"));
  check_same_model(v4->model(), task->model());
}

TEST_CASE("HalfCheetah-v5: reward and observation equal a hand computation and v4's outputs") {
  auto task = make_task("HalfCheetah-v5", {"forward_reward_weight=1.5", "ctrl_cost_weight=0.3"});
  const TaskInfo& ti = task->info();
  EnvPool pool(task, {.n_env = 1, .n_threads = 1, .seed = 9});
  pool.reset();
  Replica rep(*task);
  rep.load(pool.save_slot(0));
  const auto acts = random_actions(ti, 50, 4, 1.5);
  for (int t = 0; t < 50; ++t) {
    const auto a = row(acts, t, ti.act_dim);
    const double x_before = rep.d->qpos[0];
    rep.step(a, false);
    const double expected = 1.5 * ((rep.d->qpos[0] - x_before) / ti.dt) - 0.3 * sumsq(a);
    const Batch& b = pool.step(a);
    CHECK(b.reward[0] == static_cast<float>(expected));
    CHECK(b.terminated[0] == 0);
    for (int i = 0; i < 8; ++i) CHECK(b.obs[i] == static_cast<float>(rep.d->qpos[i + 1]));
    for (int i = 0; i < 9; ++i) CHECK(b.obs[8 + i] == static_cast<float>(rep.d->qvel[i]));
  }
  // at the same settings v5 and v4 give identical physics, observations and rewards
  check_same_physics("HalfCheetah-v4", "HalfCheetah-v5", 300, {}, {}, [](const Batch& b4, const Batch& b5, int e) {
    CHECK(b4.reward[e] == b5.reward[e]);
    CHECK(std::ranges::equal(b4.obs_row(e), b5.obs_row(e)));
  });
}

TEST_CASE("HalfCheetah-v5: reset, deterministic centre, state completeness, time limit") {
  check_same_reset("HalfCheetah-v4", "HalfCheetah-v5");
  check_time_limit("HalfCheetah-v5", 1000);
  // frame_skip is honoured: 3 physics steps per env step
  auto task = make_task("HalfCheetah-v5", {"frame_skip=3", "reset_noise_scale=0"});
  EnvPool pool(task, {.n_env = 1, .n_threads = 1, .seed = 1});
  pool.reset();
  pool.step(std::vector<float>(6, 0.5f));
  CHECK(pool.save_slot(0).mj_state[0] == doctest::Approx(0.03));  // time
}
