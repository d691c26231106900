// The DeepMind Control Suite tasks (docs/tasks.md §16): dimensions and observation layout, the
// compiled models against dm_control's (the fact sheet's probe numbers), rewards and observations
// against a hand computation from mjData on the post-step state, every indicator's boundary, the
// reset distributions, action repeat, state completeness, thread-count independence.
#include <doctest/doctest.h>

#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include "engine/error.hpp"
#include "envs/dmc.hpp"
#include "envs/task_checks.hpp"

using namespace curio;
using namespace curio::test;

namespace {

constexpr double kPi = std::numbers::pi;

const char* const kIds[] = {"PendulumSwingup-v1",  "CartpoleSwingup-v1",      "CartpoleSwingupSparse-v1",
                            "AcrobotSwingup-v1",   "AcrobotSwingupSparse-v1", "BallInCupCatch-v1",
                            "ReacherEasy-v1",      "ReacherHard-v1"};

const dmc::DmcTask& dmc_task(const std::shared_ptr<const Task>& t) {
  const auto* d = dynamic_cast<const dmc::DmcTask*>(t.get());
  REQUIRE(d != nullptr);
  return *d;
}

// a state of the task's model (qpos, qvel, userdata) with its frames computed, for reward_of
struct State {
  const mjModel* m;
  MjDataPtr d;
  explicit State(const Task& t) : m(t.model()), d(mj_makeData(t.model())) {}
  State& set(std::vector<double> qpos, std::vector<double> qvel = {}, std::vector<double> user = {}) {
    mj_resetData(m, d.get());
    for (size_t i = 0; i < qpos.size(); ++i) d->qpos[i] = qpos[i];
    for (size_t i = 0; i < qvel.size(); ++i) d->qvel[i] = qvel[i];
    for (size_t i = 0; i < user.size(); ++i) d->userdata[i] = user[i];
    mj_forward(m, d.get());
    return *this;
  }
};

double reward_at(const std::shared_ptr<const Task>& t, State& s, float raw0 = 0.f) {
  std::vector<float> raw(static_cast<size_t>(t->info().act_dim), 0.f);
  raw[0] = raw0;
  return dmc_task(t).reward_of(s.d.get(), raw.data());
}

double qm(const mjModel* m, const mjData* d, int i, int j) {
  std::vector<double> full(static_cast<size_t>(m->nv) * m->nv);
  mj_fullM(m, full.data(), d->qM);
  return full[static_cast<size_t>(i) * m->nv + j];
}

void check_body(const mjModel* m, const char* name, double mass, std::array<double, 3> inertia,
                std::array<double, 3> ipos) {
  CAPTURE(name);
  const int b = mj_name2id(m, mjOBJ_BODY, name);
  REQUIRE(b > 0);
  CHECK(m->body_mass[b] == doctest::Approx(mass).epsilon(1e-5));
  for (int k = 0; k < 3; ++k) {
    CHECK(m->body_inertia[3 * b + k] == doctest::Approx(inertia[k]).epsilon(1e-5));
    CHECK(m->body_ipos[3 * b + k] == doctest::Approx(ipos[k]).epsilon(1e-6).scale(1e-6));
  }
}

}  // namespace

TEST_CASE("DMC tasks: dimensions, bounds, timing and the 1000-step truncation") {
  struct Dims {
    const char* id;
    int obs, act, frame_skip;
    double dt;
    bool sparse;
  };
  const Dims dims[] = {{"PendulumSwingup-v1", 3, 1, 1, 0.02, true},      {"CartpoleSwingup-v1", 5, 1, 1, 0.01, false},
                       {"CartpoleSwingupSparse-v1", 5, 1, 1, 0.01, true}, {"AcrobotSwingup-v1", 6, 1, 1, 0.01, false},
                       {"AcrobotSwingupSparse-v1", 6, 1, 1, 0.01, true},  {"BallInCupCatch-v1", 8, 2, 10, 0.02, true},
                       {"ReacherEasy-v1", 6, 2, 1, 0.02, true},           {"ReacherHard-v1", 6, 2, 1, 0.02, true}};
  for (const Dims& e : dims) {
    CAPTURE(e.id);
    auto task = make_task(e.id);
    const TaskInfo& ti = task->info();
    CHECK(ti.id == e.id);
    CHECK(ti.obs_dim == e.obs);
    CHECK(ti.act_dim == e.act);
    CHECK(ti.frame_skip == e.frame_skip);
    CHECK(ti.dt == doctest::Approx(e.dt).epsilon(1e-12));
    CHECK(ti.max_episode_steps == 1000);
    CHECK(ti.positive_reward_is_goal == e.sparse);
    CHECK_FALSE(ti.termination_is_goal);
    CHECK(static_cast<bool>(ti.visit_plane.derive));
    for (int j = 0; j < ti.act_dim; ++j) {
      CHECK(ti.act_low[j] == -1.f);
      CHECK(ti.act_high[j] == 1.f);
    }
    check_time_limit(e.id, 1000);
    // action repeat 2: half the agent steps, twice the physics per step
    auto t2 = make_task(e.id, {"action_repeat=2"});
    CHECK(t2->info().max_episode_steps == 500);
    CHECK(t2->info().frame_skip == 2 * e.frame_skip);
    CHECK(t2->info().dt == doctest::Approx(2 * e.dt).epsilon(1e-12));
    CHECK_THROWS_WITH_AS(make_task(e.id, {"action_repeat=3"}), doctest::Contains("not a multiple of action_repeat"),
                         Error);
    CHECK_THROWS_WITH_AS(make_task(e.id, {"reset_noise_scale=0.5"}), doctest::Contains("must be 0 or 1"), Error);
  }
}

TEST_CASE("DMC models: compiled facts equal dm_control's (masses, inertias, qM at qpos 0, options)") {
  SUBCASE("pendulum") {
    auto t = make_task("PendulumSwingup-v1");
    const mjModel* m = t->model();
    CHECK(m->nq == 1);
    CHECK(m->nv == 1);
    CHECK(m->nu == 1);
    CHECK(m->opt.timestep == 0.02);
    CHECK(m->opt.integrator == mjINT_EULER);
    CHECK(m->opt.disableflags == mjDSBL_CONTACT);
    check_body(m, "pole", 1.0, {0.001, 0.001, 0.001}, {0, 0, 0.5});
    CHECK(m->dof_damping[0] == 0.1);
    CHECK(m->jnt_limited[0] == 0);
    CHECK(m->actuator_gear[0] == 1.0);
    State s(*t);
    s.set({0.0});
    CHECK(qm(m, s.d.get(), 0, 0) == doctest::Approx(0.251).epsilon(1e-9));
    // positive angle tips the pole toward +x: the mass centre at hinge 0.3
    s.set({0.3});
    const int b = mj_name2id(m, mjOBJ_BODY, "pole");
    CHECK(s.d->xipos[3 * b] == doctest::Approx(0.1478).epsilon(1e-3));
    CHECK(s.d->xipos[3 * b + 2] == doctest::Approx(1.0777).epsilon(1e-4));
    // Euler treats the damping implicitly: one free step from v = 1 (upright, no gravity torque)
    s.set({0.0}, {1.0});
    mj_step(m, s.d.get());
    CHECK(s.d->qvel[0] == doctest::Approx(0.992094862).epsilon(1e-8));
  }
  SUBCASE("cartpole") {
    auto t = make_task("CartpoleSwingupSparse-v1");
    const mjModel* m = t->model();
    CHECK(m->nq == 2);
    CHECK(m->nu == 1);
    CHECK(m->opt.timestep == 0.01);
    CHECK(m->opt.integrator == mjINT_RK4);
    CHECK(m->opt.disableflags == mjDSBL_CONTACT);
    check_body(m, "cart", 1.0, {0.0108333, 0.0166667, 0.0208333}, {0, 0, 0});
    check_body(m, "pole_1", 0.1, {0.00942459, 0.00942459, 0.000100104}, {0, 0, 0.5});
    CHECK(m->jnt_limited[0] == 1);
    CHECK(m->jnt_range[0] == -1.8);
    CHECK(m->jnt_range[1] == 1.8);
    CHECK(m->jnt_solref[0] == 0.08);
    CHECK(m->dof_damping[0] == 5e-4);
    CHECK(m->dof_damping[1] == 2e-6);
    CHECK(m->actuator_gear[0] == 10.0);
    State s(*t);
    s.set({0, 0});
    CHECK(qm(m, s.d.get(), 0, 0) == doctest::Approx(1.1).epsilon(1e-7));
    CHECK(qm(m, s.d.get(), 0, 1) == doctest::Approx(0.05).epsilon(1e-7));
    CHECK(qm(m, s.d.get(), 1, 1) == doctest::Approx(0.0344246).epsilon(1e-5));
  }
  SUBCASE("acrobot") {
    auto t = make_task("AcrobotSwingupSparse-v1");
    const mjModel* m = t->model();
    CHECK(m->nq == 2);
    CHECK(m->nu == 1);
    CHECK(m->opt.timestep == 0.01);
    CHECK(m->opt.integrator == mjINT_RK4);
    CHECK(m->opt.disableflags == mjDSBL_CONSTRAINT);
    check_body(m, "upper_arm", 1.0, {0.0955703, 0.0955703, 0.00123438}, {0, 0, 0.5});
    check_body(m, "lower_arm", 1.0, {0.0953037, 0.0953037, 0.00118578}, {0, 0, 0.5});
    CHECK(m->dof_damping[0] == 0.05);
    CHECK(m->dof_damping[1] == 0.05);
    CHECK(m->actuator_trnid[0] == 1);  // the elbow only
    CHECK(m->actuator_gear[0] == 2.0);
    State s(*t);
    s.set({0, 0});
    CHECK(qm(m, s.d.get(), 0, 0) == doctest::Approx(2.690874).epsilon(1e-6));
    CHECK(qm(m, s.d.get(), 0, 1) == doctest::Approx(0.845304).epsilon(1e-6));
    CHECK(qm(m, s.d.get(), 1, 1) == doctest::Approx(0.345304).epsilon(1e-6));
    // the tip: (sin a + sin(a + b), 2 + cos a + cos(a + b)); on the target at 0, at the floor hanging
    const int tip = mj_name2id(m, mjOBJ_SITE, "tip");
    s.set({0.4, 0.3});
    CHECK(s.d->site_xpos[3 * tip] == doctest::Approx(std::sin(0.4) + std::sin(0.7)).epsilon(1e-12));
    CHECK(s.d->site_xpos[3 * tip + 2] == doctest::Approx(2 + std::cos(0.4) + std::cos(0.7)).epsilon(1e-12));
    s.set({kPi, 0});
    CHECK(s.d->site_xpos[3 * tip + 2] == doctest::Approx(0.0).scale(1.0).epsilon(1e-12));
  }
  SUBCASE("ball_in_cup") {
    auto t = make_task("BallInCupCatch-v1");
    const mjModel* m = t->model();
    CHECK(m->nq == 4);
    CHECK(m->nu == 2);
    CHECK(m->ntendon == 1);
    CHECK(m->opt.timestep == 0.002);
    CHECK(m->opt.integrator == mjINT_EULER);
    CHECK(m->opt.disableflags == 0);
    check_body(m, "cup", 0.0651529, {1.91656e-4, 1.19283e-4, 7.43891e-5}, {0, 0, -0.0634035});
    check_body(m, "ball", 0.0654498, {1.63625e-5, 1.63625e-5, 1.63625e-5}, {0, 0, 0});
    for (int j = 0; j < 2; ++j) {
      CHECK(m->jnt_stiffness[j] == 20.0);
      CHECK(m->dof_damping[j] == 3.0);
      CHECK(m->actuator_gear[6 * j] == 5.0);
    }
    CHECK(m->dof_damping[2] == 0.0);
    CHECK(m->tendon_limited[0] == 1);
    CHECK(m->tendon_range[1] == 0.3);
    State s(*t);
    s.set({0, 0, 0, 0});
    CHECK(s.d->site_xpos[3 * mj_name2id(m, mjOBJ_SITE, "cup") + 2] == doctest::Approx(0.492).epsilon(1e-12));
    CHECK(s.d->site_xpos[3 * mj_name2id(m, mjOBJ_SITE, "target") + 2] == doctest::Approx(0.55).epsilon(1e-12));
    CHECK(s.d->ten_length[0] == doctest::Approx(0.292).epsilon(1e-12));
  }
  SUBCASE("reacher") {
    auto t = make_task("ReacherHard-v1");
    const mjModel* m = t->model();
    CHECK(m->nq == 2);
    CHECK(m->nu == 2);
    CHECK(m->opt.timestep == 0.02);
    CHECK(m->opt.integrator == mjINT_EULER);
    CHECK(m->opt.disableflags == mjDSBL_CONTACT);
    CHECK(m->nuserdata == 2);
    check_body(m, "arm", 0.0418879, {6.33136e-5, 6.33136e-5, 2.05251e-6}, {0.06, 0, 0});
    check_body(m, "hand", 0.0356047, {3.91757e-5, 3.91757e-5, 1.73835e-6}, {0.05, 0, 0});
    check_body(m, "finger", 0.00418879, {1.67552e-7, 1.67552e-7, 1.67552e-7}, {0, 0, 0});
    CHECK(m->jnt_limited[0] == 0);
    CHECK(m->jnt_limited[1] == 1);
    CHECK(m->jnt_range[2] == doctest::Approx(-2.7925268).epsilon(1e-7));
    CHECK(m->jnt_range[3] == doctest::Approx(2.7925268).epsilon(1e-7));
    CHECK(m->actuator_gear[0] == 0.05);
    State s(*t);
    s.set({0, 0});
    CHECK(qm(m, s.d.get(), 0, 0) == doctest::Approx(1.523704e-3).epsilon(1e-5));
    CHECK(qm(m, s.d.get(), 0, 1) == doctest::Approx(4.626205e-4).epsilon(1e-5));
    CHECK(qm(m, s.d.get(), 1, 1) == doctest::Approx(1.886736e-4).epsilon(1e-5));
    const int finger = mj_name2id(m, mjOBJ_GEOM, "finger");
    CHECK(s.d->geom_xpos[3 * finger] == doctest::Approx(0.24).epsilon(1e-12));
    CHECK(s.d->geom_xpos[3 * finger + 2] == doctest::Approx(0.01).epsilon(1e-12));
  }
}

TEST_CASE("DMC tasks: rewards and observations equal a hand computation on the post-step state") {
  for (const char* id : kIds) {
    for (const char* repeat : {"action_repeat=1", "action_repeat=2"}) {
      CAPTURE(id);
      CAPTURE(repeat);
      auto task = make_task(id, {repeat});
      const TaskInfo& ti = task->info();
      const mjModel* m = task->model();
      const int k = task->params().get("action_repeat") > 1 ? 2 : 1;
      EnvPool pool(task, {.n_env = 1, .n_threads = 1, .seed = 5});
      pool.reset();
      Replica rep(*task);
      rep.load(pool.save_slot(0));
      rep.frame_skip = ti.frame_skip / k;
      // actions up to 1.5x the bounds (the simulation sees them clamped)
      const auto acts = random_actions(ti, 300, 9, 1.5);
      State probe(*task);
      for (int t = 0; t < 300; ++t) {
        CAPTURE(t);
        const auto a = row(acts, t, ti.act_dim);
        const Batch& b = pool.step(a);
        double expected = 0;
        for (int r = 0; r < k; ++r) {
          rep.step(a, false);
          mj_kinematics(m, rep.d.get());
          expected += dmc_task(task).reward_of(rep.d.get(), a.data());
        }
        CHECK(b.reward[0] == static_cast<float>(expected));
        // the observation, entry by entry from mjData
        const mjData* d = rep.d.get();
        const auto zz = [&](const char* body) { return d->xmat[9 * mj_name2id(m, mjOBJ_BODY, body) + 8]; };
        const auto xz = [&](const char* body) { return d->xmat[9 * mj_name2id(m, mjOBJ_BODY, body) + 2]; };
        std::vector<double> obs;
        const std::string s = id;
        if (s.starts_with("Pendulum")) obs = {zz("pole"), xz("pole"), d->qvel[0]};
        if (s.starts_with("Cartpole")) obs = {d->qpos[0], zz("pole_1"), xz("pole_1"), d->qvel[0], d->qvel[1]};
        if (s.starts_with("Acrobot"))
          obs = {xz("upper_arm"), xz("lower_arm"), zz("upper_arm"), zz("lower_arm"), d->qvel[0], d->qvel[1]};
        if (s.starts_with("BallInCup")) obs = {d->qpos[0], d->qpos[1], d->qpos[2], d->qpos[3],
                                               d->qvel[0], d->qvel[1], d->qvel[2], d->qvel[3]};
        if (s.starts_with("Reacher")) {
          const double* f = d->geom_xpos + 3 * mj_name2id(m, mjOBJ_GEOM, "finger");
          obs = {d->qpos[0], d->qpos[1], d->userdata[0] - f[0], d->userdata[1] - f[1], d->qvel[0], d->qvel[1]};
        }
        REQUIRE(obs.size() == static_cast<size_t>(ti.obs_dim));
        for (int i = 0; i < ti.obs_dim; ++i) CHECK(b.obs[static_cast<size_t>(i)] == static_cast<float>(obs[i]));
        // the hand computation of the reward, independent of the task's code
        double r_hand = 0;
        if (s == "PendulumSwingupSparse-v1" || s == "PendulumSwingup-v1") r_hand = zz("pole") >= std::cos(8 * kPi / 180);
        if (s == "CartpoleSwingupSparse-v1") r_hand = std::abs(d->qpos[0]) <= 0.25 && zz("pole_1") >= 0.995;
        if (s == "CartpoleSwingup-v1") {
          const double u = a[0], v = d->qvel[1], x = d->qpos[0];
          r_hand = (zz("pole_1") + 1) / 2 * (4 + (std::abs(u) < 1 ? 1 - u * u : 0.0)) / 5 *
                   (1 + std::pow(0.1, (v / 5) * (v / 5))) / 2 * (1 + std::pow(0.1, (x / 2) * (x / 2))) / 2;
        }
        if (s.starts_with("Acrobot")) {
          const double* tip = d->site_xpos + 3 * mj_name2id(m, mjOBJ_SITE, "tip");
          const double dist = std::hypot(tip[0], tip[1], tip[2] - 4.0);
          r_hand = dist <= 0.2 ? 1.0 : (s == "AcrobotSwingup-v1" ? std::pow(0.1, (dist - 0.2) * (dist - 0.2)) : 0.0);
        }
        if (s == "BallInCupCatch-v1") {
          const double* tg = d->site_xpos + 3 * mj_name2id(m, mjOBJ_SITE, "target");
          const double* ball = d->xpos + 3 * mj_name2id(m, mjOBJ_BODY, "ball");
          r_hand = std::abs(tg[0] - ball[0]) < 0.025 && std::abs(tg[2] - ball[2]) < 0.025;
        }
        if (s.starts_with("Reacher"))
          r_hand = std::hypot(obs[2], obs[3]) <= (s == "ReacherHard-v1" ? 0.025 : 0.06);
        if (k == 1) CHECK(dmc_task(task).reward_of(rep.d.get(), a.data()) == doctest::Approx(r_hand).epsilon(1e-12));
      }
    }
  }
}

TEST_CASE("DMC rewards: every indicator's boundary") {
  SUBCASE("tolerance: inclusive bounds, gaussian and quadratic sigmoids") {
    CHECK(dmc::tolerance(0.25, -0.25, 0.25) == 1.0);
    CHECK(dmc::tolerance(std::nextafter(0.25, 1.0), -0.25, 0.25) == 0.0);
    CHECK(dmc::tolerance(-0.25, -0.25, 0.25) == 1.0);
    CHECK(dmc::tolerance(1.0, 0.0, 0.0, 1.0) == doctest::Approx(0.1).epsilon(1e-12));
    CHECK(dmc::tolerance(-2.0, 0.0, 0.0, 1.0) == doctest::Approx(1e-4).epsilon(1e-9));
    CHECK(dmc::tolerance(0.5, 0.0, 0.0, 1.0, dmc::Sigmoid::kQuadratic, 0.0) == 0.75);
    CHECK(dmc::tolerance(1.0, 0.0, 0.0, 1.0, dmc::Sigmoid::kQuadratic, 0.0) == 0.0);
    CHECK(dmc::tolerance(-3.0, 0.0, 0.0, 1.0, dmc::Sigmoid::kQuadratic, 0.0) == 0.0);
  }
  const double eps = 1e-9;
  SUBCASE("pendulum: within 8 degrees of upright") {
    auto t = make_task("PendulumSwingup-v1");
    State s(*t);
    const double b = 8 * kPi / 180;
    CHECK(reward_at(t, s.set({b - eps})) == 1.0);
    CHECK(reward_at(t, s.set({-b + eps})) == 1.0);
    CHECK(reward_at(t, s.set({b + eps})) == 0.0);
    CHECK(reward_at(t, s.set({-b - eps})) == 0.0);
    CHECK(reward_at(t, s.set({2 * kPi + b - 1e-6})) == 1.0);  // the frame, not the raw angle
  }
  SUBCASE("cartpole sparse: |x| <= 0.25 and cos >= 0.995") {
    auto t = make_task("CartpoleSwingupSparse-v1");
    State s(*t);
    const double c = std::acos(0.995);
    CHECK(reward_at(t, s.set({0.25, 0})) == 1.0);  // x read from qpos: the bound itself is inside
    CHECK(reward_at(t, s.set({-0.25, 0})) == 1.0);
    CHECK(reward_at(t, s.set({std::nextafter(0.25, 1.0), 0})) == 0.0);
    CHECK(reward_at(t, s.set({0, c - eps})) == 1.0);
    CHECK(reward_at(t, s.set({0, -c + eps})) == 1.0);
    CHECK(reward_at(t, s.set({0, c + eps})) == 0.0);
    CHECK(reward_at(t, s.set({0.2, c + eps})) == 0.0);
  }
  SUBCASE("cartpole dense: the raw action in the control term, 1 at rest upright and centred") {
    auto t = make_task("CartpoleSwingup-v1");
    State s(*t);
    s.set({0, 0});
    CHECK(reward_at(t, s, 0.f) == doctest::Approx(1.0).epsilon(1e-12));
    s.d->ctrl[0] = 1.0;  // the term reads the action given, not data.ctrl
    CHECK(reward_at(t, s, 0.5f) == doctest::Approx((4 + 0.75) / 5).epsilon(1e-12));
    CHECK(reward_at(t, s, 3.0f) == doctest::Approx(0.8).epsilon(1e-12));  // |u| >= 1: the term is 0
    // hanging, 2 m off centre, pole spinning at 5 rad/s
    s.set({2.0, kPi}, {0, 5.0});
    CHECK(reward_at(t, s, 0.f) == doctest::Approx(0.0).scale(1.0).epsilon(1e-12));
    s.set({2.0, kPi / 2}, {0, 5.0});
    CHECK(reward_at(t, s, 0.f) == doctest::Approx(0.5 * 0.55 * 0.55).epsilon(1e-9));
  }
  SUBCASE("acrobot: the tip within the target's radius 0.2") {
    auto sparse = make_task("AcrobotSwingupSparse-v1"), dense = make_task("AcrobotSwingup-v1");
    State s(*sparse), sd(*dense);
    // elbow 0: the tip is 4 sin(a/2) from the target
    const double a = 2 * std::asin(0.05);
    CHECK(reward_at(sparse, s.set({a - eps, 0})) == 1.0);
    CHECK(reward_at(sparse, s.set({a + eps, 0})) == 0.0);
    CHECK(reward_at(dense, sd.set({a - eps, 0})) == 1.0);
    const double a2 = 2 * std::asin(1.2 / 4);  // d = 1.2: one margin out
    CHECK(reward_at(dense, sd.set({a2, 0})) == doctest::Approx(0.1).epsilon(1e-9));
    CHECK(reward_at(sparse, s.set({a2, 0})) == 0.0);
  }
  SUBCASE("ball_in_cup: the ball's centre strictly inside the shrunk target box") {
    auto t = make_task("BallInCupCatch-v1");
    State s(*t);
    // the target's centre: world (cup_x, 0.55 + cup_z); the ball's: (ball_x, 0.2 + ball_z)
    CHECK(reward_at(t, s.set({0, 0, 0, 0.35})) == 1.0);
    CHECK(reward_at(t, s.set({0, 0, 0.025 - eps, 0.35})) == 1.0);
    CHECK(reward_at(t, s.set({0, 0, 0.025, 0.35})) == 0.0);
    CHECK(reward_at(t, s.set({0, 0, -0.025, 0.35})) == 0.0);
    CHECK(reward_at(t, s.set({0, 0, 0, 0.35 + 0.025 - eps})) == 1.0);
    CHECK(reward_at(t, s.set({0, 0, 0, 0.35 + 0.025 + eps})) == 0.0);
    CHECK(reward_at(t, s.set({0, 0, 0, 0.35 - 0.025 + eps})) == 1.0);
    CHECK(reward_at(t, s.set({0.1, -0.05, 0.1, 0.3})) == 1.0);  // the cup moved with the ball
    CHECK(reward_at(t, s.set({0, 0, 0, 0.35 - 0.0174})) == 1.0);  // resting on the cup's floor
  }
  SUBCASE("reacher: finger to target <= target radius + finger radius") {
    for (const auto& [id, th] : {std::pair{"ReacherHard-v1", 0.025}, std::pair{"ReacherEasy-v1", 0.06}}) {
      CAPTURE(id);
      auto t = make_task(id);
      State s(*t);
      // joints at 0: the finger at (0.24, 0)
      CHECK(reward_at(t, s.set({0, 0}, {}, {0.24 - th + eps, 0})) == 1.0);
      CHECK(reward_at(t, s.set({0, 0}, {}, {0.24 - th - eps, 0})) == 0.0);
      CHECK(reward_at(t, s.set({0, 0}, {}, {0.24, th - eps})) == 1.0);
      CHECK(reward_at(t, s.set({0, 0}, {}, {0.24, th + eps})) == 0.0);
    }
  }
}

TEST_CASE("DMC resets: dm_control's distributions (moments over many draws)") {
  constexpr int kN = 4000;
  const auto starts = [&](const char* id, const std::vector<std::string>& over = {}) {
    // 8 envs reset kN / 8 times: each reset a new episode from each env's stream
    auto task = make_task(id, over);
    EnvPool pool(task, {.n_env = 8, .n_threads = 2, .seed = 11});
    std::vector<SlotRecord> r;
    for (int k = 0; k < kN / 8; ++k) {
      pool.reset();
      for (int e = 0; e < 8; ++e) r.push_back(pool.save_slot(e));
    }
    return std::pair{task, r};
  };
  const auto moments = [](const std::vector<double>& v) {
    double m = 0, s = 0;
    for (double x : v) m += x;
    m /= static_cast<double>(v.size());
    for (double x : v) s += (x - m) * (x - m);
    return std::pair{m, std::sqrt(s / static_cast<double>(v.size()))};
  };
  const double se_u = 2 * kPi / std::sqrt(12.0) / std::sqrt(kN);  // standard error of a U[-pi, pi) mean
  SUBCASE("pendulum: hinge ~ U[-pi, pi), at rest") {
    auto [task, r] = starts("PendulumSwingup-v1");
    std::vector<double> q;
    for (const auto& s : r) {
      q.push_back(s.mj_state[1]);
      CHECK(s.mj_state[2] == 0.0);
      CHECK(s.mj_state[1] >= -kPi);
      CHECK(s.mj_state[1] < kPi);
    }
    const auto [m, sd] = moments(q);
    CHECK(std::abs(m) < 4 * se_u);
    CHECK(sd == doctest::Approx(2 * kPi / std::sqrt(12.0)).epsilon(0.03));
  }
  SUBCASE("cartpole: the pole hanging, slider and velocities 0.01 N(0, 1)") {
    auto [task, r] = starts("CartpoleSwingupSparse-v1");
    std::vector<double> x, th, v0, v1;
    for (const auto& s : r) {
      x.push_back(s.mj_state[1]);
      th.push_back(s.mj_state[2]);
      v0.push_back(s.mj_state[3]);
      v1.push_back(s.mj_state[4]);
    }
    for (auto* v : {&x, &th, &v0, &v1}) {
      const auto [m, sd] = moments(*v);
      const double centre = v == &th ? kPi : 0.0;
      CHECK(std::abs(m - centre) < 4 * 0.01 / std::sqrt(kN));
      CHECK(sd == doctest::Approx(0.01).epsilon(0.04));
    }
  }
  SUBCASE("acrobot: both angles ~ U[-pi, pi), at rest") {
    auto [task, r] = starts("AcrobotSwingupSparse-v1");
    std::vector<double> a, b;
    for (const auto& s : r) {
      a.push_back(s.mj_state[1]);
      b.push_back(s.mj_state[2]);
      CHECK(s.mj_state[3] == 0.0);
    }
    for (auto* v : {&a, &b}) {
      const auto [m, sd] = moments(*v);
      CHECK(std::abs(m) < 4 * se_u);
      CHECK(sd == doctest::Approx(2 * kPi / std::sqrt(12.0)).epsilon(0.03));
    }
  }
  SUBCASE("ball_in_cup: the ball in its box, never in contact, the cup at rest at 0") {
    auto [task, r] = starts("BallInCupCatch-v1");
    const mjModel* m = task->model();
    MjDataPtr d(mj_makeData(m));
    std::vector<double> bx, bz;
    for (const auto& s : r) {
      CHECK(s.mj_state[1] == 0.0);
      CHECK(s.mj_state[2] == 0.0);
      bx.push_back(s.mj_state[3]);
      bz.push_back(s.mj_state[4]);
      mj_state_load(m, d.get(), s.mj_state);
      mj_forward(m, d.get());
      CHECK(d->ncon == 0);
      CHECK(d->ten_length[0] < 0.3);
    }
    // uniform draws with the contact region (inside the cup's walls) cut out: the ranges hold,
    // x stays symmetric
    for (double v : bx) CHECK((v >= -0.2 && v < 0.2));
    for (double v : bz) CHECK((v >= 0.2 && v < 0.5));
    CHECK(std::abs(moments(bx).first) < 4 * 0.4 / std::sqrt(12.0) / std::sqrt(kN));
  }
  SUBCASE("reacher: the joint randomiser and the target annulus") {
    auto [task, r] = starts("ReacherHard-v1");
    std::vector<double> sh, wr, rad, tx;
    for (const auto& s : r) {
      sh.push_back(s.mj_state[1]);
      wr.push_back(s.mj_state[2]);
      const auto lay = mj_state_layout(task->model());
      size_t off = 0;
      for (const auto& [f, n] : lay) {
        if (f == "userdata") break;
        off += static_cast<size_t>(n);
      }
      const double x = s.mj_state[off], y = s.mj_state[off + 1];
      rad.push_back(std::hypot(x, y));
      tx.push_back(x);
    }
    const double w = 160 * kPi / 180;
    for (double v : wr) CHECK((v >= -w && v < w));
    for (double v : rad) CHECK((v >= 0.05 - 1e-12 && v < 0.2 + 1e-12));
    CHECK(moments(rad).first == doctest::Approx(0.125).epsilon(0.02));
    CHECK(moments(rad).second == doctest::Approx(0.15 / std::sqrt(12.0)).epsilon(0.04));
    CHECK(std::abs(moments(tx).first) < 4 * 0.1 / std::sqrt(kN));
    CHECK(moments(wr).second == doctest::Approx(2 * w / std::sqrt(12.0)).epsilon(0.03));
    CHECK(std::abs(moments(sh).first) < 4 * se_u);
  }
}

TEST_CASE("DMC resets without draws, Reacher's target set by parameters") {
  auto t = make_task("ReacherHard-v1", {"target_x=0.1", "target_y=-0.05"});
  EnvPool pool(t, {.n_env = 3, .n_threads = 1, .seed = 2});
  const Batch& b = pool.reset();
  for (int e = 0; e < 3; ++e) {
    const auto obs = b.obs_row(e);
    // to_target = target - finger, the finger from the joint angles
    const double fx = 0.12 * (std::cos(obs[0]) + std::cos(obs[0] + obs[1]));
    const double fy = 0.12 * (std::sin(obs[0]) + std::sin(obs[0] + obs[1]));
    CHECK(obs[2] == doctest::Approx(0.1 - fx).epsilon(1e-6));
    CHECK(obs[3] == doctest::Approx(-0.05 - fy).epsilon(1e-6));
  }
  CHECK_THROWS_WITH_AS(make_task("ReacherHard-v1", {"target_x=0.1"}), doctest::Contains("set both"), Error);
  CHECK_THROWS_WITH_AS(make_task("ReacherHard-v1", {"target_x=0.5", "target_y=0"}), doctest::Contains("set both"),
                       Error);
  // reset_noise_scale = 0: each draw at its centre
  const auto first_obs = [](const char* id) {
    auto task = make_task(id, {"reset_noise_scale=0"});
    EnvPool p(task, {.n_env = 1, .n_threads = 1, .seed = 2});
    const auto o = p.reset().obs_row(0);
    return std::vector<float>(o.begin(), o.end());
  };
  CHECK(first_obs("PendulumSwingup-v1") == std::vector<float>{1.f, 0.f, 0.f});
  const auto cp = first_obs("CartpoleSwingupSparse-v1");
  CHECK(cp[1] == -1.f);
  const auto bic = first_obs("BallInCupCatch-v1");
  CHECK(bic[3] == 0.35f);
  const auto re = first_obs("ReacherEasy-v1");
  CHECK(re[2] == doctest::Approx(-0.24).epsilon(1e-6));
  CHECK(re[3] == doctest::Approx(-0.125).epsilon(1e-6));
}

TEST_CASE("DMC tasks at action repeat 2: state completeness and thread-count independence") {
  // (at the defaults: tests/envs/conformance_test.cpp)
  for (const char* id : kIds) {
    check_state_completeness(id, {"action_repeat=2"});
    check_threads_independent(id, {"max_episode_steps=30", "action_repeat=2"}, 5, 70);
  }
}

TEST_CASE("DMC visitation planes: angles unwrapped, positions from the observation") {
  const auto plane = [](const char* id, std::vector<float> obs) {
    auto t = make_task(id);
    double xy[2];
    t->info().visit_plane.derive(obs.data(), xy);
    return std::pair{xy[0], xy[1]};
  };
  const double a = 2.5;
  auto [p0, p1] = plane("PendulumSwingup-v1", {static_cast<float>(std::cos(a)), static_cast<float>(std::sin(a)), 3.f});
  CHECK(p0 == doctest::Approx(a).epsilon(1e-6));
  CHECK(p1 == 3.0);
  auto [c0, c1] = plane("CartpoleSwingupSparse-v1", {0.5f, -1.f, 0.f, 0.f, 0.f});
  CHECK(std::abs(c0) == doctest::Approx(kPi).epsilon(1e-6));
  CHECK(c1 == 0.5);
  // acrobot: shoulder 2.0, elbow 2.5 -> the lower link's absolute angle 4.5 wraps; the elbow is recovered
  const float s1 = static_cast<float>(std::sin(2.0)), s2 = static_cast<float>(std::sin(4.5));
  const float k1 = static_cast<float>(std::cos(2.0)), k2 = static_cast<float>(std::cos(4.5));
  auto [a0, a1] = plane("AcrobotSwingupSparse-v1", {s1, s2, k1, k2, 0.f, 0.f});
  CHECK(a0 == doctest::Approx(2.0).epsilon(1e-6));
  CHECK(a1 == doctest::Approx(2.5).epsilon(1e-6));
  auto [b0, b1] = plane("BallInCupCatch-v1", {0.1f, -0.05f, 0.1f, 0.35f, 0, 0, 0, 0});
  CHECK(b0 == doctest::Approx(0.0).scale(1.0).epsilon(1e-7));
  CHECK(b1 == doctest::Approx(0.0).scale(1.0).epsilon(1e-7));
  auto [r0, r1] = plane("ReacherHard-v1", {static_cast<float>(kPi / 2), 0.f, 0, 0, 0, 0});
  CHECK(r0 == doctest::Approx(0.0).scale(1.0).epsilon(1e-6));
  CHECK(r1 == doctest::Approx(0.24).epsilon(1e-6));
}
