// Ant-v4 (Gymnasium mujoco/ant_v4.py semantics; facts in docs/tasks.md §1, §5) and Ant-v5 (ant_v5.py,
// docs/tasks.md §5.1). v5's differences, each expressed once below:
//   - the observation appends clip(cfrc_ext) of bodies 1..13 (78, the world row dropped) unless
//     include_cfrc_ext_in_observation = 0 -> 105 (107), or 27 (29); use_contact_forces is gone
//   - the contact cost is always subtracted (contact_cost_weight = 0 turns it off), summed over
//     all 14 rows (the world row is 0)
//   - forward_reward_weight multiplies the velocity; main_body (a body id) replaces the torso
//   - the healthy reward is paid only while healthy (not on the terminal step)
//   - frame_skip is a parameter
//   health, reset and the lagged xpos velocity are v4's.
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
// skip only when cfrc_ext is read (v4: use_contact_forces = 1; v5: a cfrc_ext observation or a
// non-zero contact weight): nothing else reads cfrc_ext/cacc/cfrc_int and the call does not touch
// the state, so skipping it otherwise changes no observation, reward or trajectory.
#include <cmath>

#include "engine/error.hpp"
#include "envs/assets.hpp"
#include "envs/gym_version.hpp"
#include "envs/registry.hpp"

namespace curio {
namespace {

// v4: use_contact_forces observes all 14 rows and charges the contact cost; v5: the cost always,
// the observation (rows 1..13) per include_cfrc_ext_in_observation
bool ant_observes_forces(const ParamSet& p, GymVersion v) {
  return p.flag(v == GymVersion::kV5 ? "include_cfrc_ext_in_observation" : "use_contact_forces");
}
bool ant_charges_contacts(const ParamSet& p, GymVersion v) {
  return v == GymVersion::kV5 ? p.get("contact_cost_weight") != 0.0 : p.flag("use_contact_forces");
}

int ant_obs_dim(const ParamSet& p, GymVersion v) {
  const int base = p.flag("exclude_current_positions_from_observation") ? 27 : 29;
  const int rows = v == GymVersion::kV5 ? 13 : 14;
  return base + (ant_observes_forces(p, v) ? rows * 6 : 0);
}

class Ant final : public MjTask {
 public:
  Ant(const ParamSet& p, GymVersion v)
      : MjTask(gym_id("Ant", v), assets::ant_xml(), ant_obs_dim(p, v), frame_skip_of(p, 5),
               static_cast<int>(p.get("max_episode_steps")),
               /*rne_post_constraint=*/ant_observes_forces(p, v) || ant_charges_contacts(p, v)) {
    params_ = p;
    reset_noise_ = ResetNoise::kNormal;
    const bool v5 = v == GymVersion::kV5;
    forward_weight_ = v5 ? p.get("forward_reward_weight") : 1.0;  // v4 has none: 1 x v == v exactly
    ctrl_weight_ = p.get("ctrl_cost_weight");
    observe_forces_ = ant_observes_forces(p, v);
    first_force_row_ = v5 ? 1 : 0;
    charge_contacts_ = ant_charges_contacts(p, v);
    bonus_when_terminal_ = !v5;
    zero_forces_at_reset_ = v5;
    contact_weight_ = p.get("contact_cost_weight");
    healthy_reward_ = p.get("healthy_reward");
    terminate_ = p.flag("terminate_when_unhealthy");
    z_low_ = p.get("healthy_z_range_low");
    z_high_ = p.get("healthy_z_range_high");
    force_low_ = p.get("contact_force_range_low");
    force_high_ = p.get("contact_force_range_high");
    exclude_xy_ = p.flag("exclude_current_positions_from_observation");
    if (z_low_ > z_high_) throw Error(info_.id + ": healthy_z_range_low must not exceed healthy_z_range_high");
    if (force_low_ > force_high_)
      throw Error(info_.id + ": contact_force_range_low must not exceed contact_force_range_high");
    main_body_ = v5 ? static_cast<int>(p.get("main_body")) : body_id("torso");
    if (main_body_ >= model()->nbody) throw Error(info_.id + ": main_body must be a body id below 14");
  }

  void observe(const Slot& s, float* obs) const override {
    const mjModel* m = model();
    const mjData* d = s.data.get();
    int k = observe_qpos_qvel(d, exclude_xy_ ? 2 : 0, obs);
    if (observe_forces_) {
      // v5's reset observation has zero contact forces, as Gymnasium's (at_reset)
      const bool zero = zero_forces_at_reset_ && at_reset(d);
      for (int i = 6 * first_force_row_; i < 6 * m->nbody; ++i)
        obs[k++] = zero ? 0.f : static_cast<float>(clip_force(d->cfrc_ext[i]));
    }
  }

 protected:
  // torso (v5: main_body) xy from data.xpos (Gymnasium's get_body_com / body().xpos), as left by the
  // last mj_step / mj_forward
  void record_carry(const mjData* d, std::array<double, kCarryDim>& carry) const override {
    carry[0] = d->xpos[3 * main_body_];
    carry[1] = d->xpos[3 * main_body_ + 1];
  }

  StepOutcome reward(const mjData* d, const std::array<double, kCarryDim>& before, const float* raw) const override {
    const mjModel* m = model();
    const double x_velocity = (d->xpos[3 * main_body_] - before[0]) / info_.dt;
    const bool healthy = is_healthy(d);
    const double healthy_reward = (healthy || (terminate_ && bonus_when_terminal_)) ? healthy_reward_ : 0.0;
    const double rewards = forward_weight_ * x_velocity + healthy_reward;
    double costs = ctrl_weight_ * sum_sq(raw, info_.act_dim);
    if (charge_contacts_) {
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

  double forward_weight_, ctrl_weight_, contact_weight_, healthy_reward_, z_low_, z_high_, force_low_, force_high_;
  bool observe_forces_, charge_contacts_, terminate_, exclude_xy_;
  bool bonus_when_terminal_;  // v4: the bonus is paid on the terminal unhealthy step too
  bool zero_forces_at_reset_;  // v5: the reset observation's contact forces are 0 (v4: the last step's)
  int first_force_row_;       // first cfrc_ext row observed: v4 0 (the world too), v5 1
  int main_body_ = -1;        // the body whose xpos gives the velocity (v4: the torso)
};

}  // namespace

static ParamSet ant_param_set(GymVersion v) {
  if (v == GymVersion::kV5) {
    std::vector<ParamDef> defs = {
        {"forward_reward_weight", 1.0, -1e6, 1e6, "weight of the forward velocity of main_body"},
        {"ctrl_cost_weight", 0.5, 0.0, 1e6, "weight of the control cost sum(a^2) on the raw action"},
        {"contact_cost_weight", 5e-4, 0.0, 1e6, "weight of the contact cost sum(clip(cfrc_ext)^2) over all 14 bodies (always on; 0 turns it off)"},
        {"healthy_reward", 1.0, -1e6, 1e6, "bonus per step, paid while healthy (v5: not on the terminal step)"},
        {"main_body", 1, 0, 13, "body id whose xpos x gives the forward velocity (1: torso)", ParamKind::kInteger},
        {"terminate_when_unhealthy", 1, 0, 1, "1: the episode terminates when the torso leaves healthy_z_range or the state is non-finite", ParamKind::kFlag},
        {"healthy_z_range_low", 0.2, -1e6, 1e6, "lowest healthy torso height qpos[2] (inclusive)"},
        {"healthy_z_range_high", 1.0, -1e6, 1e6, "highest healthy torso height qpos[2] (inclusive)"},
        {"contact_force_range_low", -1.0, -1e6, 1e6, "lower clip bound of each cfrc_ext entry (observation and contact cost)"},
        {"contact_force_range_high", 1.0, -1e6, 1e6, "upper clip bound of each cfrc_ext entry (observation and contact cost)"},
        {"reset_noise_scale", 0.1, 0.0, 10.0, "qpos += U[-s, s] (quaternion not renormalised), qvel += s N(0,1); 0 starts at qpos0 / qvel0"},
        {"exclude_current_positions_from_observation", 1, 0, 1, "1: drop torso x, y (qpos[0:2]) from the observation, 0: keep (+2 dims)", ParamKind::kFlag},
        {"include_cfrc_ext_in_observation", 1, 0, 1, "1: append clipped cfrc_ext of bodies 1..13 (78 dims, 105 in all), 0: drop them (27)", ParamKind::kFlag},
        {"max_episode_steps", 1000, 1, 1e9, "time limit in env steps (sets truncated)", ParamKind::kInteger},
    };
    add_frame_skip_param(defs, 5);
    return ParamSet("Ant-v5", std::move(defs));
  }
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

ParamSet ant_params() { return ant_param_set(GymVersion::kV4); }
ParamSet ant_v5_params() { return ant_param_set(GymVersion::kV5); }
std::shared_ptr<const Task> make_ant(const ParamSet& p) { return std::make_shared<Ant>(p, GymVersion::kV4); }
std::shared_ptr<const Task> make_ant_v5(const ParamSet& p) { return std::make_shared<Ant>(p, GymVersion::kV5); }

}  // namespace curio
