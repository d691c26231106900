// Humanoid-v4: dimensions, compiled model facts (docs/tasks.md §6), reward / termination / observation
// against a replica stepped by the test, reset noise, state completeness, time limit, random-action
// stability.
#include <doctest/doctest.h>

#include <cmath>

#include "envs/task_checks.hpp"

using namespace curio;
using namespace curio::test;

namespace {

struct HumanoidRun {
  int steps = 0;            // steps compared
  int unhealthy = 0;        // steps that ended unhealthy
  bool terminated = false;  // the run ended with a termination
  int nonzero_force = 0;    // non-zero cfrc_ext observation entries
};

// x of the mass-weighted mean of xipos over all bodies
double com_x(const mjModel* m, const mjData* d) {
  double s = 0, mass = 0;
  for (int b = 0; b < m->nbody; ++b) mass += m->body_mass[b];
  for (int b = 0; b < m->nbody; ++b) s += m->body_mass[b] * d->xipos[3 * b];
  return s / mass;
}

// step a pool and a replica with the same actions and compare every output with the formulas of
// docs/tasks.md §6, parameters read from the task; stops at the first termination
HumanoidRun compare_with_replica(const std::vector<std::string>& overrides, int n_steps, std::uint64_t seed,
                                 double widen = 1.5) {
  auto task = make_task("Humanoid-v4", overrides);
  const TaskInfo& ti = task->info();
  const ParamSet& p = task->params();
  const bool exclude = p.flag("exclude_current_positions_from_observation");
  const bool terminate = p.flag("terminate_when_unhealthy");
  const double zlo = p.get("healthy_z_range_low"), zhi = p.get("healthy_z_range_high");
  EnvPool pool(task, {.n_env = 1, .n_threads = 1, .seed = seed});
  pool.reset();
  Replica rep(*task);
  const SlotRecord start = pool.save_slot(0);
  rep.load(start);
  // as EnvPool::load_slot does: mj_forward overwrote qacc_warmstart, restore the record's
  mj_state_load(rep.m, rep.d.get(), start.mj_state);
  const mjModel* m = rep.m;
  const auto acts = random_actions(ti, n_steps, seed + 100, widen);
  HumanoidRun run;
  for (int t = 0; t < n_steps; ++t) {
    const auto a = row(acts, t, ti.act_dim);
    const double x_before = com_x(m, rep.d.get());
    rep.step(a, /*rne_post=*/true);
    const mjData* d = rep.d.get();
    // hand computation
    const double x_velocity = (com_x(m, d) - x_before) / ti.dt;
    const bool healthy = zlo < d->qpos[2] && d->qpos[2] < zhi;
    const double healthy_reward = (healthy || terminate) ? p.get("healthy_reward") : 0.0;
    const double expected =
        (p.get("forward_reward_weight") * x_velocity + healthy_reward) - p.get("ctrl_cost_weight") * sumsq(a);
    const bool expect_terminated = terminate && !healthy;
    const Batch& b = pool.step(a);
    CAPTURE(t);
    CHECK(b.reward[0] == static_cast<float>(expected));
    CHECK(b.terminated[0] == expect_terminated);
    CHECK(b.unstable[0] == 0);
    const auto obs = expect_terminated ? b.final_obs_row(0) : b.obs_row(0);
    REQUIRE(obs.size() == static_cast<size_t>(ti.obs_dim));
    int k = 0;
    for (int i = exclude ? 2 : 0; i < 24; ++i) CHECK(obs[k++] == static_cast<float>(d->qpos[i]));
    for (int i = 0; i < 23; ++i) CHECK(obs[k++] == static_cast<float>(d->qvel[i]));
    for (int i = 0; i < 140; ++i) CHECK(obs[k++] == static_cast<float>(d->cinert[i]));
    for (int i = 0; i < 84; ++i) CHECK(obs[k++] == static_cast<float>(d->cvel[i]));
    for (int i = 0; i < 23; ++i) CHECK(obs[k++] == static_cast<float>(d->qfrc_actuator[i]));
    for (int i = 0; i < 84; ++i) {
      run.nonzero_force += d->cfrc_ext[i] != 0;
      CHECK(obs[k++] == static_cast<float>(d->cfrc_ext[i]));
    }
    CHECK(k == ti.obs_dim);
    // world-body rows and the free joint's actuator forces are always 0
    const int base = exclude ? 45 : 47;
    for (int i = 0; i < 10; ++i) CHECK(obs[base + i] == 0.f);
    for (int i = 0; i < 6; ++i) CHECK(obs[base + 140 + i] == 0.f);
    for (int i = 0; i < 6; ++i) CHECK(obs[base + 224 + i] == 0.f);
    for (int i = 0; i < 6; ++i) CHECK(obs[base + 247 + i] == 0.f);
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

TEST_CASE("Humanoid-v4: no contact cost parameters (v4 has none)") {
  CHECK_FALSE(make_task("Humanoid-v4")->params().has("contact_cost_weight"));
}

TEST_CASE("Humanoid-v4: compiled model facts equal docs/tasks.md") {
  auto task = make_task("Humanoid-v4");
  const mjModel* m = task->model();
  CHECK(m->opt.solver == mjSOL_PGS);
  CHECK(m->opt.iterations == 50);
  CHECK(m->opt.cone == mjCONE_PYRAMIDAL);
  CHECK(m->qpos0[2] == 1.4);
  CHECK(m->qpos0[3] == 1.0);
  // bodies in order, masses (density 1000)
  const char* bodies[] = {"torso", "lwaist", "pelvis", "right_thigh", "right_shin", "right_foot", "left_thigh",
                          "left_shin", "left_foot", "right_upper_arm", "right_lower_arm", "left_upper_arm",
                          "left_lower_arm"};
  const double masses[] = {8.907, 2.262, 6.616, 4.752, 2.756, 1.767, 4.752, 2.756, 1.767, 1.661, 1.230, 1.661, 1.230};
  double total = 0;
  for (int b = 0; b < 13; ++b) {
    CAPTURE(bodies[b]);
    CHECK(mj_name2id(m, mjOBJ_BODY, bodies[b]) == b + 1);
    CHECK(m->body_mass[b + 1] == doctest::Approx(masses[b]).epsilon(1e-3));
    total += m->body_mass[b + 1];
  }
  CHECK(m->body_mass[0] == 0);
  CHECK(total == doctest::Approx(42.116).epsilon(1e-4));
  // density 1000: the torso is two capsules and a sphere
  const double pi = 3.141592653589793;
  auto capsule = [&](double r, double len) { return pi * r * r * len + 4.0 / 3.0 * pi * r * r * r; };
  CHECK(m->body_mass[1] == doctest::Approx(1000 * (capsule(.07, .14) + 4.0 / 3.0 * pi * .09 * .09 * .09 + capsule(.06, .12))));
  CHECK(m->body_mass[2] == doctest::Approx(1000 * capsule(.06, .12)));
  // joints in qpos order: name, axis as written (normalised by MuJoCo), range deg, stiffness, damping, armature
  struct J {
    const char* name;
    double axis[3], lo, hi, stiffness, damping, armature;
  };
  const J joints[] = {
      {"abdomen_z", {0, 0, 1}, -45, 45, 20, 5, .02},       {"abdomen_y", {0, 1, 0}, -75, 30, 10, 5, .02},
      {"abdomen_x", {1, 0, 0}, -35, 35, 10, 5, .02},       {"right_hip_x", {1, 0, 0}, -25, 5, 10, 5, .01},
      {"right_hip_z", {0, 0, 1}, -60, 35, 10, 5, .01},     {"right_hip_y", {0, 1, 0}, -110, 20, 20, 5, .008},
      {"right_knee", {0, -1, 0}, -160, -2, 0, 1, .006},    {"left_hip_x", {-1, 0, 0}, -25, 5, 10, 5, .01},
      {"left_hip_z", {0, 0, -1}, -60, 35, 10, 5, .01},     {"left_hip_y", {0, 1, 0}, -110, 20, 20, 5, .01},
      {"left_knee", {0, -1, 0}, -160, -2, 1, 1, .006},     {"right_shoulder1", {2, 1, 1}, -85, 60, 1, 1, .0068},
      {"right_shoulder2", {0, -1, 1}, -85, 60, 1, 1, .0051}, {"right_elbow", {0, -1, 1}, -90, 50, 0, 1, .0028},
      {"left_shoulder1", {2, -1, 1}, -60, 85, 1, 1, .0068}, {"left_shoulder2", {0, 1, 1}, -60, 85, 1, 1, .0051},
      {"left_elbow", {0, -1, -1}, -90, 50, 0, 1, .0028},
  };
  CHECK(m->jnt_type[0] == mjJNT_FREE);
  for (int k = 0; k < 6; ++k) {
    CHECK(m->dof_armature[k] == 0);
    CHECK(m->dof_damping[k] == 0);
  }
  const double deg = pi / 180;
  for (int j = 0; j < 17; ++j) {
    const J& e = joints[j];
    CAPTURE(e.name);
    const int id = mj_name2id(m, mjOBJ_JOINT, e.name);
    REQUIRE(id == j + 1);
    CHECK(m->jnt_qposadr[id] == 7 + j);
    CHECK(m->jnt_limited[id] == 1);
    CHECK(m->jnt_range[2 * id] == doctest::Approx(e.lo * deg));
    CHECK(m->jnt_range[2 * id + 1] == doctest::Approx(e.hi * deg));
    const double norm = std::sqrt(e.axis[0] * e.axis[0] + e.axis[1] * e.axis[1] + e.axis[2] * e.axis[2]);
    for (int c = 0; c < 3; ++c) CHECK(m->jnt_axis[3 * id + c] == doctest::Approx(e.axis[c] / norm));
    CHECK(m->jnt_stiffness[id] == e.stiffness);
    CHECK(m->dof_damping[m->jnt_dofadr[id]] == e.damping);
    CHECK(m->dof_armature[m->jnt_dofadr[id]] == e.armature);
  }
  // actuators in order with gears; all ctrlrange [-0.4, 0.4]
  const char* act_joints[] = {"abdomen_y",   "abdomen_z",   "abdomen_x",      "right_hip_x",     "right_hip_z",
                              "right_hip_y", "right_knee",  "left_hip_x",     "left_hip_z",      "left_hip_y",
                              "left_knee",   "right_shoulder1", "right_shoulder2", "right_elbow", "left_shoulder1",
                              "left_shoulder2", "left_elbow"};
  const double gears[] = {100, 100, 100, 100, 100, 300, 200, 100, 100, 300, 200, 25, 25, 25, 25, 25, 25};
  for (int j = 0; j < 17; ++j) {
    CAPTURE(j);
    CHECK(std::string(mj_id2name(m, mjOBJ_JOINT, m->actuator_trnid[2 * j])) == act_joints[j]);
    CHECK(m->actuator_gear[6 * j] == gears[j]);
    CHECK(m->actuator_ctrllimited[j] == 1);
    CHECK(m->actuator_ctrlrange[2 * j] == -0.4);
    CHECK(m->actuator_ctrlrange[2 * j + 1] == 0.4);
  }
  // two passive fixed tendons -hip_y + knee: no stiffness, damping, limits or actuation
  REQUIRE(m->ntendon == 2);
  for (int t = 0; t < 2; ++t) {
    CAPTURE(t);
    const char* side = t == 0 ? "left" : "right";
    CHECK(std::string(mj_id2name(m, mjOBJ_TENDON, t)) == std::string(side) + "_hipknee");
    CHECK(m->tendon_num[t] == 2);
    const int adr = m->tendon_adr[t];
    CHECK(m->wrap_type[adr] == mjWRAP_JOINT);
    CHECK(std::string(mj_id2name(m, mjOBJ_JOINT, m->wrap_objid[adr])) == std::string(side) + "_hip_y");
    CHECK(m->wrap_prm[adr] == -1);
    CHECK(std::string(mj_id2name(m, mjOBJ_JOINT, m->wrap_objid[adr + 1])) == std::string(side) + "_knee");
    CHECK(m->wrap_prm[adr + 1] == 1);
    CHECK(m->tendon_stiffness[t] == 0);
    CHECK(m->tendon_damping[t] == 0);
    CHECK(m->tendon_limited[t] == 0);
  }
  for (int j = 0; j < 17; ++j) CHECK(m->actuator_trntype[j] == mjTRN_JOINT);
  // geoms: floor condim 3, friction (1, .1, .1); robot geoms condim 1, default friction; all contype =
  // conaffinity = 1 (self-collision except parent-child), margin .001
  const int floor = mj_name2id(m, mjOBJ_GEOM, "floor");
  REQUIRE(floor == 0);
  CHECK(m->ngeom == 18);
  for (int g = 0; g < m->ngeom; ++g) {
    CAPTURE(g);
    CHECK(m->geom_contype[g] == 1);
    CHECK(m->geom_conaffinity[g] == 1);
    CHECK(m->geom_margin[g] == .001);
    CHECK(m->geom_condim[g] == (g == floor ? 3 : 1));
    CHECK(m->geom_friction[3 * g] == 1);
    CHECK(m->geom_friction[3 * g + 1] == (g == floor ? .1 : .005));
    CHECK(m->geom_friction[3 * g + 2] == (g == floor ? .1 : .0001));
  }
}

TEST_CASE("Humanoid-v4: reward, termination and observation equal a hand computation from mjData") {
  SUBCASE("default parameters: the fall terminates, the v4 quirk pays the healthy reward on that step") {
    const HumanoidRun r = compare_with_replica({}, 300, 9);
    CHECK(r.terminated);
    CHECK(r.unhealthy == 1);
    CHECK(r.nonzero_force > 0);  // cfrc_ext is filled by mj_rnePostConstraint
  }
  SUBCASE("terminate_when_unhealthy=0: no termination, no healthy reward while unhealthy") {
    const HumanoidRun r = compare_with_replica({"terminate_when_unhealthy=0"}, 150, 9);
    CHECK_FALSE(r.terminated);
    CHECK(r.steps == 150);
    CHECK(r.unhealthy > 0);
  }
  SUBCASE("positions kept (378 dims), other weights") {
    const HumanoidRun r = compare_with_replica({"exclude_current_positions_from_observation=0",
                                                "forward_reward_weight=2", "ctrl_cost_weight=0.5",
                                                "healthy_reward=1", "healthy_z_range_low=0.8"},
                                               100, 4);
    CHECK(r.steps >= 10);
  }
}

TEST_CASE("Humanoid-v4: reset noise, deterministic centre, state completeness, time limit") {
  auto base_task = make_task("Humanoid-v4");
  const mjModel* m = base_task->model();
  // default noise: U[-0.01, 0.01] on qpos (quaternion too) and qvel, drawn from env e's reset
  // stream; the reset's mj_forward then normalises the quaternion in place (MuJoCo 2.2.2 does so in
  // mj_kinematics, for Gymnasium too), so the stored state is rebuilt the same way
  auto noisy = make_task("Humanoid-v4");
  EnvPool pool(noisy, {.n_env = 4, .n_threads = 1, .seed = 1});
  pool.reset();
  MjDataPtr ref(mj_makeData(m));
  for (int e = 0; e < 4; ++e) {
    CAPTURE(e);
    const SlotRecord s = pool.save_slot(e);
    Rng rng(1, StreamPurpose::kEnvReset, static_cast<std::uint64_t>(e));
    mjData* d = ref.get();
    mj_resetData(m, d);
    for (int i = 0; i < m->nq; ++i) {
      const double u = rng.uniform(-0.01, 0.01);
      CHECK(u != 0.0);
      d->qpos[i] += u;
    }
    for (int i = 0; i < m->nv; ++i) d->qvel[i] += rng.uniform(-0.01, 0.01);
    mj_forward(m, d);
    for (int i = 0; i < m->nq; ++i) CHECK(s.mj_state[1 + i] == d->qpos[i]);
    for (int i = 0; i < m->nv; ++i) CHECK(s.mj_state[1 + m->nq + i] == d->qvel[i]);
    for (int i = 0; i < m->nq; ++i) {
      if (i < 3 || i > 6) CHECK(std::abs(s.mj_state[1 + i] - m->qpos0[i]) <= 0.01);
      CHECK(s.mj_state[1 + i] != m->qpos0[i]);
    }
    const double* q = &s.mj_state[1 + 3];
    CHECK(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3] == doctest::Approx(1.0).epsilon(1e-12));
    for (int i = 0; i < m->nv; ++i) {
      CHECK(std::abs(s.mj_state[1 + m->nq + i]) <= 0.01);
      CHECK(s.mj_state[1 + m->nq + i] != 0.0);
    }
    // the reset observation: no contact forces yet (cfrc_ext rows are 0), no actuator forces
    const auto obs = pool.batch().obs_row(e);
    for (int i = 2; i < m->nq; ++i) CHECK(obs[i - 2] == static_cast<float>(s.mj_state[1 + i]));
    for (int i = 0; i < 23; ++i) CHECK(obs[45 + 140 + 84 + i] == 0.f);
    for (int i = 0; i < 84; ++i) CHECK(obs[376 - 84 + i] == 0.f);
  }
  check_time_limit("Humanoid-v4", 1000, {"terminate_when_unhealthy=0"});
}

TEST_CASE("Humanoid-v4: random actions run stably; episodes end at plausible times") {
  auto task = make_task("Humanoid-v4");
  const TaskInfo& ti = task->info();
  const int n_env = 4, n_steps = 1000;
  EnvPool pool(task, {.n_env = n_env, .n_threads = 2, .seed = 21});
  pool.reset();
  Rng rng(5, StreamPurpose::kEnvSample, 0);
  std::vector<float> a(static_cast<size_t>(n_env) * ti.act_dim);
  int terminated = 0, min_len = 1 << 30, max_len = 0;
  long total_len = 0;
  for (int t = 0; t < n_steps; ++t) {
    for (auto& v : a) v = static_cast<float>(rng.uniform(-0.4, 0.4));
    const Batch& b = pool.step(a);
    for (int e = 0; e < n_env; ++e) {
      CHECK(std::isfinite(b.reward[e]));
      CHECK(b.truncated[e] == 0);
      if (b.terminated[e]) {
        ++terminated;
        min_len = std::min(min_len, b.episode_length[e]);
        max_len = std::max(max_len, b.episode_length[e]);
        total_len += b.episode_length[e];
        // terminated only when the torso left (1, 2): z is the first observation entry
        const float z = b.final_obs_row(e)[0];
        CHECK((z <= 1.f || z >= 2.f));
      }
    }
  }
  REQUIRE(terminated > 0);
  MESSAGE("Humanoid-v4 random actions: " << n_env * n_steps << " steps, " << terminated
          << " episodes terminated, length min " << min_len << " mean " << double(total_len) / terminated << " max "
          << max_len);
  CHECK(pool.unstable_count() == 0);
  // a random humanoid falls (torso below 1.0) within a fraction of a second: tens of steps
  CHECK(min_len >= 5);
  CHECK(max_len <= 200);
}

// ---- Humanoid-v5 (docs/tasks.md §6.1): world rows and free-joint actuator forces dropped (348), four
// include flags, the contact cost restored, the healthy reward only while healthy, frame_skip a parameter

namespace {

struct HumanoidV5Run {
  int steps = 0, unhealthy = 0;
  bool terminated = false;
  int nonzero_force = 0;      // non-zero cfrc_ext entries (bodies 1..13)
  int contact_clipped = 0;    // steps whose contact cost hit contact_cost_range_high
  double max_contact_cost = 0;
};

// step a v5 pool and a replica with the same actions and compare every output with the formulas of
// docs/tasks.md §6.1, parameters read from the task; stops at the first termination
HumanoidV5Run compare_v5_with_replica(const std::vector<std::string>& overrides, int n_steps, std::uint64_t seed,
                                      double widen = 1.5) {
  auto task = make_task("Humanoid-v5", overrides);
  const TaskInfo& ti = task->info();
  const ParamSet& p = task->params();
  const bool exclude = p.flag("exclude_current_positions_from_observation");
  const bool terminate = p.flag("terminate_when_unhealthy");
  const double zlo = p.get("healthy_z_range_low"), zhi = p.get("healthy_z_range_high");
  const double clo = p.get("contact_cost_range_low"), chi = p.get("contact_cost_range_high");
  EnvPool pool(task, {.n_env = 1, .n_threads = 1, .seed = seed});
  pool.reset();
  Replica rep(*task);
  rep.load(pool.save_slot(0));
  const mjModel* m = rep.m;
  const auto acts = random_actions(ti, n_steps, seed + 100, widen);
  HumanoidV5Run run;
  for (int t = 0; t < n_steps; ++t) {
    const auto a = row(acts, t, ti.act_dim);
    const double x_before = com_x(m, rep.d.get());
    rep.step(a, /*rne_post=*/true);
    const mjData* d = rep.d.get();
    const double x_velocity = (com_x(m, d) - x_before) / ti.dt;
    const bool healthy = zlo < d->qpos[2] && d->qpos[2] < zhi;
    const double healthy_reward = healthy ? p.get("healthy_reward") : 0.0;
    // the contact cost: weight x sum of squares of the raw cfrc_ext (all 14 rows), then clipped
    double sq = 0;
    for (int i = 0; i < 84; ++i) sq += d->cfrc_ext[i] * d->cfrc_ext[i];
    const double contact_cost = std::min(chi, std::max(clo, p.get("contact_cost_weight") * sq));
    run.contact_clipped += contact_cost == chi;
    run.max_contact_cost = std::max(run.max_contact_cost, contact_cost);
    const double expected = (p.get("forward_reward_weight") * x_velocity + healthy_reward) -
                            (p.get("ctrl_cost_weight") * sumsq(a) + contact_cost);
    const bool expect_terminated = terminate && !healthy;
    const Batch& b = pool.step(a);
    CAPTURE(t);
    CHECK(b.reward[0] == static_cast<float>(expected));
    CHECK(b.terminated[0] == expect_terminated);
    CHECK(b.unstable[0] == 0);
    const auto obs = expect_terminated ? b.final_obs_row(0) : b.obs_row(0);
    REQUIRE(obs.size() == static_cast<size_t>(ti.obs_dim));
    int k = 0;
    for (int i = exclude ? 2 : 0; i < 24; ++i) CHECK(obs[k++] == static_cast<float>(d->qpos[i]));
    for (int i = 0; i < 23; ++i) CHECK(obs[k++] == static_cast<float>(d->qvel[i]));
    if (p.flag("include_cinert_in_observation"))
      for (int i = 10; i < 140; ++i) CHECK(obs[k++] == static_cast<float>(d->cinert[i]));
    if (p.flag("include_cvel_in_observation"))
      for (int i = 6; i < 84; ++i) CHECK(obs[k++] == static_cast<float>(d->cvel[i]));
    if (p.flag("include_qfrc_actuator_in_observation"))
      for (int i = 6; i < 23; ++i) CHECK(obs[k++] == static_cast<float>(d->qfrc_actuator[i]));
    if (p.flag("include_cfrc_ext_in_observation"))
      for (int i = 6; i < 84; ++i) {
        run.nonzero_force += d->cfrc_ext[i] != 0;
        CHECK(obs[k++] == static_cast<float>(d->cfrc_ext[i]));  // unclipped
      }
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

TEST_CASE("Humanoid-v5: parameter ranges are checked") {
  CHECK_THROWS(make_task("Humanoid-v5", {"contact_cost_range_low=11"}));
}

TEST_CASE("Humanoid-v5: reward, termination and observation equal a hand computation from mjData") {
  SUBCASE("defaults: the fall terminates without the healthy reward; contact cost charged") {
    const HumanoidV5Run r = compare_v5_with_replica({}, 300, 9);
    CHECK(r.terminated);
    CHECK(r.unhealthy == 1);
    CHECK(r.nonzero_force > 0);
    CHECK(r.max_contact_cost > 0);
  }
  SUBCASE("terminate_when_unhealthy=0, a low contact-cost clip that binds") {
    const HumanoidV5Run r =
        compare_v5_with_replica({"terminate_when_unhealthy=0", "contact_cost_range_high=1e-4"}, 150, 9);
    CHECK_FALSE(r.terminated);
    CHECK(r.steps == 150);
    CHECK(r.unhealthy > 0);
    CHECK(r.contact_clipped > 0);
  }
  SUBCASE("positions kept, blocks dropped, other weights") {
    const HumanoidV5Run r = compare_v5_with_replica(
        {"exclude_current_positions_from_observation=0", "include_cvel_in_observation=0",
         "include_qfrc_actuator_in_observation=0", "forward_reward_weight=2", "ctrl_cost_weight=0.5",
         "contact_cost_weight=1e-5", "healthy_reward=1", "healthy_z_range_low=0.8"},
        100, 4);
    CHECK(r.steps >= 10);
  }
  SUBCASE("no cfrc_ext observed or charged: contact_cost_weight = 0 leaves clip(0, low, high)") {
    const HumanoidV5Run r = compare_v5_with_replica(
        {"include_cfrc_ext_in_observation=0", "contact_cost_weight=0", "contact_cost_range_low=0.25"}, 60, 4);
    CHECK(r.steps >= 10);
    CHECK(r.max_contact_cost == 0.25);
  }
}

TEST_CASE("Humanoid-v5: v4's physics; the observation is v4's without the world rows and free-joint forces") {
  check_same_physics("Humanoid-v4", "Humanoid-v5", 150, {}, {}, [](const Batch& b4, const Batch& b5, int e) {
    const auto o4 = b4.terminated[e] ? b4.final_obs_row(e) : b4.obs_row(e);
    const auto o5 = b5.terminated[e] ? b5.final_obs_row(e) : b5.obs_row(e);
    // v4: qpos 22, qvel 23 | cinert 140 | cvel 84 | qfrc_actuator 23 | cfrc_ext 84
    // v5: qpos 22, qvel 23 | cinert 130 | cvel 78 | qfrc_actuator 17 | cfrc_ext 78
    CHECK(std::ranges::equal(o4.subspan(0, 45), o5.subspan(0, 45)));
    CHECK(std::ranges::equal(o4.subspan(55, 130), o5.subspan(45, 130)));
    CHECK(std::ranges::equal(o4.subspan(191, 78), o5.subspan(175, 78)));
    CHECK(std::ranges::equal(o4.subspan(275, 17), o5.subspan(253, 17)));
    CHECK(std::ranges::equal(o4.subspan(298, 78), o5.subspan(270, 78)));
  });
}

TEST_CASE("Humanoid-v5: reset, deterministic centre, state completeness, time limit, stability") {
  check_same_reset("Humanoid-v4", "Humanoid-v5");
  check_time_limit("Humanoid-v5", 1000, {"terminate_when_unhealthy=0"});
  auto task = make_task("Humanoid-v5");
  EnvPool pool(task, {.n_env = 4, .n_threads = 2, .seed = 21});
  pool.reset();
  Rng rng(5, StreamPurpose::kEnvSample, 0);
  std::vector<float> a(static_cast<size_t>(4) * 17);
  int terminated = 0;
  for (int t = 0; t < 500; ++t) {
    for (auto& v : a) v = static_cast<float>(rng.uniform(-0.4, 0.4));
    const Batch& b = pool.step(a);
    for (int e = 0; e < 4; ++e) terminated += b.terminated[e];
  }
  CHECK(terminated > 0);
  CHECK(pool.unstable_count() == 0);
}

TEST_CASE("Humanoid-v5: the reset observation shows zero contact forces, after an auto-reset too") {
  // Gymnasium's reset clears mjData and does not compute cfrc_ext; curio's keeps the last step's
  // cfrc_ext in mjData, which v5 must not observe (v4's observation keeps showing it)
  for (const char* id : {"Humanoid-v4", "Humanoid-v5"}) {
    CAPTURE(id);
    const bool v5 = std::string(id) == "Humanoid-v5";
    auto task = make_task(id, {"max_episode_steps=20", "terminate_when_unhealthy=0"});
    const TaskInfo& ti = task->info();
    EnvPool pool(task, {.n_env = 1, .n_threads = 1, .seed = 4});
    const auto contacts = [&](std::span<const float> obs) {
      int nonzero = 0;
      for (int i = ti.obs_dim - (v5 ? 78 : 84); i < ti.obs_dim; ++i) nonzero += obs[i] != 0.f;
      return nonzero;
    };
    CHECK(contacts(pool.reset().obs_row(0)) == 0);
    const auto acts = random_actions(ti, 200, 8);
    const size_t first = static_cast<size_t>(ti.obs_dim - 84);  // the contact block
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
