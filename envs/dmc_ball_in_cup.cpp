// BallInCupCatch-v1: dm_control's ball_in_cup-catch (suite/ball_in_cup.py; facts in docs/tasks.md §14.5).
//   obs    = qpos [cup_x, cup_z, ball_x, ball_z] (slide displacements from the bodies' rest
//            positions), qvel  (8)
//   reward = 1 while the ball's centre is strictly inside the target box shrunk by the ball's radius
//            (|dx| < 0.05 - 0.025 and |dz| < 0.05 - 0.025, world frame), else 0
//   start  = ball_x ~ U[-0.2, 0.2), ball_z ~ U[0.2, 0.5), drawn again until no contact; cup at rest
//            at qpos0; Euler, dt 0.002, 10 physics steps per dm_control step (0.02 s)
#include "envs/assets.hpp"
#include "envs/dmc.hpp"

namespace curio {
namespace {

class BallInCupCatch final : public dmc::DmcTask {
 public:
  explicit BallInCupCatch(const ParamSet& p) : DmcTask("BallInCupCatch-v1", assets::dmc_ball_in_cup_xml(), 8, 10, p) {
    const mjModel* m = model();
    ball_ = body_id("ball");
    target_ = site_id("target");
    const int ball_geom = geom_id("ball");
    half_x_ = m->site_size[3 * target_] - m->geom_size[3 * ball_geom];
    half_z_ = m->site_size[3 * target_ + 2] - m->geom_size[3 * ball_geom];
    info_.positive_reward_is_goal = true;
    // the ball's position relative to the cup (world x, z of the ball body minus the cup body's)
    info_.visit_plane = {.x_lo = -0.35, .x_hi = 0.35, .y_lo = -0.45, .y_hi = 0.25,
                         .derive = [](const float* o, double* xy) {
                           xy[0] = static_cast<double>(o[2]) - o[0];
                           xy[1] = (kBallRestZ + o[3]) - (kCupRestZ + o[1]);
                         },
                         .x_name = "ball x - cup x (m)", .y_name = "ball z - cup z (m)"};
  }

  void observe(const Slot& s, float* obs) const override {
    const mjData* d = s.data.get();
    for (int i = 0; i < 4; ++i) obs[i] = static_cast<float>(d->qpos[i]);
    for (int i = 0; i < 4; ++i) obs[4 + i] = static_cast<float>(d->qvel[i]);
  }

 protected:
  // dm_control draws until the ball touches nothing (mj_forward's contacts; at most a few draws:
  // about 18 % are rejected)
  void draw_start(mjData* d, Rng& rng) const override {
    const mjModel* m = model();
    do {
      d->qpos[2] = rng.uniform(-0.2, 0.2);
      d->qpos[3] = rng.uniform(0.2, 0.5);
      mj_forward(m, d);
    } while (d->ncon > 0);
  }
  // the centre of the draw: the ball 0.35 above its rest position (inside the cup, touching nothing)
  void fixed_start(mjData* d) const override { d->qpos[3] = 0.35; }

  double task_reward(const mjData* d, const float*) const override {
    const double dx = d->site_xpos[3 * target_] - d->xpos[3 * ball_];
    const double dz = d->site_xpos[3 * target_ + 2] - d->xpos[3 * ball_ + 2];
    return std::abs(dx) < half_x_ && std::abs(dz) < half_z_ ? 1.0 : 0.0;
  }

 private:
  static constexpr double kCupRestZ = 0.6, kBallRestZ = 0.2;  // the bodies' positions in the MJCF
  int ball_, target_;
  double half_x_, half_z_;
};

}  // namespace

ParamSet dmc_ball_in_cup_catch_params() { return dmc::params("BallInCupCatch-v1"); }
std::shared_ptr<const Task> make_dmc_ball_in_cup_catch(const ParamSet& p) {
  return std::make_shared<BallInCupCatch>(p);
}

}  // namespace curio
