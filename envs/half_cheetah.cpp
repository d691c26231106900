// HalfCheetah-v4 (Gymnasium mujoco/half_cheetah_v4.py semantics; facts in docs/tasks.md §2) and
// HalfCheetah-v5 (half_cheetah_v5.py): v5 computes the same observation and reward and only adds the
// frame_skip parameter (docs/tasks.md §2.1).
//   obs    = qpos[1:] (8; qpos[0] too if exclude_current_positions_from_observation = 0) + qvel (9)
//   reward = forward_reward_weight (x_after - x_before)/dt - ctrl_cost_weight sum(a^2),  x = qpos[0]
//   never terminates; reset qpos += U[-s, s], qvel += s N(0, 1), s = reset_noise_scale
// Euler integrator (the model's default), frame_skip 5, dt 0.05.
#include "envs/assets.hpp"
#include "envs/gym_version.hpp"
#include "envs/registry.hpp"

namespace curio {
namespace {

class HalfCheetah final : public MjTask {
 public:
  HalfCheetah(const ParamSet& p, GymVersion v)
      : MjTask(gym_id("HalfCheetah", v), assets::half_cheetah_xml(),
               p.flag("exclude_current_positions_from_observation") ? 17 : 18, frame_skip_of(p, 5),
               static_cast<int>(p.get("max_episode_steps")), /*rne_post_constraint=*/false) {
    params_ = p;
    reset_noise_ = ResetNoise::kNormal;
    forward_weight_ = p.get("forward_reward_weight");
    ctrl_weight_ = p.get("ctrl_cost_weight");
    exclude_x_ = p.flag("exclude_current_positions_from_observation");
  }

  void observe(const Slot& s, float* obs) const override { observe_qpos_qvel(s.data.get(), exclude_x_ ? 1 : 0, obs); }

 protected:
  void record_carry(const mjData* d, std::array<double, kCarryDim>& carry) const override { carry[0] = d->qpos[0]; }

  StepOutcome reward(const mjData* d, const std::array<double, kCarryDim>& before, const float* raw) const override {
    const double x_velocity = (d->qpos[0] - before[0]) / info_.dt;
    return {forward_weight_ * x_velocity - ctrl_weight_ * sum_sq(raw, info_.act_dim), false};
  }

 private:
  double forward_weight_, ctrl_weight_;
  bool exclude_x_;
};

}  // namespace

static ParamSet half_cheetah_param_set(GymVersion v) {
  std::vector<ParamDef> defs = {
      {"forward_reward_weight", 1.0, -1e6, 1e6, "weight of the forward velocity reward"},
      {"ctrl_cost_weight", 0.1, 0.0, 1e6, "weight of the control cost sum(a^2) on the raw action"},
      {"reset_noise_scale", 0.1, 0.0, 10.0, "qpos += U[-s, s], qvel += s N(0,1); 0 starts at qpos0 / qvel0"},
      {"exclude_current_positions_from_observation", 1, 0, 1, "1: drop rootx from the observation (17 dims), 0: keep (18)", ParamKind::kFlag},
      {"max_episode_steps", 1000, 1, 1e9, "time limit in env steps (sets truncated)", ParamKind::kInteger},
  };
  if (v == GymVersion::kV5) add_frame_skip_param(defs, 5);
  return ParamSet(gym_id("HalfCheetah", v), std::move(defs));
}

ParamSet half_cheetah_params() { return half_cheetah_param_set(GymVersion::kV4); }
ParamSet half_cheetah_v5_params() { return half_cheetah_param_set(GymVersion::kV5); }
std::shared_ptr<const Task> make_half_cheetah(const ParamSet& p) {
  return std::make_shared<HalfCheetah>(p, GymVersion::kV4);
}
std::shared_ptr<const Task> make_half_cheetah_v5(const ParamSet& p) {
  return std::make_shared<HalfCheetah>(p, GymVersion::kV5);
}

}  // namespace curio
