// AcrobotSwingup-v1 and AcrobotSwingupSparse-v1: dm_control's acrobot-swingup and
// acrobot-swingup_sparse (suite/acrobot.py; facts in docs/tasks.md §14.4).
//   obs    = [R_xz upper, R_xz lower, R_zz upper, R_zz lower] (sines, cosines of the links' absolute
//            angles), qvel (shoulder, elbow)  (6)
//   d      = distance from the tip site to the target site (radius 0.2, 4 m up)
//   sparse = 1 while d <= 0.2, else 0;   dense = 1 while d <= 0.2, else 0.1^((d - 0.2)^2)
//   start  = (shoulder, elbow) ~ U[-pi, pi)^2, at rest; RK4, dt 0.01, no constraints
#include <numbers>

#include "envs/assets.hpp"
#include "envs/dmc.hpp"

namespace curio {
namespace {

class AcrobotSwingup final : public dmc::DmcTask {
 public:
  AcrobotSwingup(const ParamSet& p, bool sparse)
      : DmcTask(sparse ? "AcrobotSwingupSparse-v1" : "AcrobotSwingup-v1", assets::dmc_acrobot_xml(), 6, 1, p),
        sparse_(sparse) {
    upper_ = body_id("upper_arm");
    lower_ = body_id("lower_arm");
    tip_ = site_id("tip");
    target_ = site_id("target");
    radius_ = model()->site_size[3 * target_];
    info_.positive_reward_is_goal = sparse;
    // shoulder x elbow angle, unwrapped from the observation's sines and cosines
    constexpr double kPi = std::numbers::pi;
    info_.visit_plane = {.x_lo = -kPi, .x_hi = kPi, .y_lo = -kPi, .y_hi = kPi,
                         .derive = [](const float* o, double* xy) {
                           const double shoulder = dmc::angle(o[2], o[0]);
                           xy[0] = shoulder;
                           xy[1] = dmc::wrap_angle(dmc::angle(o[3], o[1]) - shoulder);
                         },
                         .x_name = "shoulder angle (rad, 0 upright)", .y_name = "elbow angle (rad)"};
  }

  void observe(const Slot& s, float* obs) const override {
    const mjData* d = s.data.get();
    obs[0] = static_cast<float>(xmat(d, upper_, 0, 2));
    obs[1] = static_cast<float>(xmat(d, lower_, 0, 2));
    obs[2] = static_cast<float>(xmat(d, upper_, 2, 2));
    obs[3] = static_cast<float>(xmat(d, lower_, 2, 2));
    obs[4] = static_cast<float>(d->qvel[0]);
    obs[5] = static_cast<float>(d->qvel[1]);
  }

 protected:
  void draw_start(mjData* d, Rng& rng) const override {
    d->qpos[0] = rng.uniform(-std::numbers::pi, std::numbers::pi);
    d->qpos[1] = rng.uniform(-std::numbers::pi, std::numbers::pi);
  }

  double task_reward(const mjData* d, const float*) const override {
    const double* a = d->site_xpos + 3 * tip_;
    const double* b = d->site_xpos + 3 * target_;
    const double dist = std::sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) +
                                  (a[2] - b[2]) * (a[2] - b[2]));
    return dmc::tolerance(dist, 0.0, radius_, sparse_ ? 0.0 : 1.0);
  }

 private:
  bool sparse_;
  int upper_, lower_, tip_, target_;
  double radius_;
};

}  // namespace

ParamSet dmc_acrobot_swingup_params() { return dmc::params("AcrobotSwingup-v1"); }
ParamSet dmc_acrobot_swingup_sparse_params() { return dmc::params("AcrobotSwingupSparse-v1"); }
std::shared_ptr<const Task> make_dmc_acrobot_swingup(const ParamSet& p) {
  return std::make_shared<AcrobotSwingup>(p, false);
}
std::shared_ptr<const Task> make_dmc_acrobot_swingup_sparse(const ParamSet& p) {
  return std::make_shared<AcrobotSwingup>(p, true);
}

}  // namespace curio
