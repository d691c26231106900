// Hopper-v4: dimensions, compiled model facts (docs/tasks.md §3), reward / termination / observation
// against a hand computation on a replica mjData, the v4 healthy-reward quirk, reset noise, state
// completeness, time limit and stability.
#include <doctest/doctest.h>

#include <cmath>
#include <numbers>

#include "envs/task_checks.hpp"

using namespace curio;
using namespace curio::test;

namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

// mass of a density-1000 capsule: density x exact capsule volume
double hopper_capsule_mass(double r, double len) {
  return 1000.0 * (std::numbers::pi * r * r * len + 4.0 / 3.0 * std::numbers::pi * r * r * r);
}

// Gymnasium v4 Hopper health on the replica's data, written out independently of the task
bool hopper_healthy(const mjData* d) {
  for (int i = 2; i < 6; ++i)
    if (!(-100.0 < d->qpos[i] && d->qpos[i] < 100.0)) return false;
  for (int i = 0; i < 6; ++i)
    if (!(-100.0 < d->qvel[i] && d->qvel[i] < 100.0)) return false;
  return 0.7 < d->qpos[1] && -0.2 < d->qpos[2] && d->qpos[2] < 0.2;
}

// expected observation: qpos[1:], clip(qvel, -10, 10)
void check_hopper_obs(std::span<const float> obs, const mjData* d) {
  for (int i = 0; i < 5; ++i) CHECK(obs[i] == static_cast<float>(d->qpos[i + 1]));
  for (int i = 0; i < 6; ++i) CHECK(obs[5 + i] == static_cast<float>(std::fmax(-10.0, std::fmin(10.0, d->qvel[i]))));
}

}  // namespace

TEST_CASE("Hopper-v4: compiled model facts equal docs/tasks.md") {
  auto task = make_task("Hopper-v4");
  const mjModel* m = task->model();
  const double qpos0[] = {0, 1.25, 0, 0, 0, 0};
  for (int i = 0; i < 6; ++i) CHECK(m->qpos0[i] == qpos0[i]);

  // masses: the values of docs/tasks.md §3 to 1e-3, and density x exact capsule volume
  const char* bodies[] = {"torso", "thigh", "leg", "foot"};
  const double masses[] = {3.665, 4.058, 2.781, 5.316};
  const double radius[] = {0.05, 0.05, 0.04, 0.06};
  const double length[] = {0.40, 0.45, 0.50, 0.39};
  double total = 0;
  for (int b = 0; b < 4; ++b) {
    CAPTURE(bodies[b]);
    const int id = mj_name2id(m, mjOBJ_BODY, bodies[b]);
    REQUIRE(id > 0);
    CHECK(m->body_mass[id] == doctest::Approx(masses[b]).epsilon(1e-3));
    CHECK(m->body_mass[id] == doctest::Approx(hopper_capsule_mass(radius[b], length[b])).epsilon(1e-9));
    total += m->body_mass[id];
  }
  CHECK(total == doctest::Approx(15.820).epsilon(1e-3));

  // root joints: unlimited, no armature or damping
  const char* roots[] = {"rootx", "rootz", "rooty"};
  const int root_types[] = {mjJNT_SLIDE, mjJNT_SLIDE, mjJNT_HINGE};
  for (int j = 0; j < 3; ++j) {
    const int id = mj_name2id(m, mjOBJ_JOINT, roots[j]);
    REQUIRE(id == j);
    CHECK(m->jnt_type[id] == root_types[j]);
    CHECK(m->jnt_limited[id] == 0);
    CHECK(m->dof_armature[m->jnt_dofadr[id]] == 0.0);
    CHECK(m->dof_damping[m->jnt_dofadr[id]] == 0.0);
  }
  // leg hinges about (0, -1, 0), ranges in radians as compiled, armature 1, damping 1, gear 200
  const char* joints[] = {"thigh_joint", "leg_joint", "foot_joint"};
  const double ranges[][2] = {{-150, 0}, {-150, 0}, {-45, 45}};
  for (int j = 0; j < 3; ++j) {
    CAPTURE(joints[j]);
    const int id = mj_name2id(m, mjOBJ_JOINT, joints[j]);
    REQUIRE(id == 3 + j);
    CHECK(m->jnt_limited[id] == 1);
    CHECK(m->jnt_range[2 * id] == doctest::Approx(ranges[j][0] * kDeg).epsilon(1e-12));
    CHECK(m->jnt_range[2 * id + 1] == doctest::Approx(ranges[j][1] * kDeg).epsilon(1e-12));
    CHECK(m->jnt_axis[3 * id + 1] == -1.0);
    CHECK(m->dof_armature[m->jnt_dofadr[id]] == 1.0);
    CHECK(m->dof_damping[m->jnt_dofadr[id]] == 1.0);
    CHECK(m->actuator_trnid[2 * j] == id);
    CHECK(m->actuator_gear[6 * j] == 200.0);
    CHECK(m->actuator_ctrllimited[j] == 1);
    CHECK(m->actuator_ctrlrange[2 * j] == -1.0);
    CHECK(m->actuator_ctrlrange[2 * j + 1] == 1.0);
  }

  // world-frame geometry at qpos0: hinge points and capsule segments
  MjDataPtr d(mj_makeData(m));
  mj_forward(m, d.get());
  const double anchor_z[] = {1.05, 0.60, 0.10};
  for (int j = 0; j < 3; ++j) {
    CHECK(d->xanchor[3 * (3 + j)] == doctest::Approx(0.0));
    CHECK(d->xanchor[3 * (3 + j) + 2] == doctest::Approx(anchor_z[j]));
  }
  const char* geoms[] = {"torso_geom", "thigh_geom", "leg_geom", "foot_geom"};
  const double centre[][2] = {{0, 1.25}, {0, 0.825}, {0, 0.35}, {0.065, 0.10}};
  const double friction[] = {0.9, 0.9, 0.9, 2.0};
  for (int g = 0; g < 4; ++g) {
    CAPTURE(geoms[g]);
    const int id = mj_name2id(m, mjOBJ_GEOM, geoms[g]);
    REQUIRE(id > 0);
    CHECK(m->geom_type[id] == mjGEOM_CAPSULE);
    CHECK(m->geom_size[3 * id] == radius[g]);
    CHECK(m->geom_size[3 * id + 1] == doctest::Approx(length[g] / 2));
    CHECK(d->geom_xpos[3 * id] == doctest::Approx(centre[g][0]));
    CHECK(d->geom_xpos[3 * id + 2] == doctest::Approx(centre[g][1]));
    CHECK(m->geom_friction[3 * id] == friction[g]);
    CHECK(m->geom_contype[id] == 1);
    CHECK(m->geom_conaffinity[id] == 1);
    CHECK(m->geom_condim[id] == 1);
    CHECK(m->geom_margin[id] == 0.001);
    CHECK(m->geom_solimp[5 * id] == 0.8);
    CHECK(m->geom_solimp[5 * id + 1] == 0.8);
    CHECK(m->geom_solimp[5 * id + 2] == 0.01);
    CHECK(m->geom_solref[2 * id] == 0.02);
    CHECK(m->geom_solref[2 * id + 1] == 1.0);
  }
  // the floor: a plane with condim 3 and conaffinity 1
  CHECK(m->geom_type[0] == mjGEOM_PLANE);
  CHECK(m->geom_condim[0] == 3);
  CHECK(m->geom_conaffinity[0] == 1);
  CHECK(m->geom_bodyid[0] == 0);
}

TEST_CASE("Hopper-v4: reward, termination and observation equal a hand computation, v4 quirk on the fall") {
  check_healthy_locomotion("Hopper-v4", {}, hopper_healthy, check_hopper_obs);
}

TEST_CASE("Hopper-v4: terminate_when_unhealthy=0 never terminates and pays no bonus when unhealthy") {
  check_healthy_locomotion("Hopper-v4", {"terminate_when_unhealthy=0"}, hopper_healthy, check_hopper_obs);
}

TEST_CASE("Hopper-v4: health reads the unclipped qvel, the observation the clipped one") {
  auto task = make_task("Hopper-v4", {"reset_noise_scale=0"});
  const TaskInfo& ti = task->info();
  const std::vector<float> zero(3, 0.f);
  for (const double vx : {90.0, 150.0}) {
    CAPTURE(vx);
    EnvPool pool(task, {.n_env = 1, .n_threads = 1, .seed = 2});
    pool.reset();
    // start in the air (the foot is 0.04 above the floor) sliding forward at vx
    SlotRecord r = pool.save_slot(0);
    r.mj_state[1 + 6 + 0] = vx;
    pool.load_slot(0, r);
    CHECK(pool.batch().obs[5] == 10.f);
    Replica rep(*task);
    rep.load(r);
    rep.step(zero, false);
    REQUIRE(rep.d->qvel[0] == doctest::Approx(vx));
    const Batch& b = pool.step(zero);
    const bool fast = vx >= 100.0;
    CHECK(b.terminated[0] == fast);
    CHECK(b.reward[0] == static_cast<float>((rep.d->qpos[0] - 0.0) / ti.dt + 1.0));
    check_hopper_obs(fast ? b.final_obs_row(0) : b.obs_row(0), rep.d.get());
  }
}

TEST_CASE("Hopper-v4: time limit (the reset noise and stability: facts_test.cpp)") {
  check_time_limit("Hopper-v4", 1000, {"terminate_when_unhealthy=0"});
}

// ---- Hopper-v5 (docs/tasks.md §3.1): the healthy reward only while healthy; frame_skip a parameter

TEST_CASE("Hopper-v5: reward, termination and observation equal a hand computation; no bonus on the fall") {
  check_healthy_locomotion("Hopper-v5", {}, hopper_healthy, check_hopper_obs);
}

TEST_CASE("Hopper-v5: physics, observations and rewards equal v4's but for the terminal step's bonus") {
  int terminal_steps = 0;
  const int terminations = check_same_physics(
      "Hopper-v4", "Hopper-v5", 400, {}, {}, [&](const Batch& b4, const Batch& b5, int e) {
        CHECK(std::ranges::equal(b4.obs_row(e), b5.obs_row(e)));
        if (b4.terminated[e]) {
          ++terminal_steps;
          CHECK(std::ranges::equal(b4.final_obs_row(e), b5.final_obs_row(e)));
          // v4 pays healthy_reward = 1 there, v5 nothing (float rounding of the two sums aside)
          CHECK(b5.reward[e] == doctest::Approx(b4.reward[e] - 1.0).epsilon(1e-6));
          CHECK(b5.episode_return[e] == doctest::Approx(b4.episode_return[e] - 1.0).epsilon(1e-6));
        } else {
          CHECK(b4.reward[e] == b5.reward[e]);
        }
      });
  CHECK(terminations == terminal_steps);
  CHECK(terminations >= 2);  // random flailing falls several times in 400 steps
  // with terminate_when_unhealthy = 0 the two versions agree on every reward
  check_same_physics("Hopper-v4", "Hopper-v5", 200, {"terminate_when_unhealthy=0"}, {"terminate_when_unhealthy=0"},
                     [](const Batch& b4, const Batch& b5, int e) { CHECK(b4.reward[e] == b5.reward[e]); });
}

TEST_CASE("Hopper-v5: reset, deterministic centre, state completeness, time limit") {
  check_same_reset("Hopper-v4", "Hopper-v5");
  check_time_limit("Hopper-v5", 1000, {"terminate_when_unhealthy=0"});
}
