// The Gymnasium tasks' published facts in one table (docs/tasks.md): dimensions, action bounds,
// time limits, frame skips and control steps, the observation sizes their parameters select, and
// the documented parameter defaults; then, for every v5 task, what v5 keeps of its v4 twin. What
// is specific to one task (its reward, termination and observation in detail) is in its own file.
#include <doctest/doctest.h>

#include <cmath>
#include <limits>
#include <tuple>
#include <string>
#include <utility>
#include <vector>

#include "envs/registry.hpp"
#include "envs/task_checks.hpp"

using namespace curio;
using namespace curio::test;

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

struct Facts {
  const char* id;
  int obs_dim, act_dim, max_episode_steps, frame_skip;
  double dt;
  float act_bound;  // actions lie in [-act_bound, act_bound] in every dimension
  std::vector<std::pair<std::vector<std::string>, int>> obs_with = {};  // parameters -> obs_dim
  std::vector<std::pair<const char*, double>> params = {};              // documented defaults
};

const char* const kX = "exclude_current_positions_from_observation=0";

const std::vector<Facts>& gym_facts() {
  static const std::vector<Facts> facts = {
      {"HalfCheetah-v4", 17, 6, 1000, 5, 0.05, 1.f, {{{kX}, 18}}},
      {"HalfCheetah-v5", 17, 6, 1000, 5, 0.05, 1.f, {{{kX}, 18}}},
      {"Hopper-v4", 11, 3, 1000, 4, 0.008, 1.f, {{{kX}, 12}},
       {{"forward_reward_weight", 1.0}, {"ctrl_cost_weight", 1e-3}, {"healthy_reward", 1.0},
        {"terminate_when_unhealthy", 1.0}, {"healthy_state_range_low", -100.0}, {"healthy_state_range_high", 100.0},
        {"healthy_z_range_low", 0.7}, {"healthy_z_range_high", kInf}, {"healthy_angle_range_low", -0.2},
        {"healthy_angle_range_high", 0.2}, {"reset_noise_scale", 5e-3}, {"exclude_current_positions_from_observation", 1.0}}},
      {"Hopper-v5", 11, 3, 1000, 4, 0.008, 1.f, {{{kX}, 12}}},
      {"Walker2d-v4", 17, 6, 1000, 4, 0.008, 1.f, {{{kX}, 18}},
       {{"forward_reward_weight", 1.0}, {"ctrl_cost_weight", 1e-3}, {"healthy_reward", 1.0},
        {"terminate_when_unhealthy", 1.0}, {"healthy_z_range_low", 0.8}, {"healthy_z_range_high", 2.0},
        {"healthy_angle_range_low", -1.0}, {"healthy_angle_range_high", 1.0}, {"reset_noise_scale", 5e-3}}},
      {"Walker2d-v5", 17, 6, 1000, 4, 0.008, 1.f, {{{kX}, 18}}},
      {"Swimmer-v4", 8, 2, 1000, 4, 0.04, 1.f, {{{kX}, 10}},
       {{"forward_reward_weight", 1.0}, {"ctrl_cost_weight", 1e-4}, {"reset_noise_scale", 0.1},
        {"exclude_current_positions_from_observation", 1.0}}},
      {"Swimmer-v5", 8, 2, 1000, 4, 0.04, 1.f, {{{kX}, 10}}},
      {"Ant-v4", 27, 8, 1000, 5, 0.05, 1.f,
       {{{"use_contact_forces=1"}, 111}, {{kX}, 29}, {{"use_contact_forces=1", kX}, 113}},
       {{"ctrl_cost_weight", 0.5}, {"use_contact_forces", 0}, {"contact_cost_weight", 5e-4}, {"healthy_reward", 1.0},
        {"terminate_when_unhealthy", 1}, {"healthy_z_range_low", 0.2}, {"healthy_z_range_high", 1.0},
        {"contact_force_range_low", -1.0}, {"contact_force_range_high", 1.0}, {"reset_noise_scale", 0.1},
        {"exclude_current_positions_from_observation", 1}, {"max_episode_steps", 1000}}},
      {"Ant-v5", 105, 8, 1000, 5, 0.05, 1.f,
       {{{kX}, 107}, {{"include_cfrc_ext_in_observation=0"}, 27}, {{"include_cfrc_ext_in_observation=0", kX}, 29}},
       {{"forward_reward_weight", 1.0}, {"ctrl_cost_weight", 0.5}, {"contact_cost_weight", 5e-4}, {"healthy_reward", 1.0},
        {"main_body", 1}, {"terminate_when_unhealthy", 1}, {"healthy_z_range_low", 0.2}, {"healthy_z_range_high", 1.0},
        {"contact_force_range_low", -1.0}, {"contact_force_range_high", 1.0}, {"reset_noise_scale", 0.1},
        {"exclude_current_positions_from_observation", 1}, {"include_cfrc_ext_in_observation", 1},
        {"max_episode_steps", 1000}}},
      {"Humanoid-v4", 376, 17, 1000, 5, 0.015, 0.4f, {{{kX}, 378}},
       {{"forward_reward_weight", 1.25}, {"ctrl_cost_weight", 0.1}, {"healthy_reward", 5.0}, {"terminate_when_unhealthy", 1},
        {"healthy_z_range_low", 1.0}, {"healthy_z_range_high", 2.0}, {"reset_noise_scale", 1e-2},
        {"exclude_current_positions_from_observation", 1}, {"max_episode_steps", 1000}}},
      {"Humanoid-v5", 348, 17, 1000, 5, 0.015, 0.4f,
       {{{kX}, 350},
        {{"include_cinert_in_observation=0", "include_cvel_in_observation=0", "include_qfrc_actuator_in_observation=0",
          "include_cfrc_ext_in_observation=0"},
         45},
        {{"include_cinert_in_observation=0"}, 348 - 130},
        {{"include_cvel_in_observation=0"}, 348 - 78},
        {{"include_qfrc_actuator_in_observation=0"}, 348 - 17},
        {{"include_cfrc_ext_in_observation=0"}, 348 - 78}},
       {{"forward_reward_weight", 1.25}, {"ctrl_cost_weight", 0.1}, {"contact_cost_weight", 5e-7},
        {"contact_cost_range_low", -kInf}, {"contact_cost_range_high", 10.0}, {"healthy_reward", 5.0},
        {"terminate_when_unhealthy", 1}, {"healthy_z_range_low", 1.0}, {"healthy_z_range_high", 2.0},
        {"reset_noise_scale", 1e-2}, {"exclude_current_positions_from_observation", 1},
        {"include_cinert_in_observation", 1}, {"include_cvel_in_observation", 1},
        {"include_qfrc_actuator_in_observation", 1}, {"include_cfrc_ext_in_observation", 1}, {"max_episode_steps", 1000}}},
      {"InvertedPendulum-v4", 4, 1, 1000, 2, 0.04, 3.f, {}, {{"reset_noise_scale", 0.01}}},
      {"InvertedPendulum-v5", 4, 1, 1000, 2, 0.04, 3.f, {}, {{"reset_noise_scale", 0.01}}},
      {"InvertedDoublePendulum-v4", 11, 1, 1000, 5, 0.05, 1.f},
      {"InvertedDoublePendulum-v5", 9, 1, 1000, 5, 0.05, 1.f, {}, {{"healthy_reward", 10.0}, {"reset_noise_scale", 0.1}}},
      {"Reacher-v4", 11, 2, 50, 2, 0.02, 1.f},
      // reward_control_weight: the code's default (the docstring's 0.1 is wrong)
      {"Reacher-v5", 10, 2, 50, 2, 0.02, 1.f, {}, {{"reward_dist_weight", 1.0}, {"reward_control_weight", 1.0}}},
      {"Pusher-v4", 23, 7, 100, 5, 0.05, 2.f},
      {"Pusher-v5", 23, 7, 100, 5, 0.05, 2.f, {},
       {{"reward_near_weight", 0.5}, {"reward_dist_weight", 1.0}, {"reward_control_weight", 0.1}}},
  };
  return facts;
}

// the compiled model's sizes and options (docs/tasks.md, each task's section)
struct ModelFacts {
  int nq, nv, nu, nbody;
  double timestep;
  int integrator;  // mjINT_*
  double gravity_z;
};

const std::vector<std::pair<const char*, ModelFacts>>& model_facts() {
  static const std::vector<std::pair<const char*, ModelFacts>> facts = {
      {"Ant-v4", {15, 14, 8, 14, 0.01, mjINT_RK4, -9.81}},
      {"HalfCheetah-v4", {9, 9, 6, 8, 0.01, mjINT_EULER, -9.81}},
      {"Hopper-v4", {6, 6, 3, 5, 0.002, mjINT_RK4, -9.81}},
      {"Humanoid-v4", {24, 23, 17, 14, 0.003, mjINT_RK4, -9.81}},
      {"InvertedDoublePendulum-v4", {3, 3, 1, 4, 0.01, mjINT_RK4, -9.81}},
      {"InvertedPendulum-v4", {2, 2, 1, 3, 0.02, mjINT_RK4, -9.81}},
      {"Pusher-v4", {11, 11, 7, 13, 0.01, mjINT_EULER, 0.0}},
      {"Reacher-v4", {4, 4, 2, 5, 0.01, mjINT_RK4, -9.81}},
      {"Swimmer-v4", {5, 5, 2, 4, 0.01, mjINT_RK4, -9.81}},
      {"Walker2d-v4", {9, 9, 6, 8, 0.002, mjINT_RK4, -9.81}},
  };
  return facts;
}

}  // namespace

TEST_CASE("Gymnasium tasks: the compiled models' sizes, timestep, integrator and gravity") {
  for (const auto& [id, f] : model_facts()) {
    CAPTURE(id);
    auto task = make_task(id);
    const mjModel* m = task->model();
    CHECK(m->nq == f.nq);
    CHECK(m->nv == f.nv);
    CHECK(m->nu == f.nu);
    CHECK(m->nbody == f.nbody);
    CHECK(m->opt.timestep == f.timestep);
    CHECK(m->opt.integrator == f.integrator);
    CHECK(m->opt.gravity[2] == doctest::Approx(f.gravity_z));
  }
}

TEST_CASE("Gymnasium tasks: dimensions, bounds, limits, control steps and parameter defaults") {
  for (const Facts& f : gym_facts()) {
    CAPTURE(f.id);
    auto task = make_task(f.id);
    const TaskInfo& ti = task->info();
    CHECK(ti.id == f.id);
    CHECK(ti.obs_dim == f.obs_dim);
    CHECK(ti.act_dim == f.act_dim);
    CHECK(ti.max_episode_steps == f.max_episode_steps);
    CHECK(ti.frame_skip == f.frame_skip);
    CHECK(ti.dt == doctest::Approx(f.dt));
    REQUIRE(ti.act_low.size() == static_cast<size_t>(f.act_dim));
    for (int j = 0; j < f.act_dim; ++j) {
      CHECK(ti.act_low[j] == -f.act_bound);
      CHECK(ti.act_high[j] == f.act_bound);
    }
    for (const auto& [overrides, obs_dim] : f.obs_with) {
      CAPTURE(overrides.front());
      CHECK(make_task(f.id, overrides)->info().obs_dim == obs_dim);
    }
    const ParamSet& p = task->params();
    for (const auto& [name, value] : f.params) {
      CAPTURE(name);
      CHECK(p.get(name) == value);
    }
  }
}

TEST_CASE("Gymnasium classic control: dimensions, bounds and limits") {
  // (id, obs_dim, act_dim, max_episode_steps, action bound)
  const std::tuple<const char*, int, int, int, float> cases[] = {{"MountainCarContinuous-v0", 2, 1, 999, 1.f},
                                                                 {"Pendulum-v1", 3, 1, 200, 2.f}};
  for (const auto& [id, obs, act, steps, bound] : cases) {
    CAPTURE(id);
    const TaskInfo ti = make_task(id)->info();
    CHECK(ti.obs_dim == obs);
    CHECK(ti.act_dim == act);
    CHECK(ti.max_episode_steps == steps);
    CHECK(ti.act_low[0] == -bound);
    CHECK(ti.act_high[0] == bound);
  }
}

TEST_CASE("Gymnasium tasks: every parameter is documented on one line") {
  for (const Facts& f : gym_facts()) {
    CAPTURE(f.id);
    auto task = make_task(f.id);  // alive while its parameters are read
    for (const auto& d : task->params().defs()) {
      CAPTURE(d.name);
      CHECK_FALSE(d.doc.empty());
      CHECK(d.doc.find('\n') == std::string::npos);
    }
  }
}

TEST_CASE("Gymnasium v5 tasks: v4's control step, frame_skip a parameter, v4's defaults kept") {
  for (const Facts& f : gym_facts()) {
    const std::string id = f.id;
    if (!id.ends_with("-v5")) continue;
    CAPTURE(id);
    auto task = make_task(id);
    auto v4 = make_task(id.substr(0, id.size() - 1) + "4");
    const ParamSet& p = task->params();
    CHECK(task->info().dt == v4->info().dt);
    CHECK(p.get("frame_skip") == f.frame_skip);
    CHECK_FALSE(v4->params().has("frame_skip"));
    // another frame skip scales the control step: dt = timestep x frame_skip
    const int k = f.frame_skip == 1 ? 2 : f.frame_skip - 1;
    CHECK(make_task(id, {"frame_skip=" + std::to_string(k)})->info().dt == doctest::Approx(f.dt / f.frame_skip * k));
    // v4's parameters with v4's defaults, except those v5 dropped or changed (Ant, Humanoid)
    if (id == "Ant-v5" || id == "Humanoid-v5") continue;
    for (const auto& d : v4->params().defs()) {
      CAPTURE(d.name);
      CHECK(p.get(d.name) == d.value);
    }
    CHECK(p.defs().size() == v4->params().defs().size() + 1);
  }
}

TEST_CASE("Gymnasium v5 tasks: the same MuJoCo model as v4 where v5 did not change it") {
  // (Walker2d-v5 changes one foot's friction: walker2d_test.cpp; Pusher-v5 its own model)
  for (const char* id : {"HalfCheetah", "Hopper", "Swimmer", "Ant", "Humanoid", "InvertedPendulum", "InvertedDoublePendulum",
                         "Reacher"}) {
    CAPTURE(id);
    check_same_model(make_task(std::string(id) + "-v4")->model(), make_task(std::string(id) + "-v5")->model());
  }
}

TEST_CASE("Gymnasium tasks: a thousand steps of random actions on four envs stay numerically sound") {
  for (const Facts& f : gym_facts()) {
    CAPTURE(f.id);
    auto task = make_task(f.id);
    EnvPool pool(task, {.n_env = 4, .n_threads = 1, .seed = 7});
    pool.reset();
    const auto acts = random_actions(task->info(), 4 * 1000, 8);
    const size_t row = static_cast<size_t>(4 * f.act_dim);
    for (int t = 0; t < 1000; ++t) pool.step({acts.data() + static_cast<size_t>(t) * row, row});
    CHECK(pool.unstable_count() == 0);
  }
}

TEST_CASE("Gymnasium tasks: Gymnasium's reset noise, qpos += U[-s, s], qvel += U[-s, s] or s N(0, 1)") {
  // (id, s, qvel uniform); Ant and Humanoid (free joints) and the tasks with reset rules of their
  // own are checked in their files
  const std::tuple<const char*, double, bool> cases[] = {
      {"HalfCheetah-v4", 0.1, false}, {"Hopper-v4", 0.005, true}, {"Walker2d-v4", 0.005, true},
      {"Swimmer-v4", 0.1, true},      {"InvertedPendulum-v4", 0.01, true}, {"InvertedDoublePendulum-v4", 0.1, false}};
  for (const auto& [id, s, uniform] : cases) {
    CAPTURE(id);
    auto task = make_task(id);
    const mjModel* m = task->model();
    EnvPool pool(task, {.n_env = 4, .n_threads = 1, .seed = 1});
    pool.reset();
    for (int e = 0; e < 4; ++e) {
      const SlotRecord r = pool.save_slot(e);
      for (int i = 0; i < m->nq; ++i) {
        CHECK(std::abs(r.mj_state[1 + i] - m->qpos0[i]) <= s);
        CHECK(r.mj_state[1 + i] != m->qpos0[i]);
      }
      for (int i = 0; i < m->nv; ++i) {
        if (uniform) CHECK(std::abs(r.mj_state[1 + m->nq + i]) <= s);
        CHECK(r.mj_state[1 + m->nq + i] != 0.0);
      }
    }
  }
}
