#include <doctest/doctest.h>

#include <cmath>

#include "envs/task_checks.hpp"

using namespace curio;
using namespace curio::test;

TEST_CASE("Reacher-v4: dimensions, bounds and limits") {
  auto task = make_task("Reacher-v4");
  const TaskInfo& ti = task->info();
  CHECK(ti.obs_dim == 11);
  CHECK(ti.act_dim == 2);
  CHECK(ti.max_episode_steps == 50);
  CHECK(ti.frame_skip == 2);
  CHECK(ti.dt == doctest::Approx(0.02));
  for (int j = 0; j < 2; ++j) {
    CHECK(ti.act_low[j] == -1.f);
    CHECK(ti.act_high[j] == 1.f);
  }
}

TEST_CASE("Reacher-v4: compiled model facts equal docs/tasks.md") {
  auto task = make_task("Reacher-v4");
  const mjModel* m = task->model();
  CHECK(m->nq == 4);
  CHECK(m->nv == 4);
  CHECK(m->nu == 2);
  CHECK(m->nbody == 5);
  CHECK(m->opt.timestep == 0.01);
  CHECK(m->opt.integrator == mjINT_RK4);
  CHECK(m->opt.gravity[2] == doctest::Approx(-9.81));
  const char* bodies[] = {"body0", "body1", "fingertip"};
  const double masses[] = {0.0356, 0.0356, 0.0042};
  for (int b = 0; b < 3; ++b) {
    CAPTURE(bodies[b]);
    const int id = mj_name2id(m, mjOBJ_BODY, bodies[b]);
    REQUIRE(id > 0);
    CHECK(m->body_mass[id] == doctest::Approx(masses[b]).epsilon(3e-3));
  }
  const char* joints[] = {"joint0", "joint1", "target_x", "target_y"};
  const int types[] = {mjJNT_HINGE, mjJNT_HINGE, mjJNT_SLIDE, mjJNT_SLIDE};
  const int limited[] = {0, 1, 1, 1};
  const double lo[] = {0, -3.0, -0.27, -0.27}, hi[] = {0, 3.0, 0.27, 0.27};
  const double armature[] = {1, 1, 0, 0}, damping[] = {1, 1, 0, 0};
  const double qpos0[] = {0, 0, 0.1, -0.1};
  for (int j = 0; j < 4; ++j) {
    CAPTURE(joints[j]);
    const int id = mj_name2id(m, mjOBJ_JOINT, joints[j]);
    REQUIRE(id == j);
    CHECK(m->jnt_type[id] == types[j]);
    CHECK(m->jnt_limited[id] == limited[j]);
    if (limited[j]) {
      CHECK(m->jnt_range[2 * id] == lo[j]);
      CHECK(m->jnt_range[2 * id + 1] == hi[j]);
    }
    CHECK(m->dof_armature[j] == armature[j]);
    CHECK(m->dof_damping[j] == damping[j]);
    CHECK(m->qpos0[j] == qpos0[j]);
  }
  CHECK(m->jnt_axis[3 * 0 + 2] == 1.0);
  CHECK(m->jnt_axis[3 * 1 + 2] == 1.0);
  CHECK(m->jnt_axis[3 * 2 + 0] == 1.0);
  CHECK(m->jnt_axis[3 * 3 + 1] == 1.0);
  for (int a = 0; a < 2; ++a) {
    CHECK(m->actuator_gear[6 * a] == 200.0);
    CHECK(m->actuator_ctrlrange[2 * a] == -1.0);
    CHECK(m->actuator_ctrlrange[2 * a + 1] == 1.0);
    CHECK(m->actuator_trnid[2 * a] == a);
  }
  for (int g = 0; g < m->ngeom; ++g) CHECK(m->geom_contype[g] == 0);
  // at qpos0 the target sits at world (0.1, -0.1, 0.01), the fingertip at (0.21, 0, 0.01)
  MjDataPtr d(mj_makeData(m));
  mj_forward(m, d.get());
  const int target = mj_name2id(m, mjOBJ_BODY, "target"), tip = mj_name2id(m, mjOBJ_BODY, "fingertip");
  CHECK(d->xpos[3 * target] == doctest::Approx(0.1));
  CHECK(d->xpos[3 * target + 1] == doctest::Approx(-0.1));
  CHECK(d->xpos[3 * target + 2] == doctest::Approx(0.01));
  CHECK(d->xpos[3 * tip] == doctest::Approx(0.21));
  CHECK(d->xpos[3 * tip + 2] == doctest::Approx(0.01));
}

TEST_CASE("Reacher-v4: pre-step reward and observation equal a hand computation") {
  auto task = make_task("Reacher-v4");
  const TaskInfo& ti = task->info();
  const mjModel* m = task->model();
  const int tip = mj_name2id(m, mjOBJ_BODY, "fingertip"), target = mj_name2id(m, mjOBJ_BODY, "target");
  EnvPool pool(task, {.n_env = 1, .n_threads = 1, .seed = 13});
  pool.reset();
  Replica rep(*task);
  rep.load(pool.save_slot(0));
  const auto acts = random_actions(ti, 50, 14, 1.5);
  for (int t = 0; t < 50; ++t) {
    CAPTURE(t);
    const auto a = row(acts, t, ti.act_dim);
    const mjData* d = rep.d.get();
    // the distance from the replica's arrays BEFORE its step (v4)
    double dist2 = 0;
    for (int k = 0; k < 3; ++k) {
      const double v = d->xpos[3 * tip + k] - d->xpos[3 * target + k];
      dist2 += v * v;
    }
    const double expected = -std::sqrt(dist2) - sumsq(a);
    rep.step(a, false);
    const Batch& b = pool.step(a);
    REQUIRE(b.unstable[0] == 0);
    CHECK(b.reward[0] == static_cast<float>(expected));
    CHECK(b.terminated[0] == 0);
    CHECK(static_cast<bool>(b.truncated[0]) == (t == 49));
    const float* obs = t == 49 ? b.final_obs.data() : b.obs.data();
    CHECK(obs[0] == static_cast<float>(std::cos(d->qpos[0])));
    CHECK(obs[1] == static_cast<float>(std::cos(d->qpos[1])));
    CHECK(obs[2] == static_cast<float>(std::sin(d->qpos[0])));
    CHECK(obs[3] == static_cast<float>(std::sin(d->qpos[1])));
    CHECK(obs[4] == static_cast<float>(d->qpos[2]));
    CHECK(obs[5] == static_cast<float>(d->qpos[3]));
    CHECK(obs[6] == static_cast<float>(d->qvel[0]));
    CHECK(obs[7] == static_cast<float>(d->qvel[1]));
    for (int k = 0; k < 3; ++k) CHECK(obs[8 + k] == static_cast<float>(d->xpos[3 * tip + k] - d->xpos[3 * target + k]));
    CHECK(obs[10] == 0.f);
    // the target never moves
    CHECK(d->qvel[2] == 0.0);
    CHECK(d->qvel[3] == 0.0);
  }
}

TEST_CASE("Reacher-v4: weights are parameters") {
  auto task = make_task("Reacher-v4", {"reward_dist_weight=0", "reward_control_weight=2"});
  EnvPool pool(task, {.n_env = 1, .n_threads = 1, .seed = 1});
  pool.reset();
  const float a[2] = {0.5f, -2.f};  // raw, beyond the bound: cost 2 (0.25 + 4)
  CHECK(pool.step(a).reward[0] == static_cast<float>(-2 * 4.25));
}

TEST_CASE("Reacher-v4: reset distribution") {
  auto task = make_task("Reacher-v4");
  const mjModel* m = task->model();
  const int target = mj_name2id(m, mjOBJ_BODY, "target");
  constexpr int n = 256;
  EnvPool pool(task, {.n_env = n, .n_threads = 1, .seed = 4});
  pool.reset();
  Replica rep(*task);
  double max_g = 0;
  for (int e = 0; e < n; ++e) {
    CAPTURE(e);
    const SlotRecord s = pool.save_slot(e);
    const double* qpos = s.mj_state.data() + 1;
    const double* qvel = qpos + m->nq;
    // arm: qpos0 + U[-0.1, 0.1]; qvel U[-0.005, 0.005]
    for (int i = 0; i < 2; ++i) {
      CHECK(std::abs(qpos[i]) <= 0.1);
      CHECK(qpos[i] != 0.0);
      CHECK(std::abs(qvel[i]) <= 0.005);
      CHECK(qvel[i] != 0.0);
    }
    // goal strictly inside the disc of radius 0.2, target velocity 0
    const double g = std::hypot(qpos[2], qpos[3]);
    CHECK(g < 0.2);
    max_g = std::max(max_g, g);
    CHECK(qvel[2] == 0.0);
    CHECK(qvel[3] == 0.0);
    // the target's world xy is the goal, and the observation shows it
    rep.load(s);
    CHECK(rep.d->xpos[3 * target] == doctest::Approx(qpos[2]).epsilon(1e-12));
    CHECK(rep.d->xpos[3 * target + 1] == doctest::Approx(qpos[3]).epsilon(1e-12));
    CHECK(pool.batch().obs_row(e)[4] == static_cast<float>(qpos[2]));
    CHECK(pool.batch().obs_row(e)[5] == static_cast<float>(qpos[3]));
  }
  // the disc is covered, not a smaller one
  CHECK(max_g > 0.18);
}

TEST_CASE("Reacher-v4: deterministic centre, state completeness, time limit, stability") {
  check_time_limit("Reacher-v4", 50);
  {
    auto task = make_task("Reacher-v4");
    EnvPool pool(task, {.n_env = 4, .n_threads = 1, .seed = 7});
    pool.reset();
    const auto acts = random_actions(task->info(), 4 * 1000, 8);
    for (int t = 0; t < 1000; ++t) pool.step({acts.data() + static_cast<size_t>(t) * 8, 8});
    CHECK(pool.unstable_count() == 0);
  }
}

// ---- Reacher-v5 (docs/tasks.md §9.1): the distance after the physics step, a 10-entry observation,
// frame_skip a parameter

TEST_CASE("Reacher-v5: dimensions, parameters and model equal v4's") {
  auto task = make_task("Reacher-v5");
  auto v4 = make_task("Reacher-v4");
  const TaskInfo& ti = task->info();
  CHECK(ti.id == "Reacher-v5");
  CHECK(ti.obs_dim == 10);
  CHECK(ti.act_dim == 2);
  CHECK(ti.max_episode_steps == 50);
  CHECK(ti.frame_skip == 2);
  CHECK(ti.dt == v4->info().dt);
  CHECK(make_task("Reacher-v5", {"frame_skip=5"})->info().dt == doctest::Approx(0.05));
  const ParamSet& p = task->params();
  CHECK(p.get("frame_skip") == 2);
  CHECK(p.get("reward_dist_weight") == 1.0);
  CHECK(p.get("reward_control_weight") == 1.0);  // the code's default (the docstring's 0.1 is wrong)
  for (const auto& d : v4->params().defs()) CHECK(p.get(d.name) == d.value);
  CHECK(p.defs().size() == v4->params().defs().size() + 1);
  check_same_model(v4->model(), task->model());
}

TEST_CASE("Reacher-v5: post-step reward and observation equal a hand computation") {
  auto task = make_task("Reacher-v5", {"reward_dist_weight=2", "reward_control_weight=0.5"});
  const TaskInfo& ti = task->info();
  const mjModel* m = task->model();
  const int tip = mj_name2id(m, mjOBJ_BODY, "fingertip"), target = mj_name2id(m, mjOBJ_BODY, "target");
  EnvPool pool(task, {.n_env = 1, .n_threads = 1, .seed = 13});
  pool.reset();
  Replica rep(*task);
  rep.load(pool.save_slot(0));
  const auto acts = random_actions(ti, 50, 14, 1.5);
  for (int t = 0; t < 50; ++t) {
    CAPTURE(t);
    const auto a = row(acts, t, ti.act_dim);
    rep.step(a, false);
    const mjData* d = rep.d.get();
    // the 3-d distance from the replica's arrays AFTER its step (v5)
    double dist2 = 0;
    for (int k = 0; k < 3; ++k) {
      const double v = d->xpos[3 * tip + k] - d->xpos[3 * target + k];
      dist2 += v * v;
    }
    const double expected = -2 * std::sqrt(dist2) - 0.5 * sumsq(a);
    const Batch& b = pool.step(a);
    REQUIRE(b.unstable[0] == 0);
    CHECK(b.reward[0] == static_cast<float>(expected));
    CHECK(b.terminated[0] == 0);
    CHECK(static_cast<bool>(b.truncated[0]) == (t == 49));
    const float* obs = t == 49 ? b.final_obs.data() : b.obs.data();
    CHECK(obs[0] == static_cast<float>(std::cos(d->qpos[0])));
    CHECK(obs[1] == static_cast<float>(std::cos(d->qpos[1])));
    CHECK(obs[2] == static_cast<float>(std::sin(d->qpos[0])));
    CHECK(obs[3] == static_cast<float>(std::sin(d->qpos[1])));
    CHECK(obs[4] == static_cast<float>(d->qpos[2]));
    CHECK(obs[5] == static_cast<float>(d->qpos[3]));
    CHECK(obs[6] == static_cast<float>(d->qvel[0]));
    CHECK(obs[7] == static_cast<float>(d->qvel[1]));
    for (int k = 0; k < 2; ++k) CHECK(obs[8 + k] == static_cast<float>(d->xpos[3 * tip + k] - d->xpos[3 * target + k]));
    CHECK(d->xpos[3 * tip + 2] == d->xpos[3 * target + 2]);  // the dropped z difference is 0
  }
}

TEST_CASE("Reacher-v5: v4's physics; v4's distance at step t is v5's at step t-1") {
  check_same_physics("Reacher-v4", "Reacher-v5", 120, {}, {}, [](const Batch& b4, const Batch& b5, int e) {
    const auto o4 = b4.truncated[e] ? b4.final_obs_row(e) : b4.obs_row(e);
    const auto o5 = b5.truncated[e] ? b5.final_obs_row(e) : b5.obs_row(e);
    CHECK(std::ranges::equal(o4.first(10), o5));
  });
  // the timing fix: with the control cost off, v4's reward at step t is minus the norm of the
  // vector in observation t-1 (the reset's for t = 0), v5's minus that of observation t
  const std::vector<std::string> no_ctrl{"reward_control_weight=0"};
  auto t4 = make_task("Reacher-v4", no_ctrl), t5 = make_task("Reacher-v5", no_ctrl);
  EnvPool p4(t4, {.n_env = 1, .n_threads = 1, .seed = 6}), p5(t5, {.n_env = 1, .n_threads = 1, .seed = 6});
  p4.reset();
  const auto norm = [](std::span<const float> o) { return std::hypot(double(o[8]), double(o[9])); };
  std::vector<float> previous(p5.reset().obs);
  const auto acts = random_actions(t4->info(), 49, 3);
  for (int t = 0; t < 49; ++t) {
    CAPTURE(t);
    const Batch& b4 = p4.step(row(acts, t, 2));
    const Batch& b5 = p5.step(row(acts, t, 2));
    CHECK(b4.reward[0] == doctest::Approx(-norm(previous)).epsilon(1e-6));
    CHECK(b5.reward[0] == doctest::Approx(-norm(b5.obs_row(0))).epsilon(1e-6));
    previous = b5.obs;
  }
}

TEST_CASE("Reacher-v5: reset, deterministic centre (no goal draw), state completeness, time limit") {
  check_same_reset("Reacher-v4", "Reacher-v5");
  check_time_limit("Reacher-v5", 50);
}
