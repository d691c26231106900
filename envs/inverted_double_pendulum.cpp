// InvertedDoublePendulum-v4 (Gymnasium mujoco/inverted_double_pendulum_v4.py semantics; facts in
// docs/tasks.md §1, §8) and InvertedDoublePendulum-v5 (inverted_double_pendulum_v5.py, docs/tasks.md
// §8.1): v5 observes only the slider's constraint force (9 entries), pays no healthy_reward on the
// terminal step and adds the frame_skip parameter; penalties, termination and reset are v4's.
//   obs        = qpos[0] + sin(qpos[1:3]) + cos(qpos[1:3]) + clip(qvel, -10, 10) (3)
//                + clip(qfrc_constraint, -10, 10) (3; v5: the slider's only)   (11; v5: 9)
//   reward     = healthy_reward - (0.01 x_tip^2 + (z_tip - 2)^2) - (1e-3 qvel[1]^2 + 5e-3 qvel[2]^2),
//                (x_tip, ., z_tip) = site_xpos of "tip" as left by the last substep (the xpos lag);
//                healthy_reward is paid on the terminal step too (the v4 quirk; v5: not then)
//   terminated = z_tip <= min_tip_height (1)
//   reset      qpos += U[-s, s], qvel += s N(0, 1), s = reset_noise_scale (0.1)
// RK4, timestep 0.01, frame_skip 5, dt 0.05.
#include <algorithm>
#include <cmath>

#include "envs/assets.hpp"
#include "envs/gym_version.hpp"
#include "envs/registry.hpp"

namespace curio {
namespace {

class InvertedDoublePendulum final : public MjTask {
 public:
  InvertedDoublePendulum(const ParamSet& p, GymVersion v)
      : MjTask(gym_id("InvertedDoublePendulum", v), assets::inverted_double_pendulum_xml(),
               /*obs_dim=*/v == GymVersion::kV5 ? 9 : 11, frame_skip_of(p, 5),
               static_cast<int>(p.get("max_episode_steps")), /*rne_post_constraint=*/false),
        tip_(site_id("tip")),
        constraint_forces_(v == GymVersion::kV5 ? 1 : 3),
        bonus_when_terminal_(v == GymVersion::kV4) {
    params_ = p;
    reset_noise_ = ResetNoise::kNormal;
    healthy_reward_ = p.get("healthy_reward");
    min_tip_height_ = p.get("min_tip_height");
  }

  void observe(const Slot& s, float* obs) const override {
    const mjData* d = s.data.get();
    obs[0] = static_cast<float>(d->qpos[0]);
    obs[1] = static_cast<float>(std::sin(d->qpos[1]));
    obs[2] = static_cast<float>(std::sin(d->qpos[2]));
    obs[3] = static_cast<float>(std::cos(d->qpos[1]));
    obs[4] = static_cast<float>(std::cos(d->qpos[2]));
    for (int i = 0; i < 3; ++i) obs[5 + i] = static_cast<float>(std::clamp(d->qvel[i], -10.0, 10.0));
    for (int i = 0; i < constraint_forces_; ++i)
      obs[8 + i] = static_cast<float>(std::clamp(d->qfrc_constraint[i], -10.0, 10.0));
  }

 protected:
  StepOutcome reward(const mjData* d, const std::array<double, kCarryDim>&, const float*) const override {
    // the site position as the last substep left it (not recomputed)
    const double x = d->site_xpos[3 * tip_], z = d->site_xpos[3 * tip_ + 2];
    const double dist_penalty = 0.01 * x * x + (z - 2) * (z - 2);
    const double v1 = d->qvel[1], v2 = d->qvel[2];
    const double vel_penalty = 1e-3 * v1 * v1 + 5e-3 * v2 * v2;
    const bool terminated = z <= min_tip_height_;
    const double alive = (!terminated || bonus_when_terminal_) ? healthy_reward_ : 0.0;
    return {alive - dist_penalty - vel_penalty, terminated};
  }

 private:
  int tip_;
  int constraint_forces_;     // qfrc_constraint entries observed: v4 all 3, v5 the slider's
  bool bonus_when_terminal_;  // v4: healthy_reward on the terminal step too
  double healthy_reward_, min_tip_height_;
};

}  // namespace

static ParamSet inverted_double_pendulum_param_set(GymVersion v) {
  const bool v5 = v == GymVersion::kV5;
  std::vector<ParamDef> defs = {
      {"healthy_reward", 10.0, -1e6, 1e6,
       v5 ? "alive bonus paid every step but the terminal one (v5)"
          : "alive bonus paid every step (the terminal step included, v4)"},
      {"min_tip_height", 1.0, -1e6, 1e6, "terminated when the tip's world z is <= this"},
      {"reset_noise_scale", 0.1, 0.0, 10.0, "qpos += U[-s, s], qvel += s N(0,1); 0 starts at qpos0 / qvel0"},
      {"max_episode_steps", 1000, 1, 1e9, "time limit in env steps (sets truncated)", ParamKind::kInteger},
  };
  if (v5) add_frame_skip_param(defs, 5);
  return ParamSet(gym_id("InvertedDoublePendulum", v), std::move(defs));
}

ParamSet inverted_double_pendulum_params() { return inverted_double_pendulum_param_set(GymVersion::kV4); }
ParamSet inverted_double_pendulum_v5_params() { return inverted_double_pendulum_param_set(GymVersion::kV5); }
std::shared_ptr<const Task> make_inverted_double_pendulum(const ParamSet& p) {
  return std::make_shared<InvertedDoublePendulum>(p, GymVersion::kV4);
}
std::shared_ptr<const Task> make_inverted_double_pendulum_v5(const ParamSet& p) {
  return std::make_shared<InvertedDoublePendulum>(p, GymVersion::kV5);
}

}  // namespace curio
