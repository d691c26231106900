#include <doctest/doctest.h>

#include <cmath>

#include "envs/task_checks.hpp"

using namespace curio;
using namespace curio::test;

namespace {

double body_dist(const mjData* d, int a, int b) {
  double s = 0;
  for (int k = 0; k < 3; ++k) {
    const double v = d->xpos[3 * a + k] - d->xpos[3 * b + k];
    s += v * v;
  }
  return std::sqrt(s);
}

// on random actions beyond the bounds over one 100-step episode: reward = -|object - goal| - 0.1
// |a|^2 - 0.5 |object - tips|, the distances from the arrays before the step (v4) or after it
// (v5); never terminated, truncated on the 100th step; observation qpos[:7], qvel[:7], then the
// tips', the object's and the goal's positions; returns the contacts seen over the episode
int check_pusher(const std::string& id, bool post_step) {
  SideBySide s(id, {}, 15);
  const mjModel* m = s.rep.m;
  const int tips = mj_name2id(m, mjOBJ_BODY, "tips_arm"), object = mj_name2id(m, mjOBJ_BODY, "object"),
            goal = mj_name2id(m, mjOBJ_BODY, "goal");
  int contacts = 0;
  s.run(100, 16, 1.5, false, [&](int t, auto a, const Batch& b, const mjData* d, const mjData* prev) {
    const mjData* at = post_step ? d : prev;
    contacts += d->ncon;
    const double expected = -body_dist(at, object, goal) - 0.1 * sumsq(a) - 0.5 * body_dist(at, object, tips);
    REQUIRE(b.unstable[0] == 0);
    CHECK(b.reward[0] == static_cast<float>(expected));
    CHECK(b.terminated[0] == 0);
    CHECK(static_cast<bool>(b.truncated[0]) == (t == 99));
    const float* obs = t == 99 ? b.final_obs.data() : b.obs.data();
    for (int i = 0; i < 7; ++i) CHECK(obs[i] == static_cast<float>(d->qpos[i]));
    for (int i = 0; i < 7; ++i) CHECK(obs[7 + i] == static_cast<float>(d->qvel[i]));
    for (int k = 0; k < 3; ++k) {
      CHECK(obs[14 + k] == static_cast<float>(d->xpos[3 * tips + k]));
      CHECK(obs[17 + k] == static_cast<float>(d->xpos[3 * object + k]));
      CHECK(obs[20 + k] == static_cast<float>(d->xpos[3 * goal + k]));
    }
    return true;
  });
  return contacts;
}

}  // namespace

TEST_CASE("Pusher-v4: compiled model facts equal docs/tasks.md") {
  auto task = make_task("Pusher-v4");
  const mjModel* m = task->model();
  CHECK(m->opt.iterations == 20);
  for (int k = 0; k < 3; ++k) CHECK(m->opt.gravity[k] == 0.0);
  // masses
  check_masses(m, {{"r_shoulder_pan_link", 7.294}, {"r_shoulder_lift_link", 3.142}, {"r_upper_arm_link", 1.629}, {"r_forearm_link", 0.843}}, 2e-4);
  double total = 0;
  for (int b = 0; b < m->nbody; ++b) total += m->body_mass[b];
  CHECK(total == doctest::Approx(13.673).epsilon(1e-4));
  const int object = mj_name2id(m, mjOBJ_BODY, "object"), goal = mj_name2id(m, mjOBJ_BODY, "goal");
  REQUIRE(object > 0);
  REQUIRE(goal > 0);
  CHECK(m->body_mass[object] < 1e-7);  // density 1e-5: essentially massless
  CHECK(m->body_mass[goal] < 1e-7);
  // joints: the 7 arm joints then obj_slidey, obj_slidex, goal_slidey, goal_slidex
  const char* joints[] = {"r_shoulder_pan_joint", "r_shoulder_lift_joint", "r_upper_arm_roll_joint",
                          "r_elbow_flex_joint",   "r_forearm_roll_joint",  "r_wrist_flex_joint",
                          "r_wrist_roll_joint",   "obj_slidey",            "obj_slidex",
                          "goal_slidey",          "goal_slidex"};
  const int axis[] = {2, 1, 0, 1, 0, 1, 0, 1, 0, 1, 0};
  const double lo[] = {-2.2854, -0.5236, -1.5, -2.3213, -1.5, -1.094, -1.5, -10.3213, -10.3213, -10.3213, -10.3213};
  const double hi[] = {1.714602, 1.3963, 1.7, 0, 1.5, 0, 1.5, 10.3, 10.3, 10.3, 10.3};
  const double damping[] = {1, 1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.5, 0.5, 0.5, 0.5};
  for (int j = 0; j < 11; ++j) {
    CAPTURE(joints[j]);
    const int id = mj_name2id(m, mjOBJ_JOINT, joints[j]);
    REQUIRE(id == j);
    CHECK(m->jnt_type[id] == (j < 7 ? mjJNT_HINGE : mjJNT_SLIDE));
    CHECK(m->jnt_axis[3 * id + axis[j]] == 1.0);
    CHECK(m->jnt_limited[id] == 1);
    CHECK(m->jnt_range[2 * id] == lo[j]);
    CHECK(m->jnt_range[2 * id + 1] == hi[j]);
    CHECK(m->dof_damping[j] == damping[j]);
    CHECK(m->dof_armature[j] == 0.04);
    CHECK(m->qpos0[j] == 0.0);
  }
  for (int a = 0; a < 7; ++a) {
    CHECK(m->actuator_gear[6 * a] == 1.0);
    CHECK(m->actuator_ctrlrange[2 * a] == -2.0);
    CHECK(m->actuator_ctrlrange[2 * a + 1] == 2.0);
    CHECK(m->actuator_trnid[2 * a] == a);
  }
  // contacts: the table plane and three gripper capsules (1/1), the object cylinder (contype 1);
  // every other geom 0/0; all with condim 1, margin 0.002, friction (0.8, 0.1, 0.1)
  int colliding = 0;
  const int wrist_roll = mj_name2id(m, mjOBJ_BODY, "r_wrist_roll_link");
  for (int g = 0; g < m->ngeom; ++g) {
    CAPTURE(g);
    CHECK(m->geom_condim[g] == 1);
    CHECK(m->geom_margin[g] == 0.002);
    CHECK(m->geom_friction[3 * g] == 0.8);
    const int body = m->geom_bodyid[g];
    if (m->geom_contype[g] || m->geom_conaffinity[g]) {
      ++colliding;
      if (body == 0) {
        CHECK(m->geom_type[g] == mjGEOM_PLANE);
        CHECK(m->geom_pos[3 * g + 2] == -0.325);
        CHECK(m->geom_conaffinity[g] == 1);
      } else if (body == object) {
        CHECK(m->geom_type[g] == mjGEOM_CYLINDER);
        CHECK(m->geom_contype[g] == 1);
        CHECK(m->geom_conaffinity[g] == 0);
      } else {
        CHECK(body == wrist_roll);
        CHECK(m->geom_type[g] == mjGEOM_CAPSULE);
        CHECK(m->geom_contype[g] == 1);
        CHECK(m->geom_conaffinity[g] == 1);
      }
    }
  }
  CHECK(colliding == 5);
  // world positions at qpos0
  MjDataPtr d(mj_makeData(m));
  mj_forward(m, d.get());
  const double obj_pos[] = {0.45, -0.05, -0.275}, goal_pos[] = {0.45, -0.05, -0.323};
  for (int k = 0; k < 3; ++k) {
    CHECK(d->xpos[3 * object + k] == doctest::Approx(obj_pos[k]));
    CHECK(d->xpos[3 * goal + k] == doctest::Approx(goal_pos[k]));
  }
  CHECK(d->xpos[3 * mj_name2id(m, mjOBJ_BODY, "r_shoulder_pan_link") + 1] == doctest::Approx(-0.6));
}

TEST_CASE("Pusher-v4: pre-step reward and observation equal a hand computation") {
  check_pusher("Pusher-v4", /*post_step=*/false);
}

TEST_CASE("Pusher-v4: weights are parameters") {
  auto task = make_task("Pusher-v4", {"reward_near_weight=0", "reward_dist_weight=0", "reward_control_weight=1"});
  EnvPool pool(task, {.n_env = 1, .n_threads = 1, .seed = 1});
  pool.reset();
  const float a[7] = {3.f, 0, 0, 0, 0, 0, -1.f};  // raw, beyond the bound: cost 10
  CHECK(pool.step(a).reward[0] == -10.f);
}

TEST_CASE("Pusher-v4: reset distribution") {
  auto task = make_task("Pusher-v4");
  const mjModel* m = task->model();
  const int object = mj_name2id(m, mjOBJ_BODY, "object"), goal = mj_name2id(m, mjOBJ_BODY, "goal");
  constexpr int n = 256;
  EnvPool pool(task, {.n_env = n, .n_threads = 1, .seed = 4});
  pool.reset();
  double max_c = 0;
  for (int e = 0; e < n; ++e) {
    CAPTURE(e);
    const SlotRecord s = pool.save_slot(e);
    const double* qpos = s.mj_state.data() + 1;
    const double* qvel = qpos + m->nq;
    // arm at qpos0 without noise, arm qvel U[-0.005, 0.005]
    for (int i = 0; i < 7; ++i) {
      CHECK(qpos[i] == 0.0);
      CHECK(std::abs(qvel[i]) <= 0.005);
      CHECK(qvel[i] != 0.0);
    }
    // object offset c = (U[-0.3, 0], U[-0.2, 0.2]) with |c| > 0.17, goal offset 0, velocities 0
    const double c1 = qpos[7], c2 = qpos[8];
    CHECK(c1 >= -0.3);
    CHECK(c1 <= 0.0);
    CHECK(std::abs(c2) <= 0.2);
    CHECK(std::hypot(c1, c2) > 0.17);
    max_c = std::max(max_c, std::hypot(c1, c2));
    CHECK(qpos[9] == 0.0);
    CHECK(qpos[10] == 0.0);
    for (int i = 7; i < 11; ++i) CHECK(qvel[i] == 0.0);
    // world positions as in docs/tasks.md §11: object (0.45 + c2, -0.05 + c1, -0.275)
    const float* obs = pool.batch().obs_row(e).data();
    CHECK(obs[17] == doctest::Approx(0.45 + c2).epsilon(1e-6));
    CHECK(obs[18] == doctest::Approx(-0.05 + c1).epsilon(1e-6));
    CHECK(obs[19] == doctest::Approx(-0.275).epsilon(1e-6));
    CHECK(obs[20] == doctest::Approx(0.45).epsilon(1e-6));
    CHECK(obs[21] == doctest::Approx(-0.05).epsilon(1e-6));
    CHECK(obs[22] == doctest::Approx(-0.323).epsilon(1e-6));
    (void)object;
    (void)goal;
  }
  CHECK(max_c > 0.3);
}

TEST_CASE("Pusher-v4: deterministic centre, state completeness, time limit, stability") {
  check_time_limit("Pusher-v4", 100);
}

// ---- Pusher-v5 (docs/tasks.md §11.1): pusher_v5.xml (the object's sphere removed, cylinder density
// 0.01), the distances after the physics step, frame_skip a parameter

TEST_CASE("Pusher-v5: the model is v4's with the object's sphere removed and its cylinder 600x heavier") {
  auto task = make_task("Pusher-v5");
  auto v4 = make_task("Pusher-v4");
  const mjModel* m = task->model();
  const mjModel* m4 = v4->model();
  CHECK(m4->ngeom == 21);
  CHECK(m->ngeom == 20);
  CHECK(m->nbody == 13);
  CHECK(mj_name2id(m4, mjOBJ_GEOM, "object_ball") >= 0);
  CHECK(mj_name2id(m, mjOBJ_GEOM, "object_ball") == -1);
  const int object = mj_name2id(m, mjOBJ_BODY, "object");
  REQUIRE(object == mj_name2id(m4, mjOBJ_BODY, "object"));
  // the cylinder r 0.05, half-height 0.05 at density 0.01: mass 0.01 pi r^2 2h = 7.853981634e-6 kg
  const double pi = 3.141592653589793, r = 0.05, h = 0.05;
  const double mass = 0.01 * pi * r * r * 2 * h;
  CHECK(m->body_mass[object] == doctest::Approx(mass).epsilon(1e-12));
  CHECK(m->body_mass[object] == doctest::Approx(7.853981634e-6).epsilon(1e-9));
  CHECK(m4->body_mass[object] == doctest::Approx(1.308996939e-8).epsilon(1e-9));
  CHECK(m->body_mass[object] / m4->body_mass[object] == doctest::Approx(600).epsilon(1e-9));
  CHECK(m->body_inertia[3 * object] == doctest::Approx(mass * (3 * r * r + 4 * h * h) / 12).epsilon(1e-9));
  CHECK(m->body_inertia[3 * object + 1] == doctest::Approx(1.145e-8).epsilon(1e-3));
  CHECK(m->body_inertia[3 * object + 2] == doctest::Approx(mass * r * r / 2).epsilon(1e-9));
  // every other body, every joint and actuator, the options: unchanged
  CHECK(m->nq == m4->nq);
  CHECK(m->nv == m4->nv);
  CHECK(m->nu == m4->nu);
  CHECK(m->opt.timestep == m4->opt.timestep);
  CHECK(m->opt.integrator == m4->opt.integrator);
  CHECK(m->opt.iterations == m4->opt.iterations);
  for (int k = 0; k < 3; ++k) CHECK(m->opt.gravity[k] == m4->opt.gravity[k]);
  for (int b = 0; b < m->nbody; ++b) {
    CAPTURE(b);
    if (b == object) continue;
    CHECK(m->body_mass[b] == m4->body_mass[b]);
    for (int k = 0; k < 3; ++k) CHECK(m->body_inertia[3 * b + k] == m4->body_inertia[3 * b + k]);
  }
  for (int j = 0; j < m->njnt; ++j) {
    CHECK(m->jnt_range[2 * j] == m4->jnt_range[2 * j]);
    CHECK(m->jnt_range[2 * j + 1] == m4->jnt_range[2 * j + 1]);
  }
  for (int i = 0; i < m->nv; ++i) {
    CHECK(m->dof_damping[i] == m4->dof_damping[i]);
    CHECK(m->dof_armature[i] == m4->dof_armature[i]);
  }
  for (int a = 0; a < m->nu; ++a) CHECK(m->actuator_gear[6 * a] == m4->actuator_gear[6 * a]);
  // every remaining geom equals v4's of the same name (indices after the object shift by one)
  for (int g = 0; g < m->ngeom; ++g) {
    const char* name = mj_id2name(m, mjOBJ_GEOM, g);
    REQUIRE(name != nullptr);
    CAPTURE(name);
    const int g4 = mj_name2id(m4, mjOBJ_GEOM, name);
    REQUIRE(g4 >= 0);
    CHECK(m->geom_type[g] == m4->geom_type[g4]);
    CHECK(m->geom_bodyid[g] == m4->geom_bodyid[g4]);
    CHECK(m->geom_contype[g] == m4->geom_contype[g4]);
    CHECK(m->geom_conaffinity[g] == m4->geom_conaffinity[g4]);
    for (int k = 0; k < 3; ++k) {
      CHECK(m->geom_size[3 * g + k] == m4->geom_size[3 * g4 + k]);
      CHECK(m->geom_pos[3 * g + k] == m4->geom_pos[3 * g4 + k]);
      CHECK(m->geom_friction[3 * g + k] == m4->geom_friction[3 * g4 + k]);
    }
  }
}

TEST_CASE("Pusher-v5: post-step reward and observation equal a hand computation") {
  const int contacts = check_pusher("Pusher-v5", /*post_step=*/true);
  MESSAGE("Pusher-v5 hand-computation episode: " << contacts << " contacts over 100 steps");
}

TEST_CASE("Pusher-v5: weights are parameters") {
  auto task = make_task("Pusher-v5", {"reward_near_weight=0", "reward_dist_weight=0", "reward_control_weight=1"});
  EnvPool pool(task, {.n_env = 1, .n_threads = 1, .seed = 1});
  pool.reset();
  const float a[7] = {3.f, 0, 0, 0, 0, 0, -1.f};  // raw, beyond the bound: cost 10
  CHECK(pool.step(a).reward[0] == -10.f);
}

TEST_CASE("Pusher-v5: reset as v4, deterministic centre (no object draw), state completeness, time limit, stability") {
  check_same_reset("Pusher-v4", "Pusher-v5");
  check_time_limit("Pusher-v5", 100);
}
