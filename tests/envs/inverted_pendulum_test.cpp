#include <doctest/doctest.h>

#include <cmath>

#include "envs/task_checks.hpp"

using namespace curio;
using namespace curio::test;

namespace {

// the pole's task on random actions beyond the bounds (the sim sees them clamped): reward 1 per
// step (v5: 0 on the terminal step), terminated when |qpos[1]| > 0.2, observation qpos then qvel
// (the terminal step's in final_obs); the pole must fall within 400 steps
void check_pole(const std::string& id, bool zero_on_fall) {
  SideBySide s(id, {}, 5);
  bool fell = false;
  s.run(400, 6, 1.5, false, [&](int t, auto, const Batch& b, const mjData* d, const mjData*) {
    fell = std::abs(d->qpos[1]) > 0.2;
    REQUIRE(b.unstable[0] == 0);
    CHECK(b.reward[0] == (fell && zero_on_fall ? 0.f : 1.f));
    CHECK(static_cast<bool>(b.terminated[0]) == fell);
    const float* obs = fell ? b.final_obs.data() : b.obs.data();
    CHECK(obs[0] == static_cast<float>(d->qpos[0]));
    CHECK(obs[1] == static_cast<float>(d->qpos[1]));
    CHECK(obs[2] == static_cast<float>(d->qvel[0]));
    CHECK(obs[3] == static_cast<float>(d->qvel[1]));
    if (fell) {
      CHECK(b.episode_length[0] == t + 1);
      CHECK(b.episode_return[0] == static_cast<float>(zero_on_fall ? t : t + 1));  // 1 per step (v5: but the last)
    }
    return !fell;
  });
  CHECK(fell);
}

}  // namespace

TEST_CASE("InvertedPendulum-v4: compiled model facts equal docs/tasks.md") {
  auto task = make_task("InvertedPendulum-v4");
  const mjModel* m = task->model();
  CHECK(m->opt.gravity[0] == 0.0);
  const int cart = mj_name2id(m, mjOBJ_BODY, "cart"), pole = mj_name2id(m, mjOBJ_BODY, "pole");
  REQUIRE(cart > 0);
  REQUIRE(pole > 0);
  CHECK(m->body_mass[cart] == doctest::Approx(10.472).epsilon(1e-4));
  CHECK(m->body_mass[pole] == doctest::Approx(5.019).epsilon(1e-4));
  const int slider = mj_name2id(m, mjOBJ_JOINT, "slider"), hinge = mj_name2id(m, mjOBJ_JOINT, "hinge");
  REQUIRE(slider >= 0);
  REQUIRE(hinge >= 0);
  CHECK(m->jnt_type[slider] == mjJNT_SLIDE);
  CHECK(m->jnt_type[hinge] == mjJNT_HINGE);
  CHECK(m->jnt_axis[3 * slider] == 1.0);
  CHECK(m->jnt_axis[3 * hinge + 1] == 1.0);
  CHECK(m->jnt_limited[slider] == 1);
  CHECK(m->jnt_limited[hinge] == 1);
  CHECK(m->jnt_range[2 * slider] == -1.0);
  CHECK(m->jnt_range[2 * slider + 1] == 1.0);
  // degrees in the MJCF, radians once compiled
  CHECK(m->jnt_range[2 * hinge] == doctest::Approx(-M_PI / 2));
  CHECK(m->jnt_range[2 * hinge + 1] == doctest::Approx(M_PI / 2));
  for (int i = 0; i < m->nv; ++i) {
    CHECK(m->dof_damping[i] == 1.0);
    CHECK(m->dof_armature[i] == 0.0);
  }
  CHECK(m->actuator_gear[0] == 100.0);
  CHECK(m->actuator_ctrllimited[0] == 1);
  CHECK(m->actuator_ctrlrange[0] == -3.0);
  CHECK(m->actuator_ctrlrange[1] == 3.0);
  CHECK(m->actuator_trnid[0] == slider);
  // no contacts at all
  for (int g = 0; g < m->ngeom; ++g) CHECK(m->geom_contype[g] == 0);
  for (int i = 0; i < m->nq; ++i) CHECK(m->qpos0[i] == 0.0);
}

TEST_CASE("InvertedPendulum-v4: reward, termination and observation equal a hand computation") {
  check_pole("InvertedPendulum-v4", false);
}

TEST_CASE("InvertedPendulum-v4: reset noise, deterministic centre, state completeness, time limit, stability") {
  auto base_task = make_task("InvertedPendulum-v4");
  const mjModel* m = base_task->model();
  {
    // default noise: U[-0.01, 0.01] on qpos and qvel
    auto task = make_task("InvertedPendulum-v4");
    EnvPool pool(task, {.n_env = 16, .n_threads = 1, .seed = 2});
    pool.reset();
    for (int e = 0; e < 16; ++e) {
      const SlotRecord s = pool.save_slot(e);
      for (int i = 0; i < m->nq + m->nv; ++i) {
        CHECK(std::abs(s.mj_state[1 + i]) <= 0.01);
        CHECK(s.mj_state[1 + i] != 0.0);
      }
    }
  }
  // zero force from a near-upright start survives this many steps (the pole falls later)
  check_time_limit("InvertedPendulum-v4", 10, {"max_episode_steps=10"});
}

// ---- InvertedPendulum-v5 (docs/tasks.md §7.1): reward 0 on the terminal step; frame_skip a parameter

TEST_CASE("InvertedPendulum-v5: reward, termination and observation equal a hand computation; 0 on the fall") {
  check_pole("InvertedPendulum-v5", true);
  // v4's physics and observations on the same actions; the rewards differ on terminal steps only
  const auto compare = [](const Batch& b4, const Batch& b5, int e) {
    CHECK(std::ranges::equal(b4.obs_row(e), b5.obs_row(e)));
    CHECK(b4.reward[e] == 1.f);
    CHECK(b5.reward[e] == (b4.terminated[e] ? 0.f : 1.f));
  };
  const int terminations = check_same_physics("InvertedPendulum-v4", "InvertedPendulum-v5", 300, {}, {}, compare);
  CHECK(terminations >= 2);
}

TEST_CASE("InvertedPendulum-v5: reset, deterministic centre, state completeness, time limit") {
  check_same_reset("InvertedPendulum-v4", "InvertedPendulum-v5");
  check_time_limit("InvertedPendulum-v5", 10, {"max_episode_steps=10"});
}
