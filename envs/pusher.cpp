// Pusher-v4 (Gymnasium mujoco/pusher_v4.py semantics; facts in docs/tasks.md §1, §11) and Pusher-v5
// (pusher_v5.py, docs/tasks.md §11.1): v5 takes both distances after the physics step, adds the
// frame_skip parameter and runs pusher_v5.xml, which differs from v4's model only in the object
// (its invisible sphere removed, the cylinder's density 1e-5 -> 0.01: 600x the mass); here that
// model is derived from curio's pusher.xml by those two edits. Observation and reset are v4's.
//   obs        = qpos[0:7] (arm) + qvel[0:7] + xpos of tips_arm, object, goal (3 each)   (23)
//   reward     = -reward_dist_weight |object - goal| - reward_control_weight sum(a^2)
//                - reward_near_weight |object - tips_arm|, the two distances taken BEFORE the physics
//                step (v4): from the body xpos the previous step's last substep (or the reset's
//                mj_forward) left, kept in the carry as the two norms; v5: the norms of the xpos
//                the step left (lagging, docs/tasks.md §1.4), as observed
//   never terminates; time limit 100
//   reset      arm qpos = qpos0 (no noise); object offset c = (U[-0.3, 0], U[-0.2, 0.2]) rejected until
//              |c| > 0.17 (c goes to obj_slidey, obj_slidex: world object = (0.45 + c2, -0.05 + c1));
//              goal offset 0; arm qvel = U[-s, s] with s = reset_noise_scale (0.005, Gymnasium's fixed
//              half-width), object/goal qvel 0. reset_noise_scale = 0 skips all of it (no object offset)
// Euler, 20 solver iterations, gravity 0, timestep 0.01, frame_skip 5, dt 0.05.
#include <cmath>

#include "envs/assets.hpp"
#include "envs/gym_version.hpp"
#include "envs/registry.hpp"

namespace curio {
namespace {

// pusher_v5.xml: the object's invisible sphere removed, its cylinder's density 1e-5 -> 0.01
std::string pusher_xml_for(GymVersion v) {
  if (v == GymVersion::kV4) return std::string(assets::pusher_xml());
  return edit_xml(assets::pusher_xml(),
                  {{R"(<geom name="object_ball" type="sphere" size=".05" density="1e-5" rgba="1 1 1 0"/>)", ""},
                   {R"(<geom name="object" type="cylinder" size=".05 .05" density="1e-5")",
                    R"(<geom name="object" type="cylinder" size=".05 .05" density=".01")"}},
                  "pusher_v5.xml");
}

class Pusher final : public MjTask {
 public:
  Pusher(const ParamSet& p, GymVersion v)
      : MjTask(gym_id("Pusher", v), pusher_xml_for(v), /*obs_dim=*/23, frame_skip_of(p, 5),
               static_cast<int>(p.get("max_episode_steps")), /*rne_post_constraint=*/false),
        tips_(body_id("tips_arm")),
        object_(body_id("object")),
        goal_(body_id("goal")),
        post_step_(v == GymVersion::kV5) {
    params_ = p;
    near_weight_ = p.get("reward_near_weight");
    dist_weight_ = p.get("reward_dist_weight");
    ctrl_weight_ = p.get("reward_control_weight");
  }

  void observe(const Slot& s, float* obs) const override {
    const mjData* d = s.data.get();
    for (int i = 0; i < 7; ++i) obs[i] = static_cast<float>(d->qpos[i]);
    for (int i = 0; i < 7; ++i) obs[7 + i] = static_cast<float>(d->qvel[i]);
    for (int k = 0; k < 3; ++k) {
      obs[14 + k] = static_cast<float>(d->xpos[3 * tips_ + k]);
      obs[17 + k] = static_cast<float>(d->xpos[3 * object_ + k]);
      obs[20 + k] = static_cast<float>(d->xpos[3 * goal_ + k]);
    }
  }

 protected:
  void reset_model(mjData* d, Rng& rng) const override {
    const mjModel* m = model();
    const double s = reset_noise_scale();
    // object offset by rejection outside the disc of radius 0.17 around the goal offset (0, 0)
    double c1, c2;
    do {
      c1 = rng.uniform(-0.3, 0.0);
      c2 = rng.uniform(-0.2, 0.2);
    } while (!(std::sqrt(c1 * c1 + c2 * c2) > 0.17));
    d->qpos[7] = c1;
    d->qpos[8] = c2;
    d->qpos[9] = d->qpos[10] = 0.0;
    for (int i = 0; i < m->nv - 4; ++i) d->qvel[i] += rng.uniform(-s, s);
    for (int i = m->nv - 4; i < m->nv; ++i) d->qvel[i] = 0.0;
  }

  // the two distances from the arrays as they stand (lagging after a step)
  void record_carry(const mjData* d, std::array<double, kCarryDim>& carry) const override {
    carry[0] = dist(d, object_, tips_);
    carry[1] = dist(d, object_, goal_);
  }

  StepOutcome reward(const mjData* d, const std::array<double, kCarryDim>& before, const float* raw) const override {
    // v4: the norms carried from before the step; v5: those this step left (recorded the same way)
    std::array<double, kCarryDim> after{};
    if (post_step_) record_carry(d, after);
    const std::array<double, kCarryDim>& norms = post_step_ ? after : before;
    const double r = -dist_weight_ * norms[1] - ctrl_weight_ * sum_sq(raw, info_.act_dim) - near_weight_ * norms[0];
    return {r, false};
  }

 private:
  static double dist(const mjData* d, int a, int b) {
    double s = 0;
    for (int k = 0; k < 3; ++k) {
      const double v = d->xpos[3 * a + k] - d->xpos[3 * b + k];
      s += v * v;
    }
    return std::sqrt(s);
  }

  int tips_, object_, goal_;
  bool post_step_;  // v5: the distances after the physics step
  double near_weight_, dist_weight_, ctrl_weight_;
};

}  // namespace

static ParamSet pusher_param_set(GymVersion v) {
  const bool v5 = v == GymVersion::kV5;
  std::vector<ParamDef> defs = {
      {"reward_near_weight", 0.5, -1e6, 1e6,
       v5 ? "weight of the post-step object-tips_arm distance penalty"
          : "weight of the pre-step object-tips_arm distance penalty"},
      {"reward_dist_weight", 1.0, -1e6, 1e6,
       v5 ? "weight of the post-step object-goal distance penalty"
          : "weight of the pre-step object-goal distance penalty"},
      {"reward_control_weight", 0.1, 0.0, 1e6, "weight of the control cost sum(a^2) on the raw action"},
      {"reset_noise_scale", 0.005, 0.0, 10.0, "arm qvel = U[-s, s] at reset (Gymnasium's fixed 0.005); 0 starts at qpos0 / qvel0 (no object offset)"},
      {"max_episode_steps", 100, 1, 1e9, "time limit in env steps (sets truncated)", ParamKind::kInteger},
  };
  if (v5) add_frame_skip_param(defs, 5);
  return ParamSet(gym_id("Pusher", v), std::move(defs));
}

ParamSet pusher_params() { return pusher_param_set(GymVersion::kV4); }
ParamSet pusher_v5_params() { return pusher_param_set(GymVersion::kV5); }
std::shared_ptr<const Task> make_pusher(const ParamSet& p) { return std::make_shared<Pusher>(p, GymVersion::kV4); }
std::shared_ptr<const Task> make_pusher_v5(const ParamSet& p) { return std::make_shared<Pusher>(p, GymVersion::kV5); }

}  // namespace curio
