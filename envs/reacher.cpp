// Reacher-v4 (Gymnasium mujoco/reacher_v4.py semantics; facts in docs/tasks.md §1, §9) and Reacher-v5
// (reacher_v5.py, docs/tasks.md §9.1): v5 takes the distance after the physics step, drops the
// always-zero z of the fingertip - target vector (10 entries) and adds the frame_skip parameter;
// the reset is v4's.
//   obs        = cos(qpos[0:2]), sin(qpos[0:2]), qpos[2:4] (target x, y), qvel[0:2],
//                xpos(fingertip) - xpos(target) (3, z always 0; v5: x, y only)   (11; v5: 10)
//   reward     = -reward_dist_weight |fingertip - target| - reward_control_weight sum(a^2),
//                the distance taken BEFORE the physics step (v4): the body xpos the previous step's
//                last substep (or the reset's mj_forward) left, kept in the carry; v5: the 3-d
//                distance of the xpos the step left (lagging, docs/tasks.md §1.4), as observed
//   never terminates; time limit 50
//   reset      qpos = qpos0 + U[-s, s] (all 4), s = reset_noise_scale (0.1); then the target is
//              overwritten by a goal g ~ U[-0.2, 0.2]^2 rejected until |g| < 0.2 (the target's world
//              xy is g); qvel = U[-v, v] on the arm, v = reset_qvel_noise_scale (0.005), 0 on the target.
//              reset_noise_scale = 0 skips all of it: qpos0 (target at (0.1, -0.1)), qvel 0
// RK4, timestep 0.01, frame_skip 2, dt 0.02.
#include <cmath>

#include "envs/assets.hpp"
#include "envs/gym_version.hpp"
#include "envs/registry.hpp"

namespace curio {
namespace {

class Reacher final : public MjTask {
 public:
  Reacher(const ParamSet& p, GymVersion v)
      : MjTask(gym_id("Reacher", v), assets::reacher_xml(), /*obs_dim=*/v == GymVersion::kV5 ? 10 : 11,
               frame_skip_of(p, 2), static_cast<int>(p.get("max_episode_steps")), /*rne_post_constraint=*/false),
        fingertip_(body_id("fingertip")),
        target_(body_id("target")),
        post_step_(v == GymVersion::kV5) {
    params_ = p;
    dist_weight_ = p.get("reward_dist_weight");
    ctrl_weight_ = p.get("reward_control_weight");
    qvel_noise_ = p.get("reset_qvel_noise_scale");
  }

  void observe(const Slot& s, float* obs) const override {
    const mjData* d = s.data.get();
    obs[0] = static_cast<float>(std::cos(d->qpos[0]));
    obs[1] = static_cast<float>(std::cos(d->qpos[1]));
    obs[2] = static_cast<float>(std::sin(d->qpos[0]));
    obs[3] = static_cast<float>(std::sin(d->qpos[1]));
    obs[4] = static_cast<float>(d->qpos[2]);
    obs[5] = static_cast<float>(d->qpos[3]);
    obs[6] = static_cast<float>(d->qvel[0]);
    obs[7] = static_cast<float>(d->qvel[1]);
    for (int k = 0; k < info_.obs_dim - 8; ++k)
      obs[8 + k] = static_cast<float>(d->xpos[3 * fingertip_ + k] - d->xpos[3 * target_ + k]);
  }

 protected:
  void reset_model(mjData* d, Rng& rng) const override {
    const mjModel* m = model();
    const double s = reset_noise_scale();
    for (int i = 0; i < m->nq; ++i) d->qpos[i] += rng.uniform(-s, s);
    // goal by rejection inside the disc of radius 0.2
    double gx, gy;
    do {
      gx = rng.uniform(-0.2, 0.2);
      gy = rng.uniform(-0.2, 0.2);
    } while (!(std::sqrt(gx * gx + gy * gy) < 0.2));
    d->qpos[2] = gx;
    d->qpos[3] = gy;
    for (int i = 0; i < 2; ++i) d->qvel[i] += rng.uniform(-qvel_noise_, qvel_noise_);
    d->qvel[2] = d->qvel[3] = 0.0;
  }

  // fingertip - target from the arrays as they stand (lagging after a step)
  void record_carry(const mjData* d, std::array<double, kCarryDim>& carry) const override {
    for (int k = 0; k < 3; ++k) carry[k] = d->xpos[3 * fingertip_ + k] - d->xpos[3 * target_ + k];
  }

  StepOutcome reward(const mjData* d, const std::array<double, kCarryDim>& before, const float* raw) const override {
    // v4: the vector carried from before the step; v5: the one this step left (recorded the same way)
    std::array<double, kCarryDim> after{};
    if (post_step_) record_carry(d, after);
    const std::array<double, kCarryDim>& vec = post_step_ ? after : before;
    const double dist = std::sqrt(vec[0] * vec[0] + vec[1] * vec[1] + vec[2] * vec[2]);
    return {-dist_weight_ * dist - ctrl_weight_ * sum_sq(raw, info_.act_dim), false};
  }

 private:
  int fingertip_, target_;
  bool post_step_;  // v5: the distance after the physics step
  double dist_weight_, ctrl_weight_, qvel_noise_;
};

}  // namespace

static ParamSet reacher_param_set(GymVersion v) {
  const bool v5 = v == GymVersion::kV5;
  std::vector<ParamDef> defs = {
      {"reward_dist_weight", 1.0, -1e6, 1e6,
       v5 ? "weight of the post-step fingertip-target distance penalty"
          : "weight of the pre-step fingertip-target distance penalty"},
      {"reward_control_weight", 1.0, 0.0, 1e6, "weight of the control cost sum(a^2) on the raw action"},
      {"reset_noise_scale", 0.1, 0.0, 10.0, "qpos += U[-s, s] before the goal draw; 0 starts at qpos0 / qvel0 (no goal draw)"},
      {"reset_qvel_noise_scale", 0.005, 0.0, 10.0, "arm qvel = U[-v, v] at reset (target qvel 0); unused when reset_noise_scale = 0"},
      {"max_episode_steps", 50, 1, 1e9, "time limit in env steps (sets truncated)", ParamKind::kInteger},
  };
  if (v5) add_frame_skip_param(defs, 2);
  return ParamSet(gym_id("Reacher", v), std::move(defs));
}

ParamSet reacher_params() { return reacher_param_set(GymVersion::kV4); }
ParamSet reacher_v5_params() { return reacher_param_set(GymVersion::kV5); }
std::shared_ptr<const Task> make_reacher(const ParamSet& p) { return std::make_shared<Reacher>(p, GymVersion::kV4); }
std::shared_ptr<const Task> make_reacher_v5(const ParamSet& p) { return std::make_shared<Reacher>(p, GymVersion::kV5); }

}  // namespace curio
