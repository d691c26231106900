// Swimmer-v4: dimensions, compiled model facts (docs/tasks.md §10, incl. the fluid and no contacts),
// reward / observation against a hand computation on a replica mjData, reset noise, state
// completeness, time limit and stability.
#include <doctest/doctest.h>

#include <cmath>
#include <numbers>

#include "envs/task_checks.hpp"

using namespace curio;
using namespace curio::test;

TEST_CASE("Swimmer-v4: compiled model facts equal docs/tasks.md") {
  auto task = make_task("Swimmer-v4");
  const mjModel* m = task->model();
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
  // the same start in a model without the medium, stepped beside on the same controls
  mjModel* dry = mj_copyModel(nullptr, task->model());
  dry->opt.density = 0;
  dry->opt.viscosity = 0;
  MjDataPtr dd(mj_makeData(dry));
  EnvPool start(task, {.n_env = 1, .n_threads = 1, .seed = 9});
  start.reset();
  mj_state_load(dry, dd.get(), start.save_slot(0).mj_state);
  double diff = 0;
  check_forward_reward("Swimmer-v4", {}, 200, 1.0, 1e-4, /*qpos_from=*/2, [&](const mjData* d) {
    CHECK(d->ncon == 0);
    for (int j = 0; j < 2; ++j) dd->ctrl[j] = d->ctrl[j];
    for (int k = 0; k < 4; ++k) mj_step(dry, dd.get());
    diff = 0;
    for (int i = 0; i < 5; ++i) diff += std::abs(d->qvel[i] - dd->qvel[i]);
  });
  // the medium changes the motion (it is what propels the swimmer)
  CHECK(diff > 1e-2);
  dd.reset();
  mj_deleteModel(dry);
}

TEST_CASE("Swimmer-v4: time limit (the reset noise and stability: facts_test.cpp)") {
  check_time_limit("Swimmer-v4", 1000);
}

// ---- Swimmer-v5 (docs/tasks.md §10.1): v4's observation, reward and reset; frame_skip a parameter

TEST_CASE("Swimmer-v5: reward and observation equal a hand computation and v4's outputs") {
  check_forward_reward("Swimmer-v5", {"exclude_current_positions_from_observation=0", "forward_reward_weight=2"}, 100, 2.0,
                       1e-4, /*qpos_from=*/0);
  check_same_physics("Swimmer-v4", "Swimmer-v5", 300, {}, {}, [](const Batch& b4, const Batch& b5, int e) {
    CHECK(b4.reward[e] == b5.reward[e]);
    CHECK(std::ranges::equal(b4.obs_row(e), b5.obs_row(e)));
  });
}

TEST_CASE("Swimmer-v5: reset, deterministic centre, state completeness, time limit") {
  check_same_reset("Swimmer-v4", "Swimmer-v5");
  check_time_limit("Swimmer-v5", 1000);
}
