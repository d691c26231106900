// Ant-v4 (Gymnasium mujoco/ant_v4.py semantics; facts in docs/tasks.md §1, §5).
//   obs    = qpos[2:15] (13: torso z, quaternion, 8 hinge angles; qpos[0:2] too if
//            exclude_current_positions_from_observation = 0) + qvel (14)
//            [+ clip(cfrc_ext, lo, hi) of all 14 bodies incl. world (84) if use_contact_forces = 1]
//            -> 27 (29), or 111 (113) with contact forces
//   reward = (x_after - x_before)/dt + healthy_reward * float(healthy or terminate_when_unhealthy)
//            - (ctrl_cost_weight sum(a^2) [+ contact_cost_weight sum(clip(cfrc_ext, lo, hi)^2)]),
//            x = data.xpos of body "torso" read after mj_step (the lagging quantity of docs/tasks.md §1.4; the
//            "before" value is the carry recorded after the previous step / reset), a = raw action
//   healthy = qpos and qvel all finite and healthy_z_range_low <= qpos[2] <= healthy_z_range_high
//            (inclusive); terminated = not healthy if terminate_when_unhealthy, else never
//   reset  qpos += U[-s, s] (all 15, quaternion not renormalised by the task; MuJoCo 2.2.2's
//            mj_forward then normalises it in place, as under Gymnasium), qvel += s N(0, 1),
//            s = reset_noise_scale
// RK4, timestep 0.01, frame_skip 5, dt 0.05. mj_rnePostConstraint (cfrc_ext) runs after the frame
// skip only when use_contact_forces = 1: nothing else reads cfrc_ext/cacc/cfrc_int and the call does
// not touch the state, so skipping it otherwise changes no observation, reward or trajectory.
#include <cmath>

#include "engine/error.hpp"
#include "envs/assets.hpp"
#include "envs/registry.hpp"

namespace curio {
namespace {

int ant_obs_dim(const ParamSet& p) {
  const int base = p.flag("exclude_current_positions_from_observation") ? 27 : 29;
  return base + (p.flag("use_contact_forces") ? 14 * 6 : 0);
}

class Ant final : public MjTask {
 public:
  explicit Ant(const ParamSet& p)
      : MjTask("Ant-v4", assets::ant_xml(), ant_obs_dim(p), /*frame_skip=*/5,
               static_cast<int>(p.get("max_episode_steps")),
               /*rne_post_constraint=*/p.flag("use_contact_forces")) {
    params_ = p;
    ctrl_weight_ = p.get("ctrl_cost_weight");
    use_contact_forces_ = p.flag("use_contact_forces");
    contact_weight_ = p.get("contact_cost_weight");
    healthy_reward_ = p.get("healthy_reward");
    terminate_ = p.flag("terminate_when_unhealthy");
    z_low_ = p.get("healthy_z_range_low");
    z_high_ = p.get("healthy_z_range_high");
    force_low_ = p.get("contact_force_range_low");
    force_high_ = p.get("contact_force_range_high");
    exclude_xy_ = p.flag("exclude_current_positions_from_observation");
    if (z_low_ > z_high_) throw Error("Ant-v4: healthy_z_range_low must not exceed healthy_z_range_high");
    if (force_low_ > force_high_)
      throw Error("Ant-v4: contact_force_range_low must not exceed contact_force_range_high");
    torso_ = body_id("torso");
  }

  void observe(const Slot& s, float* obs) const override {
    const mjModel* m = model();
    const mjData* d = s.data.get();
    int k = 0;
    for (int i = exclude_xy_ ? 2 : 0; i < m->nq; ++i) obs[k++] = static_cast<float>(d->qpos[i]);
    for (int i = 0; i < m->nv; ++i) obs[k++] = static_cast<float>(d->qvel[i]);
    if (use_contact_forces_)
      for (int i = 0; i < 6 * m->nbody; ++i) obs[k++] = static_cast<float>(clip_force(d->cfrc_ext[i]));
  }

 protected:
  void reset_model(mjData* d, Rng& rng) const override {
    const mjModel* m = model();
    const double s = reset_noise_scale();
    for (int i = 0; i < m->nq; ++i) d->qpos[i] += rng.uniform(-s, s);
    for (int i = 0; i < m->nv; ++i) d->qvel[i] += s * rng.normal();
  }

  // torso xy from data.xpos (Gymnasium's get_body_com), as left by the last mj_step / mj_forward
  void record_carry(const mjData* d, std::array<double, kCarryDim>& carry) const override {
    carry[0] = d->xpos[3 * torso_];
    carry[1] = d->xpos[3 * torso_ + 1];
  }

  StepOutcome reward(const mjData* d, const std::array<double, kCarryDim>& before, const float* raw) const override {
    const mjModel* m = model();
    const double x_velocity = (d->xpos[3 * torso_] - before[0]) / info_.dt;
    const bool healthy = is_healthy(d);
    const double healthy_reward = (healthy || terminate_) ? healthy_reward_ : 0.0;
    const double rewards = x_velocity + healthy_reward;
    double costs = ctrl_weight_ * sum_sq(raw, info_.act_dim);
    if (use_contact_forces_) {
      double sq = 0;
      for (int i = 0; i < 6 * m->nbody; ++i) {
        const double f = clip_force(d->cfrc_ext[i]);
        sq += f * f;
      }
      costs += contact_weight_ * sq;
    }
    return {rewards - costs, terminate_ && !healthy};
  }

 private:
  double clip_force(double f) const { return std::fmin(force_high_, std::fmax(force_low_, f)); }

  // Gymnasium's state_vector() finite and z within the inclusive range
  bool is_healthy(const mjData* d) const {
    const mjModel* m = model();
    for (int i = 0; i < m->nq; ++i)
      if (!std::isfinite(d->qpos[i])) return false;
    for (int i = 0; i < m->nv; ++i)
      if (!std::isfinite(d->qvel[i])) return false;
    return z_low_ <= d->qpos[2] && d->qpos[2] <= z_high_;
  }

  double ctrl_weight_, contact_weight_, healthy_reward_, z_low_, z_high_, force_low_, force_high_;
  bool use_contact_forces_, terminate_, exclude_xy_;
  int torso_ = -1;
};

}  // namespace

ParamSet ant_params() {
  return ParamSet("Ant-v4", {
      {"ctrl_cost_weight", 0.5, 0.0, 1e6, "weight of the control cost sum(a^2) on the raw action"},
      {"use_contact_forces", 0, 0, 1, "1: append clipped cfrc_ext of all 14 bodies (111 dims) and subtract the contact cost", ParamKind::kFlag},
      {"contact_cost_weight", 5e-4, 0.0, 1e6, "weight of the contact cost sum(clip(cfrc_ext)^2) (only with use_contact_forces=1)"},
      {"healthy_reward", 1.0, -1e6, 1e6, "bonus per step while healthy (v4: also on the terminal step if terminate_when_unhealthy)"},
      {"terminate_when_unhealthy", 1, 0, 1, "1: the episode terminates when the torso leaves healthy_z_range or the state is non-finite", ParamKind::kFlag},
      {"healthy_z_range_low", 0.2, -1e6, 1e6, "lowest healthy torso height qpos[2] (inclusive)"},
      {"healthy_z_range_high", 1.0, -1e6, 1e6, "highest healthy torso height qpos[2] (inclusive)"},
      {"contact_force_range_low", -1.0, -1e6, 1e6, "lower clip bound of each cfrc_ext entry (observation and contact cost)"},
      {"contact_force_range_high", 1.0, -1e6, 1e6, "upper clip bound of each cfrc_ext entry (observation and contact cost)"},
      {"reset_noise_scale", 0.1, 0.0, 10.0, "qpos += U[-s, s] (quaternion not renormalised), qvel += s N(0,1); 0 starts at qpos0 / qvel0"},
      {"exclude_current_positions_from_observation", 1, 0, 1, "1: drop torso x, y (qpos[0:2]) from the observation, 0: keep (+2 dims)", ParamKind::kFlag},
      {"max_episode_steps", 1000, 1, 1e9, "time limit in env steps (sets truncated)", ParamKind::kInteger},
  });
}

std::shared_ptr<const Task> make_ant(const ParamSet& p) { return std::make_shared<Ant>(p); }

}  // namespace curio
