// InvertedPendulum-v4 (Gymnasium mujoco/inverted_pendulum_v4.py semantics; facts in docs/tasks.md §7)
// and InvertedPendulum-v5 (inverted_pendulum_v5.py, docs/tasks.md §7.1): v5 pays 0 on the terminal
// step and adds the frame_skip parameter; observation, termination and reset are v4's.
//   obs        = qpos (cart x, pole angle) + qvel (4)
//   reward     = 1 every step, the terminal step included (the v4 quirk; v5: 0 on the terminal step)
//   terminated = any obs non-finite or |qpos[1]| > 0.2
//   reset      qpos += U[-s, s], qvel += U[-s, s], s = reset_noise_scale (0.01)
// RK4, timestep 0.02, frame_skip 2, dt 0.04.
#include <cmath>

#include "envs/assets.hpp"
#include "envs/gym_version.hpp"
#include "envs/registry.hpp"

namespace curio {
namespace {

class InvertedPendulum final : public MjTask {
 public:
  InvertedPendulum(const ParamSet& p, GymVersion v)
      : MjTask(gym_id("InvertedPendulum", v), assets::inverted_pendulum_xml(), /*obs_dim=*/4, frame_skip_of(p, 2),
               static_cast<int>(p.get("max_episode_steps")), /*rne_post_constraint=*/false),
        reward_when_terminal_(v == GymVersion::kV4 ? 1.0 : 0.0) {
    params_ = p;
    reset_noise_ = ResetNoise::kUniform;
  }

  void observe(const Slot& s, float* obs) const override {
    const mjData* d = s.data.get();
    obs[0] = static_cast<float>(d->qpos[0]);
    obs[1] = static_cast<float>(d->qpos[1]);
    obs[2] = static_cast<float>(d->qvel[0]);
    obs[3] = static_cast<float>(d->qvel[1]);
  }

 protected:
  StepOutcome reward(const mjData* d, const std::array<double, kCarryDim>&, const float*) const override {
    // the obs is exactly (qpos, qvel); a NaN angle fails the finiteness test
    bool finite = true;
    for (int i = 0; i < 2; ++i) finite = finite && std::isfinite(d->qpos[i]) && std::isfinite(d->qvel[i]);
    const bool terminated = !finite || std::abs(d->qpos[1]) > 0.2;
    return {terminated ? reward_when_terminal_ : 1.0, terminated};
  }

 private:
  double reward_when_terminal_;  // v4 1 (the quirk), v5 0
};

}  // namespace

static ParamSet inverted_pendulum_param_set(GymVersion v) {
  std::vector<ParamDef> defs = {
      {"reset_noise_scale", 0.01, 0.0, 10.0, "qpos += U[-s, s], qvel += U[-s, s]; 0 starts at qpos0 / qvel0"},
      {"max_episode_steps", 1000, 1, 1e9, "time limit in env steps (sets truncated)", ParamKind::kInteger},
  };
  if (v == GymVersion::kV5) add_frame_skip_param(defs, 2);
  return ParamSet(gym_id("InvertedPendulum", v), std::move(defs));
}

ParamSet inverted_pendulum_params() { return inverted_pendulum_param_set(GymVersion::kV4); }
ParamSet inverted_pendulum_v5_params() { return inverted_pendulum_param_set(GymVersion::kV5); }
std::shared_ptr<const Task> make_inverted_pendulum(const ParamSet& p) {
  return std::make_shared<InvertedPendulum>(p, GymVersion::kV4);
}
std::shared_ptr<const Task> make_inverted_pendulum_v5(const ParamSet& p) {
  return std::make_shared<InvertedPendulum>(p, GymVersion::kV5);
}

}  // namespace curio
