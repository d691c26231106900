#include <doctest/doctest.h>

#include <cmath>

#include "envs/task_checks.hpp"

using namespace curio;
using namespace curio::test;

namespace {

// on random actions beyond the bounds over one 50-step episode: reward = -dist_weight |tip - target|
// - ctrl_weight |a|^2, the distance from the arrays before the step (v4) or after it (v5); never
// terminated, truncated on the 50th step; observation cos, sin of the arm's hinges, the target's
// position, the arm's velocities, then tip - target (v4: x, y, z; v5: x, y); the target never moves
void check_reacher(const std::string& id, const std::vector<std::string>& overrides, double dist_weight,
                   double ctrl_weight, bool post_step) {
  SideBySide s(id, overrides, 13);
  const int tip = mj_name2id(s.rep.m, mjOBJ_BODY, "fingertip"), target = mj_name2id(s.rep.m, mjOBJ_BODY, "target");
  const int diff_dims = s.ti.obs_dim - 8;
  s.run(50, 14, 1.5, false, [&](int t, auto a, const Batch& b, const mjData* d, const mjData* prev) {
    const mjData* at = post_step ? d : prev;
    double dist2 = 0;
    for (int k = 0; k < 3; ++k) {
      const double v = at->xpos[3 * tip + k] - at->xpos[3 * target + k];
      dist2 += v * v;
    }
    REQUIRE(b.unstable[0] == 0);
    CHECK(b.reward[0] == static_cast<float>(-dist_weight * std::sqrt(dist2) - ctrl_weight * sumsq(a)));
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
    for (int k = 0; k < diff_dims; ++k)
      CHECK(obs[8 + k] == static_cast<float>(d->xpos[3 * tip + k] - d->xpos[3 * target + k]));
    CHECK(d->xpos[3 * tip + 2] == d->xpos[3 * target + 2]);  // the z difference is 0 (v5 drops it)
    CHECK(d->qvel[2] == 0.0);
    CHECK(d->qvel[3] == 0.0);
    return true;
  });
}

}  // namespace

TEST_CASE("Reacher-v4: compiled model facts equal docs/tasks.md") {
  auto task = make_task("Reacher-v4");
  const mjModel* m = task->model();
  check_masses(m, {{"body0", 0.0356}, {"body1", 0.0356}, {"fingertip", 0.0042}}, 3e-3);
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
  check_reacher("Reacher-v4", {}, 1.0, 1.0, /*post_step=*/false);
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
}

// ---- Reacher-v5 (docs/tasks.md §9.1): the distance after the physics step, a 10-entry observation,
// frame_skip a parameter

TEST_CASE("Reacher-v5: post-step reward and observation equal a hand computation") {
  // the 3-d distance after the step; the observation drops the (zero) z difference
  check_reacher("Reacher-v5", {"reward_dist_weight=2", "reward_control_weight=0.5"}, 2.0, 0.5, /*post_step=*/true);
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
