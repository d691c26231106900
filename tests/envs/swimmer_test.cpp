// Swimmer-v4: dimensions, compiled model facts (docs/tasks.md §10, incl. the fluid and no contacts),
// reward / observation against a hand computation on a replica mjData, reset noise, state
// completeness, time limit and stability.
#include <doctest/doctest.h>

#include <cmath>
#include <numbers>

#include "envs/task_checks.hpp"

using namespace curio;
using namespace curio::test;

TEST_CASE("Swimmer-v4: dimensions, bounds, limits and documented parameters") {
  auto task = make_task("Swimmer-v4");
  const TaskInfo& ti = task->info();
  CHECK(ti.obs_dim == 8);
  CHECK(ti.act_dim == 2);
  CHECK(ti.max_episode_steps == 1000);
  CHECK(ti.frame_skip == 4);
  CHECK(ti.dt == doctest::Approx(0.04));
  for (int j = 0; j < 2; ++j) {
    CHECK(ti.act_low[j] == -1.f);
    CHECK(ti.act_high[j] == 1.f);
  }
  CHECK(make_task("Swimmer-v4", {"exclude_current_positions_from_observation=0"})->info().obs_dim == 10);
  const ParamSet& p = task->params();
  CHECK(p.get("forward_reward_weight") == 1.0);
  CHECK(p.get("ctrl_cost_weight") == 1e-4);
  CHECK(p.get("reset_noise_scale") == 0.1);
  CHECK(p.get("exclude_current_positions_from_observation") == 1.0);
  for (const auto& d : p.defs()) {
    CAPTURE(d.name);
    CHECK(!d.doc.empty());
    CHECK(d.doc.find('\n') == std::string::npos);
  }
}

TEST_CASE("Swimmer-v4: compiled model facts equal docs/tasks.md") {
  auto task = make_task("Swimmer-v4");
  const mjModel* m = task->model();
  CHECK(m->nq == 5);
  CHECK(m->nv == 5);
  CHECK(m->nu == 2);
  CHECK(m->nbody == 4);
  CHECK(m->opt.timestep == 0.01);
  CHECK(m->opt.integrator == mjINT_RK4);
  CHECK(m->opt.density == 4000.0);
  CHECK(m->opt.viscosity == 0.1);
  for (int i = 0; i < 5; ++i) CHECK(m->qpos0[i] == 0.0);
  // three capsules r 0.1, length 1: density 1000 x exact capsule volume = 35.605 kg each
  const double cap = 1000.0 * (std::numbers::pi * 0.01 * 1.0 + 4.0 / 3.0 * std::numbers::pi * 0.001);
  const char* bodies[] = {"torso", "mid", "back"};
  double total = 0;
  for (const char* name : bodies) {
    CAPTURE(name);
    const int id = mj_name2id(m, mjOBJ_BODY, name);
    REQUIRE(id > 0);
    CHECK(m->body_mass[id] == doctest::Approx(35.605).epsilon(1e-3));
    CHECK(m->body_mass[id] == doctest::Approx(cap).epsilon(1e-9));
    total += m->body_mass[id];
  }
  CHECK(total == doctest::Approx(106.81).epsilon(1e-3));
  // joints: slide x, slide y, hinge z unlimited; two hinges +-100 deg; armature 0.1, no damping
  const char* joints[] = {"slider1", "slider2", "free_body_rot", "motor1_rot", "motor2_rot"};
  const int types[] = {mjJNT_SLIDE, mjJNT_SLIDE, mjJNT_HINGE, mjJNT_HINGE, mjJNT_HINGE};
  for (int j = 0; j < 5; ++j) {
    CAPTURE(joints[j]);
    const int id = mj_name2id(m, mjOBJ_JOINT, joints[j]);
    REQUIRE(id == j);
    CHECK(m->jnt_type[id] == types[j]);
    CHECK(m->jnt_limited[id] == (j >= 3));
    CHECK(m->dof_armature[m->jnt_dofadr[id]] == 0.1);
    CHECK(m->dof_damping[m->jnt_dofadr[id]] == 0.0);
    if (j >= 3) {
      CHECK(m->jnt_range[2 * id] == doctest::Approx(-100 * std::numbers::pi / 180).epsilon(1e-12));
      CHECK(m->jnt_range[2 * id + 1] == doctest::Approx(100 * std::numbers::pi / 180).epsilon(1e-12));
      CHECK(m->jnt_axis[3 * id + 2] == 1.0);
    }
  }
  CHECK(m->jnt_axis[0] == 1.0);
  CHECK(m->jnt_axis[3 + 1] == 1.0);
  CHECK(m->jnt_axis[6 + 2] == 1.0);
  for (int j = 0; j < 2; ++j) {
    CHECK(m->actuator_trnid[2 * j] == 3 + j);
    CHECK(m->actuator_gear[6 * j] == 150.0);
    CHECK(m->actuator_ctrlrange[2 * j] == -1.0);
    CHECK(m->actuator_ctrlrange[2 * j + 1] == 1.0);
  }
  // no contacts at all
  for (int g = 0; g < m->ngeom; ++g) {
    CHECK(m->geom_contype[g] == 0);
    CHECK(m->geom_conaffinity[g] == 0);
  }
  // segments: torso (1.5,0,0)->(0.5,0,0), mid (0.5,0,0)->(-0.5,0,0), back (-0.5,0,0)->(-1.5,0,0)
  MjDataPtr d(mj_makeData(m));
  mj_forward(m, d.get());
  const char* geoms[] = {"torso_geom", "mid_geom", "back_geom"};
  const double cx[] = {1.0, 0.0, -1.0};
  for (int g = 0; g < 3; ++g) {
    const int id = mj_name2id(m, mjOBJ_GEOM, geoms[g]);
    REQUIRE(id > 0);
    CHECK(m->geom_size[3 * id] == 0.1);
    CHECK(m->geom_size[3 * id + 1] == doctest::Approx(0.5));
    CHECK(d->geom_xpos[3 * id] == doctest::Approx(cx[g]));
  }
  CHECK(d->xanchor[3 * 3] == doctest::Approx(0.5));
  CHECK(d->xanchor[3 * 4] == doctest::Approx(-0.5));
}

TEST_CASE("Swimmer-v4: reward and observation equal a hand computation; no contacts; the fluid acts") {
  auto task = make_task("Swimmer-v4");
  const TaskInfo& ti = task->info();
  EnvPool pool(task, {.n_env = 1, .n_threads = 1, .seed = 9});
  pool.reset();
  Replica rep(*task);
  rep.load(pool.save_slot(0));
  // the same start in a model without the medium
  mjModel* dry = mj_copyModel(nullptr, task->model());
  dry->opt.density = 0;
  dry->opt.viscosity = 0;
  MjDataPtr dd(mj_makeData(dry));
  mj_state_load(dry, dd.get(), pool.save_slot(0).mj_state);
  const auto acts = random_actions(ti, 200, 4, 1.5);  // beyond the bounds: cost on raw, sim on clamped
  for (int t = 0; t < 200; ++t) {
    const auto a = row(acts, t, ti.act_dim);
    const double x_before = rep.d->qpos[0];
    rep.step(a, false);
    for (int j = 0; j < 2; ++j) dd->ctrl[j] = rep.d->ctrl[j];
    for (int k = 0; k < 4; ++k) mj_step(dry, dd.get());
    const double expected = (rep.d->qpos[0] - x_before) / ti.dt - 1e-4 * sumsq(a);
    const Batch& b = pool.step(a);
    CAPTURE(t);
    CHECK(b.reward[0] == static_cast<float>(expected));
    CHECK(b.terminated[0] == 0);
    CHECK(b.truncated[0] == 0);
    CHECK(rep.d->ncon == 0);
    for (int i = 0; i < 3; ++i) CHECK(b.obs[i] == static_cast<float>(rep.d->qpos[i + 2]));
    for (int i = 0; i < 5; ++i) CHECK(b.obs[3 + i] == static_cast<float>(rep.d->qvel[i]));
  }
  // the medium changes the motion (it is what propels the swimmer)
  double diff = 0;
  for (int i = 0; i < 5; ++i) diff += std::abs(rep.d->qvel[i] - dd->qvel[i]);
  CHECK(diff > 1e-2);
  dd.reset();
  mj_deleteModel(dry);
}

TEST_CASE("Swimmer-v4: reset noise, deterministic centre, state completeness, time limit, stability") {
  auto task = make_task("Swimmer-v4");  // kept alive: m belongs to it
  const mjModel* m = task->model();
  // default noise: U[-0.1, 0.1] on qpos and qvel
  auto noisy = make_task("Swimmer-v4");
  EnvPool p2(noisy, {.n_env = 4, .n_threads = 1, .seed = 1});
  p2.reset();
  for (int e = 0; e < 4; ++e) {
    const SlotRecord s = p2.save_slot(e);
    for (int i = 0; i < m->nq; ++i) {
      CHECK(std::abs(s.mj_state[1 + i] - m->qpos0[i]) <= 0.1);
      CHECK(s.mj_state[1 + i] != m->qpos0[i]);
    }
    for (int i = 0; i < m->nv; ++i) {
      CHECK(std::abs(s.mj_state[1 + m->nq + i]) <= 0.1);
      CHECK(s.mj_state[1 + m->nq + i] != 0.0);
    }
  }
  check_time_limit("Swimmer-v4", 1000);
  EnvPool p3(noisy, {.n_env = 4, .n_threads = 1, .seed = 5});
  p3.reset();
  const auto acts = random_actions(noisy->info(), 4 * 1000, 11);
  for (int t = 0; t < 1000; ++t)
    p3.step({acts.data() + static_cast<size_t>(t) * 4 * 2, static_cast<size_t>(4 * 2)});
  CHECK(p3.unstable_count() == 0);
}

// ---- Swimmer-v5 (docs/tasks.md §10.1): v4's observation, reward and reset; frame_skip a parameter

TEST_CASE("Swimmer-v5: dimensions, parameters and model equal v4's") {
  auto task = make_task("Swimmer-v5");
  auto v4 = make_task("Swimmer-v4");
  const TaskInfo& ti = task->info();
  CHECK(ti.id == "Swimmer-v5");
  CHECK(ti.obs_dim == 8);
  CHECK(ti.act_dim == 2);
  CHECK(ti.max_episode_steps == 1000);
  CHECK(ti.frame_skip == 4);
  CHECK(ti.dt == v4->info().dt);
  CHECK(make_task("Swimmer-v5", {"exclude_current_positions_from_observation=0"})->info().obs_dim == 10);
  CHECK(make_task("Swimmer-v5", {"frame_skip=1"})->info().dt == doctest::Approx(0.01));
  const ParamSet& p = task->params();
  CHECK(p.get("frame_skip") == 4);
  for (const auto& d : v4->params().defs()) CHECK(p.get(d.name) == d.value);
  CHECK(p.defs().size() == v4->params().defs().size() + 1);
  check_same_model(v4->model(), task->model());
}

TEST_CASE("Swimmer-v5: reward and observation equal a hand computation and v4's outputs") {
  auto task = make_task("Swimmer-v5", {"exclude_current_positions_from_observation=0", "forward_reward_weight=2"});
  const TaskInfo& ti = task->info();
  EnvPool pool(task, {.n_env = 1, .n_threads = 1, .seed = 9});
  pool.reset();
  Replica rep(*task);
  rep.load(pool.save_slot(0));
  const auto acts = random_actions(ti, 100, 4, 1.5);
  for (int t = 0; t < 100; ++t) {
    const auto a = row(acts, t, ti.act_dim);
    const double x_before = rep.d->qpos[0];
    rep.step(a, false);
    const double expected = 2.0 * ((rep.d->qpos[0] - x_before) / ti.dt) - 1e-4 * sumsq(a);
    const Batch& b = pool.step(a);
    CAPTURE(t);
    CHECK(b.reward[0] == static_cast<float>(expected));
    CHECK(b.terminated[0] == 0);
    for (int i = 0; i < 5; ++i) CHECK(b.obs[i] == static_cast<float>(rep.d->qpos[i]));
    for (int i = 0; i < 5; ++i) CHECK(b.obs[5 + i] == static_cast<float>(rep.d->qvel[i]));
  }
  check_same_physics("Swimmer-v4", "Swimmer-v5", 300, {}, {}, [](const Batch& b4, const Batch& b5, int e) {
    CHECK(b4.reward[e] == b5.reward[e]);
    CHECK(std::ranges::equal(b4.obs_row(e), b5.obs_row(e)));
  });
}

TEST_CASE("Swimmer-v5: reset, deterministic centre, state completeness, time limit") {
  check_same_reset("Swimmer-v4", "Swimmer-v5");
  check_time_limit("Swimmer-v5", 1000);
}
