// Hopper-v4 (Gymnasium mujoco/hopper_v4.py semantics; facts in docs/tasks.md §1, §3) and Hopper-v5
// (hopper_v5.py, docs/tasks.md §3.1): v5 pays the healthy reward only while healthy (no bonus on the
// terminal step) and adds the frame_skip parameter; observation, health test and reset are v4's.
//   obs    = qpos[1:] (5; qpos[0] too if exclude_current_positions_from_observation = 0)
//            + clip(qvel, -10, 10) (6)
//   reward = forward_reward_weight (x_after - x_before)/dt
//            + healthy_reward float(healthy or terminate_when_unhealthy)   (the v4 quirk: paid on
//              the terminal unhealthy step too; v5: float(healthy))
//            - ctrl_cost_weight sum(a^2) on the raw action,  x = qpos[0]
//   healthy iff every element of qpos[2:] and of the unclipped qvel lies in (state_low, state_high),
//            z = qpos[1] in (z_low, z_high) and angle = qpos[2] in (angle_low, angle_high), all strict
//   terminated = terminate_when_unhealthy and not healthy
//   reset  qpos += U[-s, s], qvel += U[-s, s], s = reset_noise_scale
// RK4, timestep 0.002, frame_skip 4, dt 0.008.
#include <algorithm>
#include <limits>

#include "envs/assets.hpp"
#include "envs/gym_version.hpp"
#include "envs/registry.hpp"

namespace curio {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

class Hopper final : public MjTask {
 public:
  Hopper(const ParamSet& p, GymVersion v)
      : MjTask(gym_id("Hopper", v), assets::hopper_xml(),
               p.flag("exclude_current_positions_from_observation") ? 11 : 12, frame_skip_of(p, 4),
               static_cast<int>(p.get("max_episode_steps")), /*rne_post_constraint=*/false) {
    params_ = p;
    reset_noise_ = ResetNoise::kUniform;
    bonus_when_terminal_ = v == GymVersion::kV4;
    forward_weight_ = p.get("forward_reward_weight");
    ctrl_weight_ = p.get("ctrl_cost_weight");
    healthy_reward_ = p.get("healthy_reward");
    terminate_ = p.flag("terminate_when_unhealthy");
    state_low_ = p.get("healthy_state_range_low");
    state_high_ = p.get("healthy_state_range_high");
    z_low_ = p.get("healthy_z_range_low");
    z_high_ = p.get("healthy_z_range_high");
    angle_low_ = p.get("healthy_angle_range_low");
    angle_high_ = p.get("healthy_angle_range_high");
    exclude_x_ = p.flag("exclude_current_positions_from_observation");
  }

  void observe(const Slot& s, float* obs) const override { observe_qpos_qvel(s.data.get(), exclude_x_ ? 1 : 0, obs, /*clip=*/10.0); }

 protected:
  void record_carry(const mjData* d, std::array<double, kCarryDim>& carry) const override { carry[0] = d->qpos[0]; }

  StepOutcome reward(const mjData* d, const std::array<double, kCarryDim>& before, const float* raw) const override {
    const bool is_healthy = healthy(d);
    const double x_velocity = (d->qpos[0] - before[0]) / info_.dt;
    const double healthy_bonus = (is_healthy || (terminate_ && bonus_when_terminal_)) ? healthy_reward_ : 0.0;
    const double r = forward_weight_ * x_velocity + healthy_bonus - ctrl_weight_ * sum_sq(raw, info_.act_dim);
    return {r, terminate_ && !is_healthy};
  }

 private:
  // strict inequalities throughout (a NaN fails every test, so it is unhealthy)
  bool healthy(const mjData* d) const {
    const mjModel* m = model();
    for (int i = 2; i < m->nq; ++i)
      if (!(state_low_ < d->qpos[i] && d->qpos[i] < state_high_)) return false;
    for (int i = 0; i < m->nv; ++i)
      if (!(state_low_ < d->qvel[i] && d->qvel[i] < state_high_)) return false;
    const double z = d->qpos[1], angle = d->qpos[2];
    return z_low_ < z && z < z_high_ && angle_low_ < angle && angle < angle_high_;
  }

  double forward_weight_, ctrl_weight_, healthy_reward_;
  bool terminate_;
  bool bonus_when_terminal_;  // v4: the bonus is paid on the terminal unhealthy step too
  double state_low_, state_high_, z_low_, z_high_, angle_low_, angle_high_;
  bool exclude_x_;
};

}  // namespace

static ParamSet hopper_param_set(GymVersion v) {
  const bool v5 = v == GymVersion::kV5;
  std::vector<ParamDef> defs = {
      {"forward_reward_weight", 1.0, -1e6, 1e6, "weight of the forward velocity reward (x = qpos[0])"},
      {"ctrl_cost_weight", 1e-3, 0.0, 1e6, "weight of the control cost sum(a^2) on the raw action"},
      {"healthy_reward", 1.0, -1e6, 1e6,
       v5 ? "bonus per step, paid while healthy (v5: not on the terminal step)"
          : "bonus per step, paid when healthy or terminate_when_unhealthy (v4)"},
      {"terminate_when_unhealthy", 1, 0, 1, "1: an unhealthy state terminates the episode, 0: never terminates", ParamKind::kFlag},
      {"healthy_state_range_low", -100.0, -1e9, 1e9, "healthy needs qpos[2:] and unclipped qvel > this (strict)"},
      {"healthy_state_range_high", 100.0, -1e9, 1e9, "healthy needs qpos[2:] and unclipped qvel < this (strict)"},
      {"healthy_z_range_low", 0.7, -1e9, 1e9, "healthy needs torso height qpos[1] > this (strict)"},
      {"healthy_z_range_high", kInf, -kInf, kInf, "healthy needs torso height qpos[1] < this (strict); default +inf"},
      {"healthy_angle_range_low", -0.2, -1e9, 1e9, "healthy needs torso angle qpos[2] > this (strict, radians)"},
      {"healthy_angle_range_high", 0.2, -1e9, 1e9, "healthy needs torso angle qpos[2] < this (strict, radians)"},
      {"reset_noise_scale", 5e-3, 0.0, 10.0, "qpos += U[-s, s], qvel += U[-s, s]; 0 starts at qpos0 / qvel0"},
      {"exclude_current_positions_from_observation", 1, 0, 1, "1: drop rootx from the observation (11 dims), 0: keep (12)", ParamKind::kFlag},
      {"max_episode_steps", 1000, 1, 1e9, "time limit in env steps (sets truncated)", ParamKind::kInteger},
  };
  if (v5) add_frame_skip_param(defs, 4);
  return ParamSet(gym_id("Hopper", v), std::move(defs));
}

ParamSet hopper_params() { return hopper_param_set(GymVersion::kV4); }
ParamSet hopper_v5_params() { return hopper_param_set(GymVersion::kV5); }
std::shared_ptr<const Task> make_hopper(const ParamSet& p) { return std::make_shared<Hopper>(p, GymVersion::kV4); }
std::shared_ptr<const Task> make_hopper_v5(const ParamSet& p) { return std::make_shared<Hopper>(p, GymVersion::kV5); }

}  // namespace curio
