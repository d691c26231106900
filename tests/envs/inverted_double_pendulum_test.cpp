#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>

#include "envs/task_checks.hpp"

using namespace curio;
using namespace curio::test;

namespace {

// on random actions beyond the bounds: reward = alive bonus - (0.01 x^2 + (z - 2)^2) - (1e-3 w1^2 +
// 5e-3 w2^2) at the tip position the arrays hold after the step (lagging: not recomputed), the
// bonus healthy_reward (v5: 0 on the terminal step); terminated when z <= 1; observation x, sin,
// cos of both hinges, clipped qvel, clipped constraint forces (v4: all three, v5: the slider's);
// the pendulum must fall within 400 steps
void check_double_pole(const std::string& id, double healthy_reward, bool v5) {
  SideBySide s(id, {"healthy_reward=" + std::to_string(healthy_reward)}, 11);
  const int tip = mj_name2id(s.rep.m, mjOBJ_SITE, "tip");
  bool fell = false;
  s.run(400, 12, 1.5, false, [&](int t, auto, const Batch& b, const mjData* d, const mjData*) {
    const double x = d->site_xpos[3 * tip], z = d->site_xpos[3 * tip + 2];
    fell = z <= 1;
    const double bonus = fell && v5 ? 0.0 : healthy_reward;
    const double expected = bonus - (0.01 * x * x + (z - 2) * (z - 2)) -
                            (1e-3 * d->qvel[1] * d->qvel[1] + 5e-3 * d->qvel[2] * d->qvel[2]);
    REQUIRE(b.unstable[0] == 0);
    CHECK(b.reward[0] == static_cast<float>(expected));
    CHECK(static_cast<bool>(b.terminated[0]) == fell);
    const float* obs = fell ? b.final_obs.data() : b.obs.data();
    CHECK(obs[0] == static_cast<float>(d->qpos[0]));
    CHECK(obs[1] == static_cast<float>(std::sin(d->qpos[1])));
    CHECK(obs[2] == static_cast<float>(std::sin(d->qpos[2])));
    CHECK(obs[3] == static_cast<float>(std::cos(d->qpos[1])));
    CHECK(obs[4] == static_cast<float>(std::cos(d->qpos[2])));
    for (int i = 0; i < 3; ++i) CHECK(obs[5 + i] == static_cast<float>(std::clamp(d->qvel[i], -10.0, 10.0)));
    for (int i = 0; i < (v5 ? 1 : 3); ++i)
      CHECK(obs[8 + i] == static_cast<float>(std::clamp(d->qfrc_constraint[i], -10.0, 10.0)));
    // only the slider ever has a constraint force
    CHECK(d->qfrc_constraint[1] == 0.0);
    CHECK(d->qfrc_constraint[2] == 0.0);
    if (fell) CHECK(b.episode_length[0] == t + 1);
    return !fell;
  });
  CHECK(fell);
}

}  // namespace

TEST_CASE("InvertedDoublePendulum-v4: compiled model facts equal docs/tasks.md") {
  auto task = make_task("InvertedDoublePendulum-v4");
  const mjModel* m = task->model();
  CHECK(m->nsite == 1);
  CHECK(m->opt.gravity[0] == 1e-5);
  CHECK(m->opt.gravity[1] == 0.0);
  check_masses(m, {{"cart", 10.472}, {"pole", 4.199}, {"pole2", 4.199}}, 1e-4);
  const int slider = mj_name2id(m, mjOBJ_JOINT, "slider");
  const int hinge = mj_name2id(m, mjOBJ_JOINT, "hinge"), hinge2 = mj_name2id(m, mjOBJ_JOINT, "hinge2");
  REQUIRE(slider == 0);
  REQUIRE(hinge == 1);
  REQUIRE(hinge2 == 2);
  CHECK(m->jnt_type[slider] == mjJNT_SLIDE);
  CHECK(m->jnt_limited[slider] == 1);
  CHECK(m->jnt_range[0] == -1.0);
  CHECK(m->jnt_range[1] == 1.0);
  CHECK(m->jnt_margin[slider] == 0.01);
  CHECK(m->jnt_limited[hinge] == 0);
  CHECK(m->jnt_limited[hinge2] == 0);
  for (int i = 0; i < 3; ++i) {
    CHECK(m->dof_damping[i] == 0.05);
    CHECK(m->dof_armature[i] == 0.0);
  }
  CHECK(m->actuator_gear[0] == 500.0);
  CHECK(m->actuator_ctrlrange[0] == -1.0);
  CHECK(m->actuator_ctrlrange[1] == 1.0);
  CHECK(m->actuator_trnid[0] == slider);
  for (int g = 0; g < m->ngeom; ++g) CHECK(m->geom_contype[g] == 0);
  // the tip sits at world (0, 0, 1.2) at qpos0
  MjDataPtr d(mj_makeData(m));
  mj_forward(m, d.get());
  const int tip = mj_name2id(m, mjOBJ_SITE, "tip");
  REQUIRE(tip >= 0);
  CHECK(d->site_xpos[3 * tip] == doctest::Approx(0.0));
  CHECK(d->site_xpos[3 * tip + 2] == doctest::Approx(1.2));
}

TEST_CASE("InvertedDoublePendulum-v4: reward, termination and observation equal a hand computation") {
  check_double_pole("InvertedDoublePendulum-v4", 10.0, false);
}

TEST_CASE("InvertedDoublePendulum-v4: the slider limit shows in the observation") {
  // full force one way drives the cart into its limit: qfrc_constraint[0] becomes non-zero
  auto task = make_task("InvertedDoublePendulum-v4", {"reset_noise_scale=0", "min_tip_height=-10"});
  EnvPool pool(task, {.n_env = 1, .n_threads = 1, .seed = 1});
  pool.reset();
  const float push[1] = {1.f};
  bool limit_seen = false;
  for (int t = 0; t < 40 && !limit_seen; ++t) {
    const Batch& b = pool.step(push);
    REQUIRE(b.terminated[0] == 0);
    limit_seen = b.obs[8] != 0.f;
  }
  CHECK(limit_seen);
}

TEST_CASE("InvertedDoublePendulum-v4: reset noise, deterministic centre, state completeness, time limit, stability") {
  auto base_task = make_task("InvertedDoublePendulum-v4");
  const mjModel* m = base_task->model();
  {
    // default noise: qpos U[-0.1, 0.1], qvel 0.1 N(0,1) (so some |qvel| exceed 0.1)
    auto task = make_task("InvertedDoublePendulum-v4");
    EnvPool pool(task, {.n_env = 64, .n_threads = 1, .seed = 2});
    pool.reset();
    double max_v = 0, sum_v2 = 0;
    for (int e = 0; e < 64; ++e) {
      const SlotRecord s = pool.save_slot(e);
      for (int i = 0; i < m->nq; ++i) CHECK(std::abs(s.mj_state[1 + i]) <= 0.1);
      for (int i = 0; i < m->nv; ++i) {
        const double v = s.mj_state[1 + m->nq + i];
        max_v = std::max(max_v, std::abs(v));
        sum_v2 += v * v;
      }
    }
    CHECK(max_v > 0.1);
    // 192 draws of 0.1 N(0,1): the sample variance is near 0.01
    CHECK(sum_v2 / 192 == doctest::Approx(0.01).epsilon(0.35));
  }
  check_time_limit("InvertedDoublePendulum-v4", 5, {"max_episode_steps=5"});
}

// ---- InvertedDoublePendulum-v5 (docs/tasks.md §8.1): only the slider's constraint force observed (9),
// no healthy_reward on the terminal step, frame_skip a parameter

TEST_CASE("InvertedDoublePendulum-v5: reward, termination and observation equal a hand computation") {
  for (const double healthy_reward : {10.0, 3.0}) {
    CAPTURE(healthy_reward);
    check_double_pole("InvertedDoublePendulum-v5", healthy_reward, true);
  }
  // the slider limit shows in entry 8
  auto task = make_task("InvertedDoublePendulum-v5", {"reset_noise_scale=0", "min_tip_height=-10"});
  EnvPool pool(task, {.n_env = 1, .n_threads = 1, .seed = 1});
  pool.reset();
  const float push[1] = {1.f};
  bool limit_seen = false;
  for (int t = 0; t < 40 && !limit_seen; ++t) limit_seen = pool.step(push).obs[8] != 0.f;
  CHECK(limit_seen);
}

TEST_CASE("InvertedDoublePendulum-v5: physics and the first 9 observation entries equal v4's") {
  const auto compare = [](const Batch& b4, const Batch& b5, int e) {
    // v5's observation is v4's without entries 9, 10 (the hinges' constraint forces, always 0)
    const auto o4 = b4.terminated[e] ? b4.final_obs_row(e) : b4.obs_row(e);
    const auto o5 = b5.terminated[e] ? b5.final_obs_row(e) : b5.obs_row(e);
    CHECK(std::ranges::equal(o4.first(9), o5));
    CHECK(o4[9] == 0.f);
    CHECK(o4[10] == 0.f);
    if (b4.terminated[e])
      CHECK(b5.reward[e] == doctest::Approx(b4.reward[e] - 10.0).epsilon(1e-6));
    else
      CHECK(b4.reward[e] == b5.reward[e]);
  };
  const int terminations =
      check_same_physics("InvertedDoublePendulum-v4", "InvertedDoublePendulum-v5", 300, {}, {}, compare);
  CHECK(terminations >= 2);
}

TEST_CASE("InvertedDoublePendulum-v5: reset, deterministic centre, state completeness, time limit") {
  check_same_reset("InvertedDoublePendulum-v4", "InvertedDoublePendulum-v5");
  check_time_limit("InvertedDoublePendulum-v5", 5, {"max_episode_steps=5"});
}
