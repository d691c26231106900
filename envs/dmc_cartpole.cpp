// CartpoleSwingup-v1 and CartpoleSwingupSparse-v1: dm_control's cartpole-swingup and
// cartpole-swingup_sparse (suite/cartpole.py; facts in docs/tasks.md §14.3).
//   obs    = cart x, [R_zz, R_xz] of the pole (cos, sin; 0 = upright), qvel (cart, pole)  (5)
//   sparse = 1 while |x| <= 0.25 and cos >= 0.995 (both inclusive), else 0
//   dense  = (cos + 1)/2 x (4 + quadratic(u, margin 1))/5 x (1 + gaussian(pole velocity, margin 5))/2
//            x (1 + gaussian(x, margin 2))/2, u the raw action (dm_control reads data.ctrl unclamped)
//   start  = slider 0.01 N(0,1), hinge pi + 0.01 N(0,1), qvel 0.01 N(0,1) each; RK4, dt 0.01
#include <numbers>

#include "envs/assets.hpp"
#include "envs/dmc.hpp"

namespace curio {
namespace {

class CartpoleSwingup final : public dmc::DmcTask {
 public:
  CartpoleSwingup(const ParamSet& p, bool sparse)
      : DmcTask(sparse ? "CartpoleSwingupSparse-v1" : "CartpoleSwingup-v1", assets::dmc_cartpole_xml(), 5, 1, p),
        sparse_(sparse) {
    pole_ = body_id("pole_1");
    info_.positive_reward_is_goal = sparse;
    // pole angle x cart position (the angle unwrapped from the observation's cos / sin)
    info_.visit_plane = {.x_lo = -std::numbers::pi, .x_hi = std::numbers::pi, .y_lo = -2, .y_hi = 2,
                         .derive = [](const float* o, double* xy) {
                           xy[0] = dmc::angle(o[1], o[2]);
                           xy[1] = o[0];
                         },
                         .x_name = "pole angle (rad, 0 upright)", .y_name = "cart position (m)"};
  }

  void observe(const Slot& s, float* obs) const override {
    const mjData* d = s.data.get();
    obs[0] = static_cast<float>(d->qpos[0]);
    obs[1] = static_cast<float>(xmat(d, pole_, 2, 2));
    obs[2] = static_cast<float>(xmat(d, pole_, 0, 2));
    obs[3] = static_cast<float>(d->qvel[0]);
    obs[4] = static_cast<float>(d->qvel[1]);
  }

 protected:
  void draw_start(mjData* d, Rng& rng) const override {
    d->qpos[0] = 0.01 * rng.normal();
    d->qpos[1] = std::numbers::pi + 0.01 * rng.normal();
    d->qvel[0] = 0.01 * rng.normal();
    d->qvel[1] = 0.01 * rng.normal();
  }
  // the swing-up's start without noise: the pole hanging straight down, at rest
  void fixed_start(mjData* d) const override { d->qpos[1] = std::numbers::pi; }

  double task_reward(const mjData* d, const float* raw) const override {
    using dmc::Sigmoid;
    using dmc::tolerance;
    const double x = d->qpos[0], cos_pole = xmat(d, pole_, 2, 2);
    if (sparse_) return tolerance(x, -0.25, 0.25) * tolerance(cos_pole, 0.995, 1.0);
    const double upright = (cos_pole + 1.0) / 2.0;
    const double centered = (1.0 + tolerance(x, 0.0, 0.0, 2.0)) / 2.0;
    const double small_control = (4.0 + tolerance(raw[0], 0.0, 0.0, 1.0, Sigmoid::kQuadratic, 0.0)) / 5.0;
    const double small_velocity = (1.0 + tolerance(d->qvel[1], 0.0, 0.0, 5.0)) / 2.0;
    return upright * small_control * small_velocity * centered;
  }

 private:
  bool sparse_;
  int pole_;
};

}  // namespace

ParamSet dmc_cartpole_swingup_params() { return dmc::params("CartpoleSwingup-v1"); }
ParamSet dmc_cartpole_swingup_sparse_params() { return dmc::params("CartpoleSwingupSparse-v1"); }
std::shared_ptr<const Task> make_dmc_cartpole_swingup(const ParamSet& p) {
  return std::make_shared<CartpoleSwingup>(p, false);
}
std::shared_ptr<const Task> make_dmc_cartpole_swingup_sparse(const ParamSet& p) {
  return std::make_shared<CartpoleSwingup>(p, true);
}

}  // namespace curio
