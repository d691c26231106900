#include <doctest/doctest.h>

#include <cmath>

#include "envs/task_checks.hpp"

using namespace curio;
using namespace curio::test;

TEST_CASE("InvertedPendulum-v4: dimensions, bounds and limits") {
  auto task = make_task("InvertedPendulum-v4");
  const TaskInfo& ti = task->info();
  CHECK(ti.obs_dim == 4);
  CHECK(ti.act_dim == 1);
  CHECK(ti.max_episode_steps == 1000);
  CHECK(ti.frame_skip == 2);
  CHECK(ti.dt == doctest::Approx(0.04));
  CHECK(ti.act_low[0] == -3.f);
  CHECK(ti.act_high[0] == 3.f);
  CHECK(task->params().get("reset_noise_scale") == 0.01);
}

TEST_CASE("InvertedPendulum-v4: compiled model facts equal docs/tasks.md") {
  auto task = make_task("InvertedPendulum-v4");
  const mjModel* m = task->model();
  CHECK(m->nq == 2);
  CHECK(m->nv == 2);
  CHECK(m->nu == 1);
  CHECK(m->nbody == 3);
  CHECK(m->opt.timestep == 0.02);
  CHECK(m->opt.integrator == mjINT_RK4);
  CHECK(m->opt.gravity[0] == 0.0);
  CHECK(m->opt.gravity[2] == doctest::Approx(-9.81));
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
  auto task = make_task("InvertedPendulum-v4");
  const TaskInfo& ti = task->info();
  EnvPool pool(task, {.n_env = 1, .n_threads = 1, .seed = 5});
  pool.reset();
  Replica rep(*task);
  rep.load(pool.save_slot(0));
  const auto acts = random_actions(ti, 400, 6, 1.5);  // beyond the bounds: the sim sees them clamped
  bool terminated_seen = false;
  for (int t = 0; t < 400 && !terminated_seen; ++t) {
    CAPTURE(t);
    const auto a = row(acts, t, ti.act_dim);
    rep.step(a, false);
    const mjData* d = rep.d.get();
    const bool expected_term = std::abs(d->qpos[1]) > 0.2;
    const Batch& b = pool.step(a);
    REQUIRE(b.unstable[0] == 0);
    CHECK(b.reward[0] == 1.f);
    CHECK(static_cast<bool>(b.terminated[0]) == expected_term);
    // the terminal step's observation is kept in final_obs (obs already holds the next episode)
    const float* obs = expected_term ? b.final_obs.data() : b.obs.data();
    CHECK(obs[0] == static_cast<float>(d->qpos[0]));
    CHECK(obs[1] == static_cast<float>(d->qpos[1]));
    CHECK(obs[2] == static_cast<float>(d->qvel[0]));
    CHECK(obs[3] == static_cast<float>(d->qvel[1]));
    terminated_seen = expected_term;
    if (terminated_seen) CHECK(b.episode_length[0] == t + 1);
  }
  CHECK(terminated_seen);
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
  {
    // random actions: never numerically unsound
    auto task = make_task("InvertedPendulum-v4");
    EnvPool pool(task, {.n_env = 4, .n_threads = 1, .seed = 7});
    pool.reset();
    const auto acts = random_actions(task->info(), 4 * 1000, 8);
    for (int t = 0; t < 1000; ++t) pool.step({acts.data() + static_cast<size_t>(t) * 4, 4});
    CHECK(pool.unstable_count() == 0);
  }
}

// ---- InvertedPendulum-v5 (docs/tasks.md §7.1): reward 0 on the terminal step; frame_skip a parameter

TEST_CASE("InvertedPendulum-v5: dimensions, parameters and model equal v4's") {
  auto task = make_task("InvertedPendulum-v5");
  auto v4 = make_task("InvertedPendulum-v4");
  const TaskInfo& ti = task->info();
  CHECK(ti.id == "InvertedPendulum-v5");
  CHECK(ti.obs_dim == 4);
  CHECK(ti.act_dim == 1);
  CHECK(ti.act_low[0] == -3.f);
  CHECK(ti.act_high[0] == 3.f);
  CHECK(ti.max_episode_steps == 1000);
  CHECK(ti.frame_skip == 2);
  CHECK(ti.dt == v4->info().dt);
  CHECK(make_task("InvertedPendulum-v5", {"frame_skip=1"})->info().dt == doctest::Approx(0.02));
  const ParamSet& p = task->params();
  CHECK(p.get("frame_skip") == 2);
  CHECK(p.get("reset_noise_scale") == 0.01);
  CHECK(p.defs().size() == v4->params().defs().size() + 1);
  check_same_model(v4->model(), task->model());
}

TEST_CASE("InvertedPendulum-v5: reward, termination and observation equal a hand computation; 0 on the fall") {
  auto task = make_task("InvertedPendulum-v5");
  const TaskInfo& ti = task->info();
  EnvPool pool(task, {.n_env = 1, .n_threads = 1, .seed = 5});
  pool.reset();
  Replica rep(*task);
  rep.load(pool.save_slot(0));
  const auto acts = random_actions(ti, 400, 6, 1.5);
  bool terminated_seen = false;
  for (int t = 0; t < 400 && !terminated_seen; ++t) {
    CAPTURE(t);
    const auto a = row(acts, t, ti.act_dim);
    rep.step(a, false);
    const mjData* d = rep.d.get();
    const bool expected_term = std::abs(d->qpos[1]) > 0.2;
    const Batch& b = pool.step(a);
    REQUIRE(b.unstable[0] == 0);
    CHECK(b.reward[0] == (expected_term ? 0.f : 1.f));
    CHECK(static_cast<bool>(b.terminated[0]) == expected_term);
    const float* obs = expected_term ? b.final_obs.data() : b.obs.data();
    CHECK(obs[0] == static_cast<float>(d->qpos[0]));
    CHECK(obs[1] == static_cast<float>(d->qpos[1]));
    CHECK(obs[2] == static_cast<float>(d->qvel[0]));
    CHECK(obs[3] == static_cast<float>(d->qvel[1]));
    terminated_seen = expected_term;
    if (terminated_seen) {
      CHECK(b.episode_length[0] == t + 1);
      CHECK(b.episode_return[0] == static_cast<float>(t));  // 1 per step but the last
    }
  }
  CHECK(terminated_seen);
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
