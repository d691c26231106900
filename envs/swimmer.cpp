// Swimmer-v4 (Gymnasium mujoco/swimmer_v4.py semantics; facts in docs/tasks.md §1, §10) and Swimmer-v5
// (swimmer_v5.py, docs/tasks.md §10.1): v5 computes the same observation and reward and only adds the
// frame_skip parameter.
//   obs    = qpos[2:] (3; qpos[0:2] too if exclude_current_positions_from_observation = 0) + qvel (5)
//   reward = forward_reward_weight (x_after - x_before)/dt - ctrl_cost_weight sum(a^2) on the raw
//            action,  x = qpos[0]
//   never terminates; reset qpos += U[-s, s], qvel += U[-s, s], s = reset_noise_scale
// RK4, timestep 0.01, frame_skip 4, dt 0.04; propulsion from MuJoCo's inertia-box fluid model
// (medium density 4000, viscosity 0.1); no contacts.
#include "envs/assets.hpp"
#include "envs/gym_version.hpp"
#include "envs/registry.hpp"

namespace curio {
namespace {

class Swimmer final : public MjTask {
 public:
  Swimmer(const ParamSet& p, GymVersion v)
      : MjTask(gym_id("Swimmer", v), assets::swimmer_xml(),
               p.flag("exclude_current_positions_from_observation") ? 8 : 10, frame_skip_of(p, 4),
               static_cast<int>(p.get("max_episode_steps")), /*rne_post_constraint=*/false) {
    params_ = p;
    reset_noise_ = ResetNoise::kUniform;
    forward_weight_ = p.get("forward_reward_weight");
    ctrl_weight_ = p.get("ctrl_cost_weight");
    exclude_xy_ = p.flag("exclude_current_positions_from_observation");
  }

  void observe(const Slot& s, float* obs) const override { observe_qpos_qvel(s.data.get(), exclude_xy_ ? 2 : 0, obs); }

 protected:
  void record_carry(const mjData* d, std::array<double, kCarryDim>& carry) const override { carry[0] = d->qpos[0]; }

  StepOutcome reward(const mjData* d, const std::array<double, kCarryDim>& before, const float* raw) const override {
    const double x_velocity = (d->qpos[0] - before[0]) / info_.dt;
    return {forward_weight_ * x_velocity - ctrl_weight_ * sum_sq(raw, info_.act_dim), false};
  }

 private:
  double forward_weight_, ctrl_weight_;
  bool exclude_xy_;
};

}  // namespace

static ParamSet swimmer_param_set(GymVersion v) {
  std::vector<ParamDef> defs = {
      {"forward_reward_weight", 1.0, -1e6, 1e6, "weight of the forward velocity reward (x = qpos[0])"},
      {"ctrl_cost_weight", 1e-4, 0.0, 1e6, "weight of the control cost sum(a^2) on the raw action"},
      {"reset_noise_scale", 0.1, 0.0, 10.0, "qpos += U[-s, s], qvel += U[-s, s]; 0 starts at qpos0 / qvel0"},
      {"exclude_current_positions_from_observation", 1, 0, 1, "1: drop the x/y slides from the observation (8 dims), 0: keep (10)", ParamKind::kFlag},
      {"max_episode_steps", 1000, 1, 1e9, "time limit in env steps (sets truncated)", ParamKind::kInteger},
  };
  if (v == GymVersion::kV5) add_frame_skip_param(defs, 4);
  return ParamSet(gym_id("Swimmer", v), std::move(defs));
}

ParamSet swimmer_params() { return swimmer_param_set(GymVersion::kV4); }
ParamSet swimmer_v5_params() { return swimmer_param_set(GymVersion::kV5); }
std::shared_ptr<const Task> make_swimmer(const ParamSet& p) { return std::make_shared<Swimmer>(p, GymVersion::kV4); }
std::shared_ptr<const Task> make_swimmer_v5(const ParamSet& p) { return std::make_shared<Swimmer>(p, GymVersion::kV5); }

}  // namespace curio
