// Walker2d-v4: dimensions, compiled model facts (docs/tasks.md §4, incl. the v4 foot frictions 0.9/1.9),
// reward / termination / observation against a hand computation on a replica mjData, the v4
// healthy-reward quirk, reset noise, state completeness, time limit and stability.
#include <doctest/doctest.h>

#include <cmath>
#include <numbers>

#include "envs/task_checks.hpp"

using namespace curio;
using namespace curio::test;

namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

double walker_capsule_mass(double r, double len) {
  return 1000.0 * (std::numbers::pi * r * r * len + 4.0 / 3.0 * std::numbers::pi * r * r * r);
}

// Gymnasium v4 Walker2d health: z and torso angle only, strict
bool walker_healthy(const mjData* d) {
  return 0.8 < d->qpos[1] && d->qpos[1] < 2.0 && -1.0 < d->qpos[2] && d->qpos[2] < 1.0;
}

// expected observation: qpos[1:], clip(qvel, -10, 10)
void check_walker_obs(std::span<const float> obs, const mjData* d) {
  for (int i = 0; i < 8; ++i) CHECK(obs[i] == static_cast<float>(d->qpos[i + 1]));
  for (int i = 0; i < 9; ++i) CHECK(obs[8 + i] == static_cast<float>(std::fmax(-10.0, std::fmin(10.0, d->qvel[i]))));
}

}  // namespace

TEST_CASE("Walker2d-v4: compiled model facts equal docs/tasks.md") {
  auto task = make_task("Walker2d-v4");
  const mjModel* m = task->model();
  const double qpos0[] = {0, 1.25, 0, 0, 0, 0, 0, 0, 0};
  for (int i = 0; i < 9; ++i) CHECK(m->qpos0[i] == qpos0[i]);

  const char* bodies[] = {"torso", "thigh", "leg", "foot", "thigh_left", "leg_left", "foot_left"};
  const double masses[] = {3.665, 4.058, 2.781, 3.167, 4.058, 2.781, 3.167};
  const double radius[] = {0.05, 0.05, 0.04, 0.06, 0.05, 0.04, 0.06};
  const double length[] = {0.40, 0.45, 0.50, 0.20, 0.45, 0.50, 0.20};
  double total = 0;
  for (int b = 0; b < 7; ++b) {
    CAPTURE(bodies[b]);
    const int id = mj_name2id(m, mjOBJ_BODY, bodies[b]);
    REQUIRE(id > 0);
    CHECK(m->body_mass[id] == doctest::Approx(masses[b]).epsilon(1e-3));
    CHECK(m->body_mass[id] == doctest::Approx(walker_capsule_mass(radius[b], length[b])).epsilon(1e-9));
    total += m->body_mass[id];
  }
  CHECK(total == doctest::Approx(23.677).epsilon(1e-3));

  // qpos order: rootx, rootz, rooty, thigh, leg, foot, thigh_left, leg_left, foot_left
  const char* roots[] = {"rootx", "rootz", "rooty"};
  for (int j = 0; j < 3; ++j) {
    const int id = mj_name2id(m, mjOBJ_JOINT, roots[j]);
    REQUIRE(id == j);
    CHECK(m->jnt_limited[id] == 0);
    CHECK(m->dof_armature[m->jnt_dofadr[id]] == 0.0);
    CHECK(m->dof_damping[m->jnt_dofadr[id]] == 0.0);
  }
  const char* joints[] = {"thigh_joint", "leg_joint", "foot_joint", "thigh_left_joint", "leg_left_joint", "foot_left_joint"};
  const double ranges[][2] = {{-150, 0}, {-150, 0}, {-45, 45}, {-150, 0}, {-150, 0}, {-45, 45}};
  for (int j = 0; j < 6; ++j) {
    CAPTURE(joints[j]);
    const int id = mj_name2id(m, mjOBJ_JOINT, joints[j]);
    REQUIRE(id == 3 + j);
    CHECK(m->jnt_qposadr[id] == 3 + j);
    CHECK(m->jnt_limited[id] == 1);
    CHECK(m->jnt_range[2 * id] == doctest::Approx(ranges[j][0] * kDeg).epsilon(1e-12));
    CHECK(m->jnt_range[2 * id + 1] == doctest::Approx(ranges[j][1] * kDeg).epsilon(1e-12));
    CHECK(m->dof_armature[m->jnt_dofadr[id]] == 0.01);
    CHECK(m->dof_damping[m->jnt_dofadr[id]] == 0.1);
    CHECK(m->actuator_trnid[2 * j] == id);
    CHECK(m->actuator_gear[6 * j] == 100.0);
    CHECK(m->actuator_ctrlrange[2 * j] == -1.0);
    CHECK(m->actuator_ctrlrange[2 * j + 1] == 1.0);
  }

  // world-frame geometry at qpos0 and contact properties
  MjDataPtr d(mj_makeData(m));
  mj_forward(m, d.get());
  const double anchor_z[] = {1.05, 0.60, 0.10, 1.05, 0.60, 0.10};
  for (int j = 0; j < 6; ++j) {
    CHECK(d->xanchor[3 * (3 + j)] == doctest::Approx(0.0));
    CHECK(d->xanchor[3 * (3 + j) + 2] == doctest::Approx(anchor_z[j]));
  }
  const char* geoms[] = {"torso_geom", "thigh_geom", "leg_geom", "foot_geom", "thigh_left_geom", "leg_left_geom", "foot_left_geom"};
  const double centre[][2] = {{0, 1.25}, {0, 0.825}, {0, 0.35}, {0.1, 0.10}, {0, 0.825}, {0, 0.35}, {0.1, 0.10}};
  const double friction[] = {0.9, 0.9, 0.9, 0.9, 0.9, 0.9, 1.9};  // v4: right foot 0.9, left foot 1.9
  for (int g = 0; g < 7; ++g) {
    CAPTURE(geoms[g]);
    const int id = mj_name2id(m, mjOBJ_GEOM, geoms[g]);
    REQUIRE(id > 0);
    CHECK(m->geom_size[3 * id] == radius[g]);
    CHECK(m->geom_size[3 * id + 1] == doctest::Approx(length[g] / 2));
    CHECK(d->geom_xpos[3 * id] == doctest::Approx(centre[g][0]));
    CHECK(d->geom_xpos[3 * id + 2] == doctest::Approx(centre[g][1]));
    CHECK(m->geom_friction[3 * id] == friction[g]);
    CHECK(m->geom_friction[3 * id + 1] == 0.1);
    CHECK(m->geom_friction[3 * id + 2] == 0.1);
    CHECK(m->geom_contype[id] == 1);
    CHECK(m->geom_conaffinity[id] == 0);  // only robot-floor contacts
    CHECK(m->geom_condim[id] == 3);
  }
  CHECK(m->geom_type[0] == mjGEOM_PLANE);
  CHECK(m->geom_conaffinity[0] == 1);
  CHECK(m->geom_condim[0] == 3);
  CHECK(m->geom_friction[0] == 0.7);
}

TEST_CASE("Walker2d-v4: reward, termination and observation equal a hand computation, v4 quirk on the fall") {
  check_healthy_locomotion("Walker2d-v4", {}, walker_healthy, check_walker_obs);
}

TEST_CASE("Walker2d-v4: terminate_when_unhealthy=0 never terminates and pays no bonus when unhealthy") {
  check_healthy_locomotion("Walker2d-v4", {"terminate_when_unhealthy=0"}, walker_healthy, check_walker_obs);
}

TEST_CASE("Walker2d-v4: no state-range test, the observation clips qvel") {
  auto task = make_task("Walker2d-v4", {"reset_noise_scale=0"});
  const TaskInfo& ti = task->info();
  const std::vector<float> zero(6, 0.f);
  EnvPool pool(task, {.n_env = 1, .n_threads = 1, .seed = 2});
  pool.reset();
  // in the air (the feet are 0.04 above the floor), sliding forward at 150: still healthy
  SlotRecord r = pool.save_slot(0);
  r.mj_state[1 + 9 + 0] = 150.0;
  pool.load_slot(0, r);
  CHECK(pool.batch().obs[8] == 10.f);
  Replica rep(*task);
  rep.load(r);
  rep.step(zero, false);
  REQUIRE(rep.d->qvel[0] == doctest::Approx(150.0));
  const Batch& b = pool.step(zero);
  CHECK(b.terminated[0] == 0);
  CHECK(b.reward[0] == static_cast<float>(rep.d->qpos[0] / ti.dt + 1.0));
  check_walker_obs(b.obs_row(0), rep.d.get());
}

TEST_CASE("Walker2d-v4: time limit (the reset noise and stability: facts_test.cpp)") {
  check_time_limit("Walker2d-v4", 1000, {"terminate_when_unhealthy=0"});
}

// ---- Walker2d-v5 (docs/tasks.md §4.1): walker2d_v5.xml (right foot friction 1.9), the healthy reward
// only while healthy, frame_skip a parameter

TEST_CASE("Walker2d-v5: the model is v4's with the right foot's friction 1.9") {
  auto task = make_task("Walker2d-v5");
  auto v4 = make_task("Walker2d-v4");
  const mjModel* m = task->model();
  const mjModel* m4 = v4->model();
  check_same_model(m4, m, /*friction=*/false);
  const int right = mj_name2id(m, mjOBJ_GEOM, "foot_geom"), left = mj_name2id(m, mjOBJ_GEOM, "foot_left_geom");
  REQUIRE(right > 0);
  REQUIRE(left > 0);
  for (int g = 0; g < m->ngeom; ++g) {
    CAPTURE(g);
    for (int k = 0; k < 3; ++k)
      if (g != right) CHECK(m->geom_friction[3 * g + k] == m4->geom_friction[3 * g + k]);
  }
  // both feet (1.9, 0.1, 0.1): only the sliding coefficient changed
  for (int g : {right, left}) {
    CHECK(m->geom_friction[3 * g] == 1.9);
    CHECK(m->geom_friction[3 * g + 1] == 0.1);
    CHECK(m->geom_friction[3 * g + 2] == 0.1);
  }
  CHECK(m4->geom_friction[3 * right] == 0.9);
}

TEST_CASE("Walker2d-v5: reward, termination and observation equal a hand computation; no bonus on the fall") {
  // v5: healthy_reward x [healthy], whether or not the episode terminates
  check_healthy_locomotion("Walker2d-v5", {"terminate_when_unhealthy=1"}, walker_healthy, check_walker_obs);
  check_healthy_locomotion("Walker2d-v5", {"terminate_when_unhealthy=0"}, walker_healthy, check_walker_obs);
}

TEST_CASE("Walker2d-v5: reset as v4; the right foot's friction changes the physics through its contacts") {
  check_same_reset("Walker2d-v4", "Walker2d-v5");
  // the same start and controls, physics step by physics step: identical until the right foot
  // touches the floor, then apart
  auto t4 = make_task("Walker2d-v4", {"reset_noise_scale=0"});
  auto t5 = make_task("Walker2d-v5", {"reset_noise_scale=0"});
  const mjModel* m4 = t4->model();
  const mjModel* m5 = t5->model();
  const int right = mj_name2id(m4, mjOBJ_GEOM, "foot_geom");
  MjDataPtr d4(mj_makeData(m4)), d5(mj_makeData(m5));
  const auto acts = random_actions(t4->info(), 300, 6);
  bool right_foot_touched = false;
  int first_difference = -1;
  for (int k = 0; k < 4 * 300 && first_difference < 0; ++k) {
    for (int j = 0; j < 6; ++j) d4->ctrl[j] = d5->ctrl[j] = acts[static_cast<size_t>(k / 4) * 6 + j];
    mj_step(m4, d4.get());
    mj_step(m5, d5.get());
    // the contacts this physics step used (found before its integration)
    for (int c = 0; c < d4->ncon; ++c)
      right_foot_touched = right_foot_touched || d4->contact[c].geom1 == right || d4->contact[c].geom2 == right;
    for (int i = 0; i < m4->nq; ++i)
      if (d4->qpos[i] != d5->qpos[i] || d4->qvel[i] != d5->qvel[i]) first_difference = k;
    if (first_difference >= 0) CHECK(right_foot_touched);
  }
  MESSAGE("Walker2d v4 and v5 first differ at physics step " << first_difference);
  CHECK(first_difference > 0);
}

TEST_CASE("Walker2d-v5: deterministic centre, state completeness, time limit, stability") {
  check_time_limit("Walker2d-v5", 1000, {"terminate_when_unhealthy=0"});
}
