// Walker2d-v4 (Gymnasium mujoco/walker2d_v4.py semantics; facts in docs/tasks.md §1, §4) and
// Walker2d-v5 (walker2d_v5.py, docs/tasks.md §4.1): v5 pays the healthy reward only while healthy,
// adds the frame_skip parameter and runs walker2d_v5.xml, which differs from v4's model only in the
// right foot's friction (1.9 instead of 0.9, as the left foot); here that model is derived from
// curio's walker2d.xml by that one edit.
//   obs    = qpos[1:] (8; qpos[0] too if exclude_current_positions_from_observation = 0)
//            + clip(qvel, -10, 10) (9)
//   reward = forward_reward_weight (x_after - x_before)/dt
//            + healthy_reward float(healthy or terminate_when_unhealthy)   (the v4 quirk: paid on
//              the terminal unhealthy step too; v5: float(healthy))
//            - ctrl_cost_weight sum(a^2) on the raw action,  x = qpos[0]
//   healthy iff z = qpos[1] in (z_low, z_high) and angle = qpos[2] in (angle_low, angle_high), strict;
//            no state-range test
//   terminated = terminate_when_unhealthy and not healthy
//   reset  qpos += U[-s, s], qvel += U[-s, s], s = reset_noise_scale
// RK4, timestep 0.002, frame_skip 4, dt 0.008.
#include <algorithm>

#include "envs/assets.hpp"
#include "envs/gym_version.hpp"
#include "envs/registry.hpp"

namespace curio {
namespace {

// walker2d_v5.xml: the right foot's sliding friction 0.9 -> 1.9 (torsional and rolling stay the
// default class's 0.1, 0.1); nothing else differs
std::string walker2d_xml_for(GymVersion v) {
  if (v == GymVersion::kV4) return std::string(assets::walker2d_xml());
  return edit_xml(assets::walker2d_xml(),
                  {{R"(<geom name="foot_geom" type="capsule" fromto="0 0 0 .2 0 0" size=".06" friction=".9"/>)",
                    R"(<geom name="foot_geom" type="capsule" fromto="0 0 0 .2 0 0" size=".06" friction="1.9"/>)"}},
                  "walker2d_v5.xml");
}

class Walker2d final : public MjTask {
 public:
  Walker2d(const ParamSet& p, GymVersion v)
      : MjTask(gym_id("Walker2d", v), walker2d_xml_for(v),
               p.flag("exclude_current_positions_from_observation") ? 17 : 18, frame_skip_of(p, 4),
               static_cast<int>(p.get("max_episode_steps")), /*rne_post_constraint=*/false) {
    params_ = p;
    reset_noise_ = ResetNoise::kUniform;
    bonus_when_terminal_ = v == GymVersion::kV4;
    forward_weight_ = p.get("forward_reward_weight");
    ctrl_weight_ = p.get("ctrl_cost_weight");
    healthy_reward_ = p.get("healthy_reward");
    terminate_ = p.flag("terminate_when_unhealthy");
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
    // strict inequalities (a NaN fails them, so it is unhealthy)
    const double z = d->qpos[1], angle = d->qpos[2];
    const bool is_healthy = z_low_ < z && z < z_high_ && angle_low_ < angle && angle < angle_high_;
    const double x_velocity = (d->qpos[0] - before[0]) / info_.dt;
    const double healthy_bonus = (is_healthy || (terminate_ && bonus_when_terminal_)) ? healthy_reward_ : 0.0;
    const double r = forward_weight_ * x_velocity + healthy_bonus - ctrl_weight_ * sum_sq(raw, info_.act_dim);
    return {r, terminate_ && !is_healthy};
  }

 private:
  double forward_weight_, ctrl_weight_, healthy_reward_;
  bool terminate_;
  bool bonus_when_terminal_;  // v4: the bonus is paid on the terminal unhealthy step too
  double z_low_, z_high_, angle_low_, angle_high_;
  bool exclude_x_;
};

}  // namespace

static ParamSet walker2d_param_set(GymVersion v) {
  const bool v5 = v == GymVersion::kV5;
  std::vector<ParamDef> defs = {
      {"forward_reward_weight", 1.0, -1e6, 1e6, "weight of the forward velocity reward (x = qpos[0])"},
      {"ctrl_cost_weight", 1e-3, 0.0, 1e6, "weight of the control cost sum(a^2) on the raw action"},
      {"healthy_reward", 1.0, -1e6, 1e6,
       v5 ? "bonus per step, paid while healthy (v5: not on the terminal step)"
          : "bonus per step, paid when healthy or terminate_when_unhealthy (v4)"},
      {"terminate_when_unhealthy", 1, 0, 1, "1: an unhealthy state terminates the episode, 0: never terminates", ParamKind::kFlag},
      {"healthy_z_range_low", 0.8, -1e9, 1e9, "healthy needs torso height qpos[1] > this (strict)"},
      {"healthy_z_range_high", 2.0, -1e9, 1e9, "healthy needs torso height qpos[1] < this (strict)"},
      {"healthy_angle_range_low", -1.0, -1e9, 1e9, "healthy needs torso angle qpos[2] > this (strict, radians)"},
      {"healthy_angle_range_high", 1.0, -1e9, 1e9, "healthy needs torso angle qpos[2] < this (strict, radians)"},
      {"reset_noise_scale", 5e-3, 0.0, 10.0, "qpos += U[-s, s], qvel += U[-s, s]; 0 starts at qpos0 / qvel0"},
      {"exclude_current_positions_from_observation", 1, 0, 1, "1: drop rootx from the observation (17 dims), 0: keep (18)", ParamKind::kFlag},
      {"max_episode_steps", 1000, 1, 1e9, "time limit in env steps (sets truncated)", ParamKind::kInteger},
  };
  if (v5) add_frame_skip_param(defs, 4);
  return ParamSet(gym_id("Walker2d", v), std::move(defs));
}

ParamSet walker2d_params() { return walker2d_param_set(GymVersion::kV4); }
ParamSet walker2d_v5_params() { return walker2d_param_set(GymVersion::kV5); }
std::shared_ptr<const Task> make_walker2d(const ParamSet& p) { return std::make_shared<Walker2d>(p, GymVersion::kV4); }
std::shared_ptr<const Task> make_walker2d_v5(const ParamSet& p) {
  return std::make_shared<Walker2d>(p, GymVersion::kV5);
}

}  // namespace curio
