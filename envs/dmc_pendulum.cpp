// PendulumSwingup-v1: dm_control's pendulum-swingup (suite/pendulum.py; facts in docs/tasks.md §14.2).
//   obs    = [R_zz, R_xz] of the pole (cos, sin of the hinge angle; 0 = upright), hinge velocity  (3)
//   reward = 1 while the pole is within 8 degrees of upright (cos >= cos 8 deg), else 0
//   start  = hinge ~ U[-pi, pi), at rest; Euler, dt 0.02, one physics step per dm_control step
#include <cmath>
#include <numbers>

#include "envs/assets.hpp"
#include "envs/dmc.hpp"

namespace curio {
namespace {

class PendulumSwingup final : public dmc::DmcTask {
 public:
  explicit PendulumSwingup(const ParamSet& p) : DmcTask("PendulumSwingup-v1", assets::dmc_pendulum_xml(), 3, 1, p) {
    pole_ = body_id("pole");
    info_.positive_reward_is_goal = true;
    // pole angle x angular velocity (the angle unwrapped from the observation's cos / sin)
    info_.visit_plane = {.x_lo = -std::numbers::pi, .x_hi = std::numbers::pi, .y_lo = -10, .y_hi = 10,
                         .derive = [](const float* o, double* xy) {
                           xy[0] = dmc::angle(o[0], o[1]);
                           xy[1] = o[2];
                         },
                         .x_name = "pole angle (rad, 0 upright)", .y_name = "angular velocity (rad/s)"};
  }

  void observe(const Slot& s, float* obs) const override {
    const mjData* d = s.data.get();
    obs[0] = static_cast<float>(xmat(d, pole_, 2, 2));
    obs[1] = static_cast<float>(xmat(d, pole_, 0, 2));
    obs[2] = static_cast<float>(d->qvel[0]);
  }

 protected:
  void draw_start(mjData* d, Rng& rng) const override { d->qpos[0] = rng.uniform(-std::numbers::pi, std::numbers::pi); }

  double task_reward(const mjData* d, const float*) const override {
    return dmc::tolerance(xmat(d, pole_, 2, 2), kCosBound, 1.0);
  }

 private:
  static constexpr double kCosBound = 0.9902680687415704;  // cos(8 degrees)
  int pole_;
};

}  // namespace

ParamSet dmc_pendulum_swingup_params() { return dmc::params("PendulumSwingup-v1"); }
std::shared_ptr<const Task> make_dmc_pendulum_swingup(const ParamSet& p) {
  return std::make_shared<PendulumSwingup>(p);
}

}  // namespace curio
