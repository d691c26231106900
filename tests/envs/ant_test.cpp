// Ant-v4: dimensions, compiled model facts (docs/tasks.md §5), reward / termination / observation against
// a replica stepped by the test, reset noise, state completeness, time limit, random-action stability.
#include <doctest/doctest.h>

#include <cmath>

#include "envs/task_checks.hpp"

using namespace curio;
using namespace curio::test;

namespace {

struct AntRun {
  int steps = 0;           // steps compared
  int unhealthy = 0;       // steps that ended unhealthy
  bool terminated = false; // the run ended with a termination
  int clipped = 0;         // contact-force entries at a clip bound (contact observation only)
  int nonzero_force = 0;   // non-zero contact-force entries
};

// step a pool and a replica with the same actions and compare every output with the formulas of
// docs/tasks.md §5, parameters read from the task; stops at the first termination
AntRun compare_with_replica(const std::vector<std::string>& overrides, int n_steps, std::uint64_t seed) {
  auto task = make_task("Ant-v4", overrides);
  const TaskInfo& ti = task->info();
  const ParamSet& p = task->params();
  const bool contact = p.flag("use_contact_forces");
  const bool exclude = p.flag("exclude_current_positions_from_observation");
  const bool terminate = p.flag("terminate_when_unhealthy");
  const double flo = p.get("contact_force_range_low"), fhi = p.get("contact_force_range_high");
  const double zlo = p.get("healthy_z_range_low"), zhi = p.get("healthy_z_range_high");
  EnvPool pool(task, {.n_env = 1, .n_threads = 1, .seed = seed});
  pool.reset();
  Replica rep(*task);
  const SlotRecord start = pool.save_slot(0);
  rep.load(start);
  // as EnvPool::load_slot does: mj_forward overwrote qacc_warmstart, restore the record's
  mj_state_load(rep.m, rep.d.get(), start.mj_state);
  const mjModel* m = rep.m;
  const int torso = mj_name2id(m, mjOBJ_BODY, "torso");
  REQUIRE(torso == 1);
  const auto acts = random_actions(ti, n_steps, seed + 100, 1.5);  // beyond the bounds: costs on raw
  AntRun run;
  for (int t = 0; t < n_steps; ++t) {
    const auto a = row(acts, t, ti.act_dim);
    const double x_before = rep.d->xpos[3 * torso];
    rep.step(a, contact);
    const mjData* d = rep.d.get();
    // hand computation
    const double x_velocity = (d->xpos[3 * torso] - x_before) / ti.dt;
    bool healthy = zlo <= d->qpos[2] && d->qpos[2] <= zhi;
    for (int i = 0; i < m->nq; ++i) healthy = healthy && std::isfinite(d->qpos[i]);
    for (int i = 0; i < m->nv; ++i) healthy = healthy && std::isfinite(d->qvel[i]);
    const double healthy_reward = (healthy || terminate) ? p.get("healthy_reward") : 0.0;
    std::vector<double> forces;
    double contact_sq = 0;
    if (contact)
      for (int i = 0; i < 6 * m->nbody; ++i) {
        const double f = std::min(fhi, std::max(flo, d->cfrc_ext[i]));
        forces.push_back(f);
        contact_sq += f * f;
        run.clipped += (f == flo || f == fhi);
        run.nonzero_force += (f != 0);
      }
    double costs = p.get("ctrl_cost_weight") * sumsq(a);
    if (contact) costs += p.get("contact_cost_weight") * contact_sq;
    const double expected = (x_velocity + healthy_reward) - costs;
    const bool expect_terminated = terminate && !healthy;
    const Batch& b = pool.step(a);
    CAPTURE(t);
    CHECK(b.reward[0] == static_cast<float>(expected));
    CHECK(b.terminated[0] == expect_terminated);
    CHECK(b.unstable[0] == 0);
    // the observation of this step (the final one if the episode ended here)
    const auto obs = expect_terminated ? b.final_obs_row(0) : b.obs_row(0);
    REQUIRE(obs.size() == static_cast<size_t>(ti.obs_dim));
    int k = 0;
    for (int i = exclude ? 2 : 0; i < 15; ++i) CHECK(obs[k++] == static_cast<float>(d->qpos[i]));
    for (int i = 0; i < 14; ++i) CHECK(obs[k++] == static_cast<float>(d->qvel[i]));
    for (double f : forces) CHECK(obs[k++] == static_cast<float>(f));
    CHECK(k == ti.obs_dim);
    run.steps += 1;
    run.unhealthy += !healthy;
    if (expect_terminated) {
      run.terminated = true;
      break;
    }
  }
  return run;
}

}  // namespace

TEST_CASE("Ant-v4: parameter ranges are checked") {
  CHECK_THROWS(make_task("Ant-v4", {"healthy_z_range_low=2"}));
}

TEST_CASE("Ant-v4: compiled model facts equal docs/tasks.md") {
  auto task = make_task("Ant-v4");
  const mjModel* m = task->model();
  CHECK(m->opt.solver == mjSOL_NEWTON);
  CHECK(m->opt.iterations == 100);
  // initial state: torso at z 0.75 with the unit quaternion, all hinges 0
  const double qpos0[15] = {0, 0, .75, 1, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0};
  for (int i = 0; i < 15; ++i) CHECK(m->qpos0[i] == qpos0[i]);
  // masses (density 5): torso sphere, then per leg hip link, aux, ankle body
  const double pi = 3.141592653589793;
  CHECK(m->body_mass[1] == doctest::Approx(5 * 4.0 / 3.0 * pi * .25 * .25 * .25).epsilon(1e-12));
  CHECK(m->body_mass[1] == doctest::Approx(0.327).epsilon(1e-3));
  const char* hip_links[] = {"front_left_leg", "front_right_leg", "back_leg", "right_back_leg"};
  double total = m->body_mass[1];
  for (int leg = 0; leg < 4; ++leg) {
    CAPTURE(leg);
    const int hl = mj_name2id(m, mjOBJ_BODY, hip_links[leg]);
    const int aux = mj_name2id(m, mjOBJ_BODY, ("aux_" + std::to_string(leg + 1)).c_str());
    REQUIRE(hl == 2 + 3 * leg);
    REQUIRE(aux == hl + 1);
    CHECK(m->body_parentid[aux + 1] == aux);
    CHECK(m->body_mass[hl] == doctest::Approx(0.0392).epsilon(1e-3));
    CHECK(m->body_mass[aux] == doctest::Approx(0.0392).epsilon(1e-3));
    CHECK(m->body_mass[aux + 1] == doctest::Approx(0.0676).epsilon(1e-3));
    // capsule volume pi r^2 L + 4/3 pi r^3 at density 5 (link length 0.2 sqrt2, ankle 0.4 sqrt2)
    const double r = .08;
    CHECK(m->body_mass[hl] == doctest::Approx(5 * (pi * r * r * .2 * std::sqrt(2.0) + 4.0 / 3.0 * pi * r * r * r)));
    CHECK(m->body_mass[aux + 1] == doctest::Approx(5 * (pi * r * r * .4 * std::sqrt(2.0) + 4.0 / 3.0 * pi * r * r * r)));
    total += m->body_mass[hl] + m->body_mass[aux] + m->body_mass[aux + 1];
  }
  CHECK(total == doctest::Approx(0.911).epsilon(1e-3));
  // joints: free root (armature 0, damping 0), hinges limited, armature 1, damping 1
  CHECK(m->jnt_type[0] == mjJNT_FREE);
  CHECK(m->jnt_limited[0] == 0);
  for (int k = 0; k < 6; ++k) {
    CHECK(m->dof_armature[k] == 0);
    CHECK(m->dof_damping[k] == 0);
  }
  const double deg = pi / 180;
  const double ankle_axes[4][2] = {{-1, 1}, {1, 1}, {-1, 1}, {1, 1}};
  const double ankle_ranges[4][2] = {{30, 70}, {-70, -30}, {-70, -30}, {30, 70}};
  for (int leg = 1; leg <= 4; ++leg) {
    CAPTURE(leg);
    const int hip = mj_name2id(m, mjOBJ_JOINT, ("hip_" + std::to_string(leg)).c_str());
    const int ankle = mj_name2id(m, mjOBJ_JOINT, ("ankle_" + std::to_string(leg)).c_str());
    REQUIRE(hip >= 0);
    REQUIRE(ankle >= 0);
    // qpos order: x y z qw qx qy qz hip_1 ankle_1 ... hip_4 ankle_4
    CHECK(m->jnt_qposadr[hip] == 7 + 2 * (leg - 1));
    CHECK(m->jnt_qposadr[ankle] == 8 + 2 * (leg - 1));
    CHECK(m->jnt_range[2 * hip] == doctest::Approx(-30 * deg));
    CHECK(m->jnt_range[2 * hip + 1] == doctest::Approx(30 * deg));
    CHECK(m->jnt_range[2 * ankle] == doctest::Approx(ankle_ranges[leg - 1][0] * deg));
    CHECK(m->jnt_range[2 * ankle + 1] == doctest::Approx(ankle_ranges[leg - 1][1] * deg));
    CHECK(m->jnt_axis[3 * hip + 2] == 1);
    CHECK(m->jnt_axis[3 * ankle] == doctest::Approx(ankle_axes[leg - 1][0] / std::sqrt(2.0)));
    CHECK(m->jnt_axis[3 * ankle + 1] == doctest::Approx(ankle_axes[leg - 1][1] / std::sqrt(2.0)));
    CHECK(m->jnt_axis[3 * ankle + 2] == 0);
    for (int j : {hip, ankle}) {
      CHECK(m->jnt_limited[j] == 1);
      CHECK(m->dof_armature[m->jnt_dofadr[j]] == 1);
      CHECK(m->dof_damping[m->jnt_dofadr[j]] == 1);
      CHECK(m->jnt_stiffness[j] == 0);
    }
  }
  // actuator order differs from qpos order: hip_4, ankle_4, hip_1, ankle_1, ..., all gear 150
  const char* act_joints[] = {"hip_4", "ankle_4", "hip_1", "ankle_1", "hip_2", "ankle_2", "hip_3", "ankle_3"};
  for (int j = 0; j < 8; ++j) {
    CAPTURE(j);
    CHECK(m->actuator_trntype[j] == mjTRN_JOINT);
    CHECK(std::string(mj_id2name(m, mjOBJ_JOINT, m->actuator_trnid[2 * j])) == act_joints[j]);
    CHECK(m->actuator_gear[6 * j] == 150);
    CHECK(m->actuator_ctrllimited[j] == 1);
    CHECK(m->actuator_ctrlrange[2 * j] == -1);
    CHECK(m->actuator_ctrlrange[2 * j + 1] == 1);
  }
  // geoms: floor conaffinity 1; robot contype 1, conaffinity 0; all condim 3, friction (1, .5, .5), margin .01
  const int floor = mj_name2id(m, mjOBJ_GEOM, "floor");
  REQUIRE(floor == 0);
  CHECK(m->geom_type[floor] == mjGEOM_PLANE);
  CHECK(m->ngeom == 14);
  for (int g = 0; g < m->ngeom; ++g) {
    CAPTURE(g);
    CHECK(m->geom_contype[g] == 1);
    CHECK(m->geom_conaffinity[g] == (g == floor ? 1 : 0));
    CHECK(m->geom_condim[g] == 3);
    CHECK(m->geom_friction[3 * g] == 1);
    CHECK(m->geom_friction[3 * g + 1] == .5);
    CHECK(m->geom_friction[3 * g + 2] == .5);
    CHECK(m->geom_margin[g] == .01);
    if (g != floor) CHECK(m->geom_size[3 * g] == (g == 1 ? .25 : .08));
  }
}

TEST_CASE("Ant-v4: reward, termination and observation equal a hand computation from mjData") {
  SUBCASE("default 27-dim observation") {
    const AntRun r = compare_with_replica({}, 80, 9);
    CHECK(r.steps >= 1);
  }
  SUBCASE("positions kept (29 dims), other weights") {
    const AntRun r = compare_with_replica(
        {"exclude_current_positions_from_observation=0", "ctrl_cost_weight=0.2", "healthy_reward=2.5"}, 60, 5);
    CHECK(r.steps >= 1);
  }
  SUBCASE("contact forces: 111-dim observation and contact cost") {
    const AntRun r = compare_with_replica({"use_contact_forces=1"}, 80, 9);
    CHECK(r.steps >= 10);
    // the feet touch the floor: forces are non-zero and the +-1 clip is exercised
    CHECK(r.nonzero_force > 0);
    CHECK(r.clipped > 0);
  }
  SUBCASE("contact forces with a wider clip range and another weight") {
    const AntRun r = compare_with_replica(
        {"use_contact_forces=1", "contact_force_range_low=-5", "contact_force_range_high=3", "contact_cost_weight=0.01",
         "exclude_current_positions_from_observation=0"},
        60, 11);
    CHECK(r.nonzero_force > 0);
  }
  SUBCASE("terminating case: the v4 quirk pays the healthy reward on the terminal step") {
    // from z = 0.75 the torso settles lower, leaving [0.7, 1.0] within a few steps
    const AntRun r = compare_with_replica({"healthy_z_range_low=0.7", "reset_noise_scale=0"}, 200, 3);
    CHECK(r.terminated);
    CHECK(r.unhealthy == 1);
    CHECK(r.steps < 200);
  }
  SUBCASE("terminate_when_unhealthy=0: no termination, no healthy reward while unhealthy") {
    const AntRun r =
        compare_with_replica({"healthy_z_range_low=0.7", "reset_noise_scale=0", "terminate_when_unhealthy=0"}, 200, 3);
    CHECK_FALSE(r.terminated);
    CHECK(r.steps == 200);
    CHECK(r.unhealthy > 0);
  }
}

TEST_CASE("Ant-v4: reset noise, deterministic centre, state completeness, time limit") {
  auto base_task = make_task("Ant-v4");
  const mjModel* m = base_task->model();
  // default noise: qpos += U[-0.1, 0.1] on all 15 (quaternion too), qvel += 0.1 N(0, 1), drawn from
  // env e's reset stream; the reset's mj_forward then normalises the quaternion in place (MuJoCo
  // 2.2.2 does so in mj_kinematics, for Gymnasium too), so the stored state is rebuilt the same way
  auto noisy = make_task("Ant-v4");
  EnvPool pool(noisy, {.n_env = 8, .n_threads = 1, .seed = 1});
  pool.reset();
  double sum = 0, sum_sq = 0;
  int n = 0;
  MjDataPtr ref(mj_makeData(m));
  for (int e = 0; e < 8; ++e) {
    CAPTURE(e);
    const SlotRecord s = pool.save_slot(e);
    Rng rng(1, StreamPurpose::kEnvReset, static_cast<std::uint64_t>(e));
    mjData* d = ref.get();
    mj_resetData(m, d);
    for (int i = 0; i < m->nq; ++i) {
      const double u = rng.uniform(-0.1, 0.1);
      CHECK(std::abs(u) <= 0.1);
      CHECK(u != 0.0);
      d->qpos[i] += u;
    }
    for (int i = 0; i < m->nv; ++i) {
      const double v = 0.1 * rng.normal();
      d->qvel[i] += v;
      sum += v;
      sum_sq += v * v;
      ++n;
    }
    mj_forward(m, d);
    for (int i = 0; i < m->nq; ++i) CHECK(s.mj_state[1 + i] == d->qpos[i]);
    for (int i = 0; i < m->nv; ++i) CHECK(s.mj_state[1 + m->nq + i] == d->qvel[i]);
    // positions and hinge angles within +-0.1 of qpos0, the quaternion perturbed (then unit)
    for (int i : {0, 1, 2, 7, 8, 9, 10, 11, 12, 13, 14}) CHECK(std::abs(s.mj_state[1 + i] - m->qpos0[i]) <= 0.1);
    for (int i = 3; i < 7; ++i) CHECK(s.mj_state[1 + i] != m->qpos0[i]);
    const double* q = &s.mj_state[1 + 3];
    CHECK(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3] == doctest::Approx(1.0).epsilon(1e-12));
    // the reset observation is qpos[2:] and qvel of that state
    const auto obs = pool.batch().obs_row(e);
    for (int i = 2; i < m->nq; ++i) CHECK(obs[i - 2] == static_cast<float>(s.mj_state[1 + i]));
    for (int i = 0; i < m->nv; ++i) CHECK(obs[13 + i] == static_cast<float>(s.mj_state[1 + m->nq + i]));
  }
  const double mean = sum / n, sd = std::sqrt(sum_sq / n - mean * mean);
  CHECK(std::abs(mean) < 0.05);
  CHECK(sd == doctest::Approx(0.1).epsilon(0.3));
  check_state_completeness("Ant-v4", {"use_contact_forces=1"});
  check_time_limit("Ant-v4", 1000, {"terminate_when_unhealthy=0"});
  check_time_limit("Ant-v4", 37, {"max_episode_steps=37", "use_contact_forces=1"});
}

TEST_CASE("Ant-v4: random actions run stably; episodes end at plausible times") {
  for (int contact = 0; contact <= 1; ++contact) {
    CAPTURE(contact);
    auto task = make_task("Ant-v4", {"use_contact_forces=" + std::to_string(contact)});
    const TaskInfo& ti = task->info();
    const int n_env = 4, n_steps = 1500;
    EnvPool pool(task, {.n_env = n_env, .n_threads = 2, .seed = 21});
    pool.reset();
    Rng rng(5, StreamPurpose::kEnvSample, 0);
    std::vector<float> a(static_cast<size_t>(n_env) * ti.act_dim);
    int terminated = 0, truncated = 0, min_len = 1 << 30;
    for (int t = 0; t < n_steps; ++t) {
      for (auto& v : a) v = static_cast<float>(rng.uniform(-1, 1));
      const Batch& b = pool.step(a);
      for (int e = 0; e < n_env; ++e) {
        CHECK(std::isfinite(b.reward[e]));
        if (b.terminated[e]) {
          ++terminated;
          min_len = std::min(min_len, b.episode_length[e]);
          // terminated only when the torso left [0.2, 1.0]: z is the first observation entry
          const float z = b.final_obs_row(e)[0];
          CHECK((z < 0.2f || z > 1.0f));
        }
        if (b.truncated[e]) {
          ++truncated;
          CHECK(b.episode_length[e] == 1000);
        }
      }
    }
    MESSAGE("Ant-v4 random actions, contact forces " << contact << ": " << n_env * n_steps << " steps, "
            << terminated << " terminated (shortest " << (terminated ? min_len : 0) << " steps), " << truncated
            << " truncated at 1000");
    CHECK(pool.unstable_count() == 0);
    // a random ant often bounces above z = 1.0 within tens to hundreds of steps (measured: median 72
    // steps over 263 episodes, all terminations from z > 1); some episodes reach the limit
    CHECK(truncated >= 1);
    if (terminated) CHECK(min_len >= 2);
  }
}

// ---- Ant-v5 (docs/tasks.md §5.1): clipped cfrc_ext of bodies 1..13 observed (105), the contact cost
// always charged, forward_reward_weight and main_body, the healthy reward only while healthy,
// frame_skip a parameter

namespace {

// step a v5 pool and a replica with the same actions and compare every output with the formulas of
// docs/tasks.md §5.1, parameters read from the task; stops at the first termination
AntRun compare_v5_with_replica(const std::vector<std::string>& overrides, int n_steps, std::uint64_t seed) {
  auto task = make_task("Ant-v5", overrides);
  const TaskInfo& ti = task->info();
  const ParamSet& p = task->params();
  const bool observe_forces = p.flag("include_cfrc_ext_in_observation");
  const bool exclude = p.flag("exclude_current_positions_from_observation");
  const bool terminate = p.flag("terminate_when_unhealthy");
  const double flo = p.get("contact_force_range_low"), fhi = p.get("contact_force_range_high");
  const double zlo = p.get("healthy_z_range_low"), zhi = p.get("healthy_z_range_high");
  const int body = static_cast<int>(p.get("main_body"));
  EnvPool pool(task, {.n_env = 1, .n_threads = 1, .seed = seed});
  pool.reset();
  Replica rep(*task);
  const SlotRecord start = pool.save_slot(0);
  rep.load(start);
  const mjModel* m = rep.m;
  const auto acts = random_actions(ti, n_steps, seed + 100, 1.5);
  AntRun run;
  for (int t = 0; t < n_steps; ++t) {
    const auto a = row(acts, t, ti.act_dim);
    const double x_before = rep.d->xpos[3 * body];
    rep.step(a, /*rne_post=*/true);  // Gymnasium calls mj_rnePostConstraint after every frame skip
    const mjData* d = rep.d.get();
    const double x_velocity = (d->xpos[3 * body] - x_before) / ti.dt;
    bool healthy = zlo <= d->qpos[2] && d->qpos[2] <= zhi;
    for (int i = 0; i < m->nq; ++i) healthy = healthy && std::isfinite(d->qpos[i]);
    for (int i = 0; i < m->nv; ++i) healthy = healthy && std::isfinite(d->qvel[i]);
    // v5: the bonus only while healthy; the contact cost over all 14 rows of clipped cfrc_ext
    const double healthy_reward = healthy ? p.get("healthy_reward") : 0.0;
    double contact_sq = 0;
    for (int i = 0; i < 6 * m->nbody; ++i) {
      const double f = std::min(fhi, std::max(flo, d->cfrc_ext[i]));
      contact_sq += f * f;
    }
    const double expected = (p.get("forward_reward_weight") * x_velocity + healthy_reward) -
                            (p.get("ctrl_cost_weight") * sumsq(a) + p.get("contact_cost_weight") * contact_sq);
    const bool expect_terminated = terminate && !healthy;
    const Batch& b = pool.step(a);
    CAPTURE(t);
    CHECK(b.reward[0] == static_cast<float>(expected));
    CHECK(b.terminated[0] == expect_terminated);
    CHECK(b.unstable[0] == 0);
    const auto obs = expect_terminated ? b.final_obs_row(0) : b.obs_row(0);
    REQUIRE(obs.size() == static_cast<size_t>(ti.obs_dim));
    int k = 0;
    for (int i = exclude ? 2 : 0; i < 15; ++i) CHECK(obs[k++] == static_cast<float>(d->qpos[i]));
    for (int i = 0; i < 14; ++i) CHECK(obs[k++] == static_cast<float>(d->qvel[i]));
    if (observe_forces)
      for (int i = 6; i < 6 * m->nbody; ++i) {  // bodies 1..13: the world row dropped
        const double f = std::min(fhi, std::max(flo, d->cfrc_ext[i]));
        CHECK(obs[k++] == static_cast<float>(f));
        run.clipped += (f == flo || f == fhi);
        run.nonzero_force += (f != 0);
      }
    CHECK(k == ti.obs_dim);
    for (int i = 0; i < 6; ++i) CHECK(d->cfrc_ext[i] == 0.0);  // the world row the cost includes is 0
    run.steps += 1;
    run.unhealthy += !healthy;
    if (expect_terminated) {
      run.terminated = true;
      break;
    }
  }
  return run;
}

}  // namespace

TEST_CASE("Ant-v5: use_contact_forces is gone, parameter ranges are checked") {
  CHECK_FALSE(make_task("Ant-v5")->params().has("use_contact_forces"));
  CHECK_THROWS(make_task("Ant-v5", {"healthy_z_range_low=2"}));
  CHECK_THROWS(make_task("Ant-v5", {"contact_force_range_low=2"}));
  CHECK_THROWS(make_task("Ant-v5", {"main_body=14"}));
}

TEST_CASE("Ant-v5: reward, termination and observation equal a hand computation from mjData") {
  SUBCASE("defaults: 105-dim observation, contact cost, the clip exercised") {
    const AntRun r = compare_v5_with_replica({}, 80, 9);
    CHECK(r.steps >= 10);
    CHECK(r.nonzero_force > 0);
    CHECK(r.clipped > 0);
  }
  SUBCASE("no cfrc_ext observed (27 dims) but still charged; positions kept; other weights") {
    const AntRun r = compare_v5_with_replica({"include_cfrc_ext_in_observation=0",
                                              "exclude_current_positions_from_observation=0", "forward_reward_weight=2",
                                              "ctrl_cost_weight=0.2", "healthy_reward=2.5"},
                                             60, 5);
    CHECK(r.steps >= 1);
  }
  SUBCASE("a wider clip range, another contact weight, main_body = a hip link") {
    const AntRun r = compare_v5_with_replica({"contact_force_range_low=-5", "contact_force_range_high=3",
                                              "contact_cost_weight=0.01", "main_body=2"},
                                             60, 11);
    CHECK(r.nonzero_force > 0);
  }
  SUBCASE("contact_cost_weight = 0 turns the cost off") {
    const AntRun r = compare_v5_with_replica({"contact_cost_weight=0"}, 40, 7);
    CHECK(r.steps >= 1);
  }
  SUBCASE("terminating case: no healthy reward on the terminal step") {
    const AntRun r = compare_v5_with_replica({"healthy_z_range_low=0.7", "reset_noise_scale=0"}, 200, 3);
    CHECK(r.terminated);
    CHECK(r.unhealthy == 1);
    CHECK(r.steps < 200);
  }
  SUBCASE("terminate_when_unhealthy=0: no termination, no healthy reward while unhealthy") {
    const AntRun r = compare_v5_with_replica(
        {"healthy_z_range_low=0.7", "reset_noise_scale=0", "terminate_when_unhealthy=0"}, 200, 3);
    CHECK_FALSE(r.terminated);
    CHECK(r.steps == 200);
    CHECK(r.unhealthy > 0);
  }
}

TEST_CASE("Ant-v5: v4's physics; the contact terms off, v4's observations and rewards but the terminal bonus") {
  // the defaults (contact forces read every step) against v4's defaults (never read): same physics
  check_same_physics("Ant-v4", "Ant-v5", 150);
  // v5 without the cfrc_ext observation and cost is v4's default task but for the terminal step
  int terminal_steps = 0;
  const int terminations = check_same_physics(
      "Ant-v4", "Ant-v5", 300, {}, {"include_cfrc_ext_in_observation=0", "contact_cost_weight=0"},
      [&](const Batch& b4, const Batch& b5, int e) {
        CHECK(std::ranges::equal(b4.obs_row(e), b5.obs_row(e)));
        if (b4.terminated[e]) {
          ++terminal_steps;
          CHECK(b5.reward[e] == doctest::Approx(b4.reward[e] - 1.0).epsilon(1e-6));
        } else {
          CHECK(b4.reward[e] == b5.reward[e]);
        }
      });
  CHECK(terminations == terminal_steps);
  CHECK(terminations >= 1);
  // v4's contact-force observation (all 14 rows) is v5's with the world row in front
  check_same_physics("Ant-v4", "Ant-v5", 60, {"use_contact_forces=1"}, {}, [](const Batch& b4, const Batch& b5, int e) {
    const auto o4 = b4.terminated[e] ? b4.final_obs_row(e) : b4.obs_row(e);
    const auto o5 = b5.terminated[e] ? b5.final_obs_row(e) : b5.obs_row(e);
    CHECK(std::ranges::equal(o4.first(27), o5.first(27)));
    CHECK(std::ranges::equal(o4.subspan(33), o5.subspan(27)));
    for (int i = 27; i < 33; ++i) CHECK(o4[i] == 0.f);
  });
}

TEST_CASE("Ant-v5: reset, deterministic centre, state completeness, time limit, stability") {
  check_same_reset("Ant-v4", "Ant-v5");
  check_state_completeness("Ant-v5", {"include_cfrc_ext_in_observation=0", "contact_cost_weight=0"});
  check_time_limit("Ant-v5", 1000, {"terminate_when_unhealthy=0"});
}

TEST_CASE("Ant-v5: the reset observation shows zero contact forces, after an auto-reset too") {
  // Gymnasium's reset clears mjData and does not compute cfrc_ext; curio's keeps the last step's
  // cfrc_ext in mjData, which v5 must not observe (v4's observation keeps showing it)
  for (const char* id : {"Ant-v4", "Ant-v5"}) {
    CAPTURE(id);
    const bool v5 = std::string(id) == "Ant-v5";
    auto task = make_task(id, {"max_episode_steps=20", "terminate_when_unhealthy=0",
                               v5 ? "include_cfrc_ext_in_observation=1" : "use_contact_forces=1"});
    const TaskInfo& ti = task->info();
    EnvPool pool(task, {.n_env = 1, .n_threads = 1, .seed = 4});
    const auto contacts = [&](std::span<const float> obs) {
      int nonzero = 0;
      for (int i = 27; i < ti.obs_dim; ++i) nonzero += obs[i] != 0.f;
      return nonzero;
    };
    CHECK(contacts(pool.reset().obs_row(0)) == 0);
    const auto acts = random_actions(ti, 200, 8);
    const size_t first = static_cast<size_t>(27);  // the contact block
    int ends_in_contact = 0;
    for (int t = 0; t < 200; ++t) {
      const Batch& b = pool.step(row(acts, t, ti.act_dim));
      if (!b.done(0)) continue;
      REQUIRE(b.truncated[0] == 1);
      ends_in_contact += contacts(b.final_obs_row(0)) > 0;
      const auto reset_obs = b.obs_row(0), final_obs = b.final_obs_row(0);
      if (v5)
        CHECK(contacts(reset_obs) == 0);
      else  // v4: the previous episode's last contact forces
        CHECK(std::ranges::equal(reset_obs.subspan(first), final_obs.subspan(first)));
    }
    CHECK(ends_in_contact > 0);
  }
}
