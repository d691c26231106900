// InvertedDoublePendulum-v4 (Gymnasium mujoco/inverted_double_pendulum_v4.py semantics; facts in
// docs/tasks.md §1, §8).
//   obs        = qpos[0] + sin(qpos[1:3]) + cos(qpos[1:3]) + clip(qvel, -10, 10) (3)
//                + clip(qfrc_constraint, -10, 10) (3)   (11)
//   reward     = healthy_reward - (0.01 x_tip^2 + (z_tip - 2)^2) - (1e-3 qvel[1]^2 + 5e-3 qvel[2]^2),
//                (x_tip, ., z_tip) = site_xpos of "tip" as left by the last substep (the xpos lag);
//                healthy_reward is paid on the terminal step too (the v4 quirk)
//   terminated = z_tip <= min_tip_height (1)
//   reset      qpos += U[-s, s], qvel += s N(0, 1), s = reset_noise_scale (0.1)
// RK4, timestep 0.01, frame_skip 5, dt 0.05.
#include <algorithm>
#include <cmath>

#include "envs/assets.hpp"
#include "envs/registry.hpp"

namespace curio {
namespace {

class InvertedDoublePendulum final : public MjTask {
 public:
  explicit InvertedDoublePendulum(const ParamSet& p)
      : MjTask("InvertedDoublePendulum-v4", assets::inverted_double_pendulum_xml(), /*obs_dim=*/11,
               /*frame_skip=*/5, static_cast<int>(p.get("max_episode_steps")), /*rne_post_constraint=*/false),
        tip_(site_id("tip")) {
    params_ = p;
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
    for (int i = 0; i < 3; ++i) obs[8 + i] = static_cast<float>(std::clamp(d->qfrc_constraint[i], -10.0, 10.0));
  }

 protected:
  void reset_model(mjData* d, Rng& rng) const override {
    const mjModel* m = model();
    const double s = reset_noise_scale();
    for (int i = 0; i < m->nq; ++i) d->qpos[i] += rng.uniform(-s, s);
    for (int i = 0; i < m->nv; ++i) d->qvel[i] += s * rng.normal();
  }

  StepOutcome reward(const mjData* d, const std::array<double, kCarryDim>&, const float*) const override {
    // the site position as the last substep left it (not recomputed)
    const double x = d->site_xpos[3 * tip_], z = d->site_xpos[3 * tip_ + 2];
    const double dist_penalty = 0.01 * x * x + (z - 2) * (z - 2);
    const double v1 = d->qvel[1], v2 = d->qvel[2];
    const double vel_penalty = 1e-3 * v1 * v1 + 5e-3 * v2 * v2;
    return {healthy_reward_ - dist_penalty - vel_penalty, z <= min_tip_height_};
  }

 private:
  int tip_;
  double healthy_reward_, min_tip_height_;
};

}  // namespace

ParamSet inverted_double_pendulum_params() {
  return ParamSet("InvertedDoublePendulum-v4", {
      {"healthy_reward", 10.0, -1e6, 1e6, "alive bonus paid every step (the terminal step included, v4)"},
      {"min_tip_height", 1.0, -1e6, 1e6, "terminated when the tip's world z is <= this"},
      {"reset_noise_scale", 0.1, 0.0, 10.0, "qpos += U[-s, s], qvel += s N(0,1); 0 starts at qpos0 / qvel0"},
      {"max_episode_steps", 1000, 1, 1e9, "time limit in env steps (sets truncated)", ParamKind::kInteger},
  });
}

std::shared_ptr<const Task> make_inverted_double_pendulum(const ParamSet& p) {
  return std::make_shared<InvertedDoublePendulum>(p);
}

}  // namespace curio
