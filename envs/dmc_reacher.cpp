// ReacherEasy-v1 and ReacherHard-v1: dm_control's reacher-easy and reacher-hard (suite/reacher.py;
// facts in docs/tasks.md §14.6).
//   obs    = qpos [shoulder, wrist] (raw angles), target xy - finger xy, qvel  (6)
//   reward = 1 while |finger - target| (xy) <= target radius + finger radius (easy 0.05 + 0.01,
//            hard 0.015 + 0.01), else 0
//   start  = shoulder ~ U[-pi, pi), wrist ~ U[-160, 160) degrees, then the target at angle
//            a ~ U[0, 2 pi), radius r ~ U[0.05, 0.2): (r sin a, r cos a); at rest; Euler, dt 0.02
// dm_control moves the target geom in the model every episode; curio's model is shared by all envs,
// so each env's target lives in its own mjData's userdata (part of the state record) and the
// target geom is decoration (contacts are off: it has no physical effect).
#include <cmath>
#include <limits>
#include <numbers>

#include "engine/error.hpp"
#include "envs/assets.hpp"
#include "envs/dmc.hpp"

namespace curio {
namespace {

class Reacher final : public dmc::DmcTask {
 public:
  Reacher(const ParamSet& p, bool hard)
      : DmcTask(hard ? "ReacherHard-v1" : "ReacherEasy-v1", assets::dmc_reacher_xml(), 6, 1, p) {
    const mjModel* m = model();
    finger_ = geom_id("finger");
    wrist_lo_ = m->jnt_range[2 * 1];
    wrist_hi_ = m->jnt_range[2 * 1 + 1];
    threshold_ = (hard ? 0.015 : 0.05) + m->geom_size[3 * finger_];
    target_x_ = p.get("target_x");
    target_y_ = p.get("target_y");
    const auto outside = [](double v) { return !std::isinf(v) && std::abs(v) > 0.3; };
    if (std::isinf(target_x_) != std::isinf(target_y_) || outside(target_x_) || outside(target_y_))
      throw Error(info_.id + ": target_x = " + std::to_string(target_x_) + ", target_y = " + std::to_string(target_y_) +
                  ": set both inside the arena [-0.3, 0.3] or neither (inf: drawn every episode)");
    info_.positive_reward_is_goal = true;
    // the finger's xy from the joint angles (arm 0.12 m, finger 0.12 m beyond the wrist)
    info_.visit_plane = {.x_lo = -0.25, .x_hi = 0.25, .y_lo = -0.25, .y_hi = 0.25,
                         .derive = [](const float* o, double* xy) {
                           const double s = o[0], w = static_cast<double>(o[0]) + o[1];
                           xy[0] = kLink * (std::cos(s) + std::cos(w));
                           xy[1] = kLink * (std::sin(s) + std::sin(w));
                         },
                         .x_name = "finger x (m)", .y_name = "finger y (m)"};
  }

  void observe(const Slot& s, float* obs) const override {
    const mjData* d = s.data.get();
    const double* f = d->geom_xpos + 3 * finger_;
    obs[0] = static_cast<float>(d->qpos[0]);
    obs[1] = static_cast<float>(d->qpos[1]);
    obs[2] = static_cast<float>(d->userdata[0] - f[0]);
    obs[3] = static_cast<float>(d->userdata[1] - f[1]);
    obs[4] = static_cast<float>(d->qvel[0]);
    obs[5] = static_cast<float>(d->qvel[1]);
  }

 protected:
  // dm_control's order: the joint randomiser (shoulder unlimited, wrist in its range), then the
  // target's angle and radius (skipped when target_x / target_y are given)
  void draw_start(mjData* d, Rng& rng) const override {
    d->qpos[0] = rng.uniform(-std::numbers::pi, std::numbers::pi);
    d->qpos[1] = rng.uniform(wrist_lo_, wrist_hi_);
    if (!std::isinf(target_x_)) {
      place_target(d, target_x_, target_y_);
      return;
    }
    const double a = rng.uniform(0.0, 2 * std::numbers::pi);
    const double r = rng.uniform(0.05, 0.20);
    place_target(d, r * std::sin(a), r * std::cos(a));
  }
  // the centre of the draws: joints at 0, the target at angle pi, radius 0.125: (0, -0.125)
  void fixed_start(mjData* d) const override {
    if (!std::isinf(target_x_))
      place_target(d, target_x_, target_y_);
    else
      place_target(d, 0.0, -0.125);
  }

  double task_reward(const mjData* d, const float*) const override {
    const double* f = d->geom_xpos + 3 * finger_;
    const double dx = d->userdata[0] - f[0], dy = d->userdata[1] - f[1];
    return dmc::tolerance(std::sqrt(dx * dx + dy * dy), 0.0, threshold_);
  }

 private:
  static void place_target(mjData* d, double x, double y) {
    d->userdata[0] = x;
    d->userdata[1] = y;
  }
  static constexpr double kLink = 0.12;
  int finger_;
  double wrist_lo_, wrist_hi_, threshold_, target_x_, target_y_;
};

ParamSet reacher_params(const char* id) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  return dmc::params(id, {{"target_x", kInf, -0.3, kInf, "target x (m); inf: drawn every episode (set with target_y)"},
                          {"target_y", kInf, -0.3, kInf, "target y (m); inf: drawn every episode (set with target_x)"}});
}

}  // namespace

ParamSet dmc_reacher_easy_params() { return reacher_params("ReacherEasy-v1"); }
ParamSet dmc_reacher_hard_params() { return reacher_params("ReacherHard-v1"); }
std::shared_ptr<const Task> make_dmc_reacher_easy(const ParamSet& p) { return std::make_shared<Reacher>(p, false); }
std::shared_ptr<const Task> make_dmc_reacher_hard(const ParamSet& p) { return std::make_shared<Reacher>(p, true); }

}  // namespace curio
