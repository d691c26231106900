// InvertedPendulum-v4 (Gymnasium mujoco/inverted_pendulum_v4.py semantics; facts in docs/tasks.md §7).
//   obs        = qpos (cart x, pole angle) + qvel (4)
//   reward     = 1 every step, the terminal step included (the v4 quirk)
//   terminated = any obs non-finite or |qpos[1]| > 0.2
//   reset      qpos += U[-s, s], qvel += U[-s, s], s = reset_noise_scale (0.01)
// RK4, timestep 0.02, frame_skip 2, dt 0.04.
#include <cmath>

#include "envs/assets.hpp"
#include "envs/registry.hpp"

namespace curio {
namespace {

class InvertedPendulum final : public MjTask {
 public:
  explicit InvertedPendulum(const ParamSet& p)
      : MjTask("InvertedPendulum-v4", assets::inverted_pendulum_xml(), /*obs_dim=*/4, /*frame_skip=*/2,
               static_cast<int>(p.get("max_episode_steps")), /*rne_post_constraint=*/false) {
    params_ = p;
  }

  void observe(const Slot& s, float* obs) const override {
    const mjData* d = s.data.get();
    obs[0] = static_cast<float>(d->qpos[0]);
    obs[1] = static_cast<float>(d->qpos[1]);
    obs[2] = static_cast<float>(d->qvel[0]);
    obs[3] = static_cast<float>(d->qvel[1]);
  }

 protected:
  void reset_model(mjData* d, Rng& rng) const override {
    const mjModel* m = model();
    const double s = reset_noise_scale();
    for (int i = 0; i < m->nq; ++i) d->qpos[i] += rng.uniform(-s, s);
    for (int i = 0; i < m->nv; ++i) d->qvel[i] += rng.uniform(-s, s);
  }

  StepOutcome reward(const mjData* d, const std::array<double, kCarryDim>&, const float*) const override {
    // the obs is exactly (qpos, qvel); a NaN angle fails the finiteness test
    bool finite = true;
    for (int i = 0; i < 2; ++i) finite = finite && std::isfinite(d->qpos[i]) && std::isfinite(d->qvel[i]);
    return {1.0, !finite || std::abs(d->qpos[1]) > 0.2};
  }
};

}  // namespace

ParamSet inverted_pendulum_params() {
  return ParamSet("InvertedPendulum-v4", {
      {"reset_noise_scale", 0.01, 0.0, 10.0, "qpos += U[-s, s], qvel += U[-s, s]; 0 starts at qpos0 / qvel0"},
      {"max_episode_steps", 1000, 1, 1e9, "time limit in env steps (sets truncated)", ParamKind::kInteger},
  });
}

std::shared_ptr<const Task> make_inverted_pendulum(const ParamSet& p) { return std::make_shared<InvertedPendulum>(p); }

}  // namespace curio
