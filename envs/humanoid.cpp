// Humanoid-v4 (Gymnasium mujoco/humanoid_v4.py semantics; facts in docs/tasks.md §1, §6).
//   obs    = qpos[2:24] (22; qpos[0:2] too if exclude_current_positions_from_observation = 0)
//            + qvel (23) + cinert (14 x 10) + cvel (14 x 6) + qfrc_actuator (23) + cfrc_ext (14 x 6)
//            -> 376 (378); world-body rows and free-joint actuator forces included (always 0);
//            all arrays as left by the last mj_step and the mj_rnePostConstraint call after it
//   reward = forward_reward_weight (com_after - com_before)/dt
//            + healthy_reward * float(healthy or terminate_when_unhealthy) - ctrl_cost_weight sum(a^2),
//            com = x of the mass-weighted mean of data.xipos over all bodies (lagging, docs/tasks.md §1.4; "before"
//            = the carry recorded after the previous step / reset); a = the raw action (Gymnasium
//            squares data.ctrl, which holds the raw action: MuJoCo 2.2.2 clamps a local copy only).
//            v4 has no contact cost (v3 had one; v5 restored it)
//   healthy = healthy_z_range_low < qpos[2] < healthy_z_range_high (strict);
//            terminated = not healthy if terminate_when_unhealthy, else never
//   reset  qpos += U[-s, s] (all 24, quaternion not renormalised by the task; MuJoCo 2.2.2's
//            mj_forward then normalises it in place, as under Gymnasium), qvel += U[-s, s],
//            s = reset_noise_scale
// RK4, timestep 0.003, PGS solver with 50 iterations, frame_skip 5, dt 0.015; mj_rnePostConstraint
// after every frame skip (cfrc_ext is part of the observation).
#include "engine/error.hpp"
#include "envs/assets.hpp"
#include "envs/registry.hpp"

namespace curio {
namespace {

class Humanoid final : public MjTask {
 public:
  explicit Humanoid(const ParamSet& p)
      : MjTask("Humanoid-v4", assets::humanoid_xml(),
               p.flag("exclude_current_positions_from_observation") ? 376 : 378, /*frame_skip=*/5,
               static_cast<int>(p.get("max_episode_steps")), /*rne_post_constraint=*/true) {
    params_ = p;
    forward_weight_ = p.get("forward_reward_weight");
    ctrl_weight_ = p.get("ctrl_cost_weight");
    healthy_reward_ = p.get("healthy_reward");
    terminate_ = p.flag("terminate_when_unhealthy");
    z_low_ = p.get("healthy_z_range_low");
    z_high_ = p.get("healthy_z_range_high");
    exclude_xy_ = p.flag("exclude_current_positions_from_observation");
    if (z_low_ > z_high_) throw Error("Humanoid-v4: healthy_z_range_low must not exceed healthy_z_range_high");
    const mjModel* m = model();
    total_mass_ = 0;
    for (int b = 0; b < m->nbody; ++b) total_mass_ += m->body_mass[b];
  }

  void observe(const Slot& s, float* obs) const override {
    const mjModel* m = model();
    const mjData* d = s.data.get();
    int k = 0;
    for (int i = exclude_xy_ ? 2 : 0; i < m->nq; ++i) obs[k++] = static_cast<float>(d->qpos[i]);
    for (int i = 0; i < m->nv; ++i) obs[k++] = static_cast<float>(d->qvel[i]);
    for (int i = 0; i < 10 * m->nbody; ++i) obs[k++] = static_cast<float>(d->cinert[i]);
    for (int i = 0; i < 6 * m->nbody; ++i) obs[k++] = static_cast<float>(d->cvel[i]);
    for (int i = 0; i < m->nv; ++i) obs[k++] = static_cast<float>(d->qfrc_actuator[i]);
    for (int i = 0; i < 6 * m->nbody; ++i) obs[k++] = static_cast<float>(d->cfrc_ext[i]);
  }

 protected:
  void reset_model(mjData* d, Rng& rng) const override {
    const mjModel* m = model();
    const double s = reset_noise_scale();
    for (int i = 0; i < m->nq; ++i) d->qpos[i] += rng.uniform(-s, s);
    for (int i = 0; i < m->nv; ++i) d->qvel[i] += rng.uniform(-s, s);
  }

  // centre of mass xy from data.xipos, as left by the last mj_step / mj_forward
  void record_carry(const mjData* d, std::array<double, kCarryDim>& carry) const override {
    carry[0] = com(d, 0);
    carry[1] = com(d, 1);
  }

  StepOutcome reward(const mjData* d, const std::array<double, kCarryDim>& before, const float* raw) const override {
    const double x_velocity = (com(d, 0) - before[0]) / info_.dt;
    const bool healthy = z_low_ < d->qpos[2] && d->qpos[2] < z_high_;
    const double healthy_reward = (healthy || terminate_) ? healthy_reward_ : 0.0;
    const double rewards = forward_weight_ * x_velocity + healthy_reward;
    const double ctrl_cost = ctrl_weight_ * sum_sq(raw, info_.act_dim);
    return {rewards - ctrl_cost, terminate_ && !healthy};
  }

 private:
  // coordinate `axis` of the mass-weighted mean of the bodies' xipos
  double com(const mjData* d, int axis) const {
    const mjModel* m = model();
    double s = 0;
    for (int b = 0; b < m->nbody; ++b) s += m->body_mass[b] * d->xipos[3 * b + axis];
    return s / total_mass_;
  }

  double forward_weight_, ctrl_weight_, healthy_reward_, z_low_, z_high_, total_mass_;
  bool terminate_, exclude_xy_;
};

}  // namespace

ParamSet humanoid_params() {
  return ParamSet("Humanoid-v4", {
      {"forward_reward_weight", 1.25, -1e6, 1e6, "weight of the forward velocity of the centre of mass"},
      {"ctrl_cost_weight", 0.1, 0.0, 1e6, "weight of the control cost sum(a^2) on the raw action (v4 has no contact cost)"},
      {"healthy_reward", 5.0, -1e6, 1e6, "bonus per step while healthy (v4: also on the terminal step if terminate_when_unhealthy)"},
      {"terminate_when_unhealthy", 1, 0, 1, "1: the episode terminates when the torso height leaves healthy_z_range", ParamKind::kFlag},
      {"healthy_z_range_low", 1.0, -1e6, 1e6, "healthy iff qpos[2] is above this (strict)"},
      {"healthy_z_range_high", 2.0, -1e6, 1e6, "healthy iff qpos[2] is below this (strict)"},
      {"reset_noise_scale", 1e-2, 0.0, 10.0, "qpos += U[-s, s] (quaternion not renormalised), qvel += U[-s, s]; 0 starts at qpos0 / qvel0"},
      {"exclude_current_positions_from_observation", 1, 0, 1, "1: drop torso x, y (qpos[0:2]) from the observation, 0: keep (378 dims)", ParamKind::kFlag},
      {"max_episode_steps", 1000, 1, 1e9, "time limit in env steps (sets truncated)", ParamKind::kInteger},
  });
}

std::shared_ptr<const Task> make_humanoid(const ParamSet& p) { return std::make_shared<Humanoid>(p); }

}  // namespace curio
