#include <doctest/doctest.h>

#include "envs/task_checks.hpp"

using namespace curio;
using namespace curio::test;

TEST_CASE("HalfCheetah-v4: compiled model facts equal docs/tasks.md") {
  auto task = make_task("HalfCheetah-v4");
  const mjModel* m = task->model();
  const double total = check_masses(m,
                                    {{"torso", 6.250}, {"bthigh", 1.544}, {"bshin", 1.587}, {"bfoot", 1.095},
                                     {"fthigh", 1.438}, {"fshin", 1.201}, {"ffoot", 0.885}},
                                    1e-3);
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
  check_forward_reward("HalfCheetah-v4", {}, 50, 1.0, 0.1, /*qpos_from=*/1);
}

TEST_CASE("HalfCheetah-v4: reset noise, deterministic centre, state completeness, time limit") {
  auto task = make_task("HalfCheetah-v4", {"reset_noise_scale=0"});
  EnvPool pool(task, {.n_env = 2, .n_threads = 1, .seed = 1});
  pool.reset();
  const SlotRecord r = pool.save_slot(0);
  const mjModel* m = task->model();
  for (int i = 0; i < m->nq; ++i) CHECK(r.mj_state[1 + i] == m->qpos0[i]);
  for (int i = 0; i < m->nv; ++i) CHECK(r.mj_state[1 + m->nq + i] == 0.0);
  check_time_limit("HalfCheetah-v4", 1000);
}

// ---- HalfCheetah-v5 (docs/tasks.md §2.1): v4's observation, reward and reset; frame_skip a parameter

TEST_CASE("HalfCheetah-v5: reward and observation equal a hand computation and v4's outputs") {
  check_forward_reward("HalfCheetah-v5", {"forward_reward_weight=1.5", "ctrl_cost_weight=0.3"}, 50, 1.5, 0.3, 1);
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
