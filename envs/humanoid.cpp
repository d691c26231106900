// Humanoid-v4 (Gymnasium mujoco/humanoid_v4.py semantics; facts in docs/tasks.md §1, §6) and
// Humanoid-v5 (humanoid_v5.py, docs/tasks.md §6.1). v5's differences, each expressed once below:
//   - the observation drops the world-body rows of cinert, cvel and cfrc_ext and the free joint's
//     6 qfrc_actuator entries -> 348 (350); include_cinert/cvel/qfrc_actuator/cfrc_ext_in_observation
//     drop whole blocks (45 with all four off)
//   - the contact cost clip(contact_cost_weight sum(cfrc_ext^2) over all 14 rows, unclipped
//     entries, contact_cost_range_low, _high) is subtracted
//   - the healthy reward is paid only while healthy (not on the terminal step)
//   - frame_skip is a parameter
//   health, reset and the lagged centre-of-mass velocity are v4's.
//   obs    = qpos[2:24] (22; qpos[0:2] too if exclude_current_positions_from_observation = 0)
//            + qvel (23) + cinert (14 x 10) + cvel (14 x 6) + qfrc_actuator (23) + cfrc_ext (14 x 6)
//            -> 376 (378); world-body rows and free-joint actuator forces included (always 0);
//            all arrays as left by the last mj_step and the mj_rnePostConstraint call after it
//   reward = forward_reward_weight (com_after - com_before)/dt
//            + healthy_reward * float(healthy or terminate_when_unhealthy) - ctrl_cost_weight sum(a^2),
//            com = x of the mass-weighted mean of data.xipos over all bodies (lagging, docs/tasks.md §1.4; "before"
//            = the carry recorded after the previous step / reset); a = the raw action (Gymnasium
//            squares data.ctrl, which holds the raw action: MuJoCo 2.2.2 clamps a local copy only).
//            v4 has no contact cost (v3 had one; v5 restored it)
//   healthy = healthy_z_range_low < qpos[2] < healthy_z_range_high (strict);
//            terminated = not healthy if terminate_when_unhealthy, else never
//   reset  qpos += U[-s, s] (all 24, quaternion not renormalised by the task; MuJoCo 2.2.2's
//            mj_forward then normalises it in place, as under Gymnasium), qvel += U[-s, s],
//            s = reset_noise_scale
// RK4, timestep 0.003, PGS solver with 50 iterations, frame_skip 5, dt 0.015; mj_rnePostConstraint
// after every frame skip (cfrc_ext is part of the observation; v5: whenever it is observed or
// charged, nothing else reads what the call computes).
#include <cmath>
#include <limits>

#include "engine/error.hpp"
#include "envs/assets.hpp"
#include "envs/gym_version.hpp"
#include "envs/registry.hpp"

namespace curio {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// the observation blocks (v4: all, world rows and free-joint dofs included)
struct HumanoidBlocks {
  bool cinert = true, cvel = true, qfrc_actuator = true, cfrc_ext = true;
  int first_row = 0;  // first body row of cinert, cvel, cfrc_ext (v5: 1, the world dropped)
  int first_dof = 0;  // first qfrc_actuator entry (v5: 6, the free joint dropped)
  int dim(bool exclude_xy) const {
    const int rows = 14 - first_row;
    return (exclude_xy ? 45 : 47) + (cinert ? 10 * rows : 0) + (cvel ? 6 * rows : 0) +
           (qfrc_actuator ? 23 - first_dof : 0) + (cfrc_ext ? 6 * rows : 0);
  }
};

HumanoidBlocks humanoid_blocks(const ParamSet& p, GymVersion v) {
  if (v == GymVersion::kV4) return {};
  return {p.flag("include_cinert_in_observation"), p.flag("include_cvel_in_observation"),
          p.flag("include_qfrc_actuator_in_observation"), p.flag("include_cfrc_ext_in_observation"), 1, 6};
}

// cfrc_ext is read when observed or charged with a non-zero weight (with weight 0 the cost is
// clip(0, low, high) whatever cfrc_ext holds)
bool humanoid_reads_forces(const ParamSet& p, GymVersion v) {
  return humanoid_blocks(p, v).cfrc_ext || (v == GymVersion::kV5 && p.get("contact_cost_weight") != 0.0);
}

class Humanoid final : public MjTask {
 public:
  Humanoid(const ParamSet& p, GymVersion v)
      : MjTask(gym_id("Humanoid", v), assets::humanoid_xml(),
               humanoid_blocks(p, v).dim(p.flag("exclude_current_positions_from_observation")), frame_skip_of(p, 5),
               static_cast<int>(p.get("max_episode_steps")),
               /*rne_post_constraint=*/humanoid_reads_forces(p, v)),
        blocks_(humanoid_blocks(p, v)) {
    params_ = p;
    reset_noise_ = ResetNoise::kUniform;
    bonus_when_terminal_ = v == GymVersion::kV4;
    charge_contacts_ = v == GymVersion::kV5;
    zero_forces_at_reset_ = v == GymVersion::kV5;
    if (charge_contacts_) {
      contact_weight_ = p.get("contact_cost_weight");
      contact_low_ = p.get("contact_cost_range_low");
      contact_high_ = p.get("contact_cost_range_high");
      if (contact_low_ > contact_high_)
        throw Error(info_.id + ": contact_cost_range_low must not exceed contact_cost_range_high");
    }
    forward_weight_ = p.get("forward_reward_weight");
    ctrl_weight_ = p.get("ctrl_cost_weight");
    healthy_reward_ = p.get("healthy_reward");
    terminate_ = p.flag("terminate_when_unhealthy");
    z_low_ = p.get("healthy_z_range_low");
    z_high_ = p.get("healthy_z_range_high");
    exclude_xy_ = p.flag("exclude_current_positions_from_observation");
    if (z_low_ > z_high_) throw Error(info_.id + ": healthy_z_range_low must not exceed healthy_z_range_high");
    const mjModel* m = model();
    total_mass_ = 0;
    for (int b = 0; b < m->nbody; ++b) total_mass_ += m->body_mass[b];
  }

  void observe(const Slot& s, float* obs) const override {
    const mjModel* m = model();
    const mjData* d = s.data.get();
    int k = observe_qpos_qvel(d, exclude_xy_ ? 2 : 0, obs);
    const int row = blocks_.first_row;
    if (blocks_.cinert)
      for (int i = 10 * row; i < 10 * m->nbody; ++i) obs[k++] = static_cast<float>(d->cinert[i]);
    if (blocks_.cvel)
      for (int i = 6 * row; i < 6 * m->nbody; ++i) obs[k++] = static_cast<float>(d->cvel[i]);
    if (blocks_.qfrc_actuator)
      for (int i = blocks_.first_dof; i < m->nv; ++i) obs[k++] = static_cast<float>(d->qfrc_actuator[i]);
    if (blocks_.cfrc_ext) {
      // v5's reset observation has zero contact forces, as Gymnasium's (at_reset)
      const bool zero = zero_forces_at_reset_ && at_reset(d);
      for (int i = 6 * row; i < 6 * m->nbody; ++i) obs[k++] = zero ? 0.f : static_cast<float>(d->cfrc_ext[i]);
    }
  }

 protected:
  // centre of mass xy from data.xipos, as left by the last mj_step / mj_forward
  void record_carry(const mjData* d, std::array<double, kCarryDim>& carry) const override {
    carry[0] = com(d, 0);
    carry[1] = com(d, 1);
  }

  StepOutcome reward(const mjData* d, const std::array<double, kCarryDim>& before, const float* raw) const override {
    const double x_velocity = (com(d, 0) - before[0]) / info_.dt;
    const bool healthy = z_low_ < d->qpos[2] && d->qpos[2] < z_high_;
    const double healthy_reward = (healthy || (terminate_ && bonus_when_terminal_)) ? healthy_reward_ : 0.0;
    const double rewards = forward_weight_ * x_velocity + healthy_reward;
    double costs = ctrl_weight_ * sum_sq(raw, info_.act_dim);
    if (charge_contacts_) {
      // v5: the weighted sum of squares of the raw cfrc_ext (all 14 rows), then the total clipped
      // (with weight 0 cfrc_ext may not be computed: the weighted sum is 0)
      const mjModel* m = model();
      double weighted = 0;
      if (contact_weight_ != 0.0) {
        double sq = 0;
        for (int i = 0; i < 6 * m->nbody; ++i) sq += d->cfrc_ext[i] * d->cfrc_ext[i];
        weighted = contact_weight_ * sq;
      }
      costs += std::fmin(contact_high_, std::fmax(contact_low_, weighted));
    }
    return {rewards - costs, terminate_ && !healthy};
  }

 private:
  // coordinate `axis` of the mass-weighted mean of the bodies' xipos
  double com(const mjData* d, int axis) const {
    const mjModel* m = model();
    double s = 0;
    for (int b = 0; b < m->nbody; ++b) s += m->body_mass[b] * d->xipos[3 * b + axis];
    return s / total_mass_;
  }

  double forward_weight_, ctrl_weight_, healthy_reward_, z_low_, z_high_, total_mass_;
  bool terminate_, exclude_xy_;
  HumanoidBlocks blocks_;
  bool bonus_when_terminal_;  // v4: the bonus is paid on the terminal unhealthy step too
  bool charge_contacts_;      // v5: the contact cost is part of the reward
  bool zero_forces_at_reset_;  // v5: the reset observation's cfrc_ext is 0 (v4: the last step's)
  double contact_weight_ = 0, contact_low_ = 0, contact_high_ = 0;
};

}  // namespace

static ParamSet humanoid_param_set(GymVersion v) {
  if (v == GymVersion::kV5) {
    std::vector<ParamDef> defs = {
        {"forward_reward_weight", 1.25, -1e6, 1e6, "weight of the forward velocity of the centre of mass"},
        {"ctrl_cost_weight", 0.1, 0.0, 1e6, "weight of the control cost sum(a^2) on the raw action"},
        {"contact_cost_weight", 5e-7, 0.0, 1e6, "weight of the contact cost sum(cfrc_ext^2) over all 14 bodies (0 turns it off)"},
        {"contact_cost_range_low", -kInf, -kInf, kInf, "lower clip bound of the weighted contact cost; default -inf"},
        {"contact_cost_range_high", 10.0, -kInf, kInf, "upper clip bound of the weighted contact cost"},
        {"healthy_reward", 5.0, -1e6, 1e6, "bonus per step, paid while healthy (v5: not on the terminal step)"},
        {"terminate_when_unhealthy", 1, 0, 1, "1: the episode terminates when the torso height leaves healthy_z_range", ParamKind::kFlag},
        {"healthy_z_range_low", 1.0, -1e6, 1e6, "healthy iff qpos[2] is above this (strict)"},
        {"healthy_z_range_high", 2.0, -1e6, 1e6, "healthy iff qpos[2] is below this (strict)"},
        {"reset_noise_scale", 1e-2, 0.0, 10.0, "qpos += U[-s, s] (quaternion not renormalised), qvel += U[-s, s]; 0 starts at qpos0 / qvel0"},
        {"exclude_current_positions_from_observation", 1, 0, 1, "1: drop torso x, y (qpos[0:2]) from the observation, 0: keep (350 dims)", ParamKind::kFlag},
        {"include_cinert_in_observation", 1, 0, 1, "1: observe cinert of bodies 1..13 (130 dims)", ParamKind::kFlag},
        {"include_cvel_in_observation", 1, 0, 1, "1: observe cvel of bodies 1..13 (78 dims)", ParamKind::kFlag},
        {"include_qfrc_actuator_in_observation", 1, 0, 1, "1: observe qfrc_actuator[6:23] (17 dims)", ParamKind::kFlag},
        {"include_cfrc_ext_in_observation", 1, 0, 1, "1: observe cfrc_ext of bodies 1..13, unclipped (78 dims)", ParamKind::kFlag},
        {"max_episode_steps", 1000, 1, 1e9, "time limit in env steps (sets truncated)", ParamKind::kInteger},
    };
    add_frame_skip_param(defs, 5);
    return ParamSet("Humanoid-v5", std::move(defs));
  }
  return ParamSet("Humanoid-v4", {
      {"forward_reward_weight", 1.25, -1e6, 1e6, "weight of the forward velocity of the centre of mass"},
      {"ctrl_cost_weight", 0.1, 0.0, 1e6, "weight of the control cost sum(a^2) on the raw action (v4 has no contact cost)"},
      {"healthy_reward", 5.0, -1e6, 1e6, "bonus per step while healthy (v4: also on the terminal step if terminate_when_unhealthy)"},
      {"terminate_when_unhealthy", 1, 0, 1, "1: the episode terminates when the torso height leaves healthy_z_range", ParamKind::kFlag},
      {"healthy_z_range_low", 1.0, -1e6, 1e6, "healthy iff qpos[2] is above this (strict)"},
      {"healthy_z_range_high", 2.0, -1e6, 1e6, "healthy iff qpos[2] is below this (strict)"},
      {"reset_noise_scale", 1e-2, 0.0, 10.0, "qpos += U[-s, s] (quaternion not renormalised), qvel += U[-s, s]; 0 starts at qpos0 / qvel0"},
      {"exclude_current_positions_from_observation", 1, 0, 1, "1: drop torso x, y (qpos[0:2]) from the observation, 0: keep (378 dims)", ParamKind::kFlag},
      {"max_episode_steps", 1000, 1, 1e9, "time limit in env steps (sets truncated)", ParamKind::kInteger},
  });
}

ParamSet humanoid_params() { return humanoid_param_set(GymVersion::kV4); }
ParamSet humanoid_v5_params() { return humanoid_param_set(GymVersion::kV5); }
std::shared_ptr<const Task> make_humanoid(const ParamSet& p) { return std::make_shared<Humanoid>(p, GymVersion::kV4); }
std::shared_ptr<const Task> make_humanoid_v5(const ParamSet& p) {
  return std::make_shared<Humanoid>(p, GymVersion::kV5);
}

}  // namespace curio
