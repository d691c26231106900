#pragma once
// The task interface. A task is task logic only — observation, reward, termination, reset noise
// and its documented parameters. The pool (engine/env_pool) owns everything common to all tasks:
// action clamping, time limits (truncated, never terminated), seeding, same-step auto-reset with
// the final observation kept, and instability checks.
//
// A Task object is immutable after construction and shared by all slots; per-env state lives in
// a Slot, which is touched by one thread at a time.
#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "engine/mujoco_support.hpp"
#include "engine/params.hpp"
#include "engine/rng.hpp"

namespace curio {

struct TaskInfo {
  std::string id;                // Gymnasium's spelling, e.g. "HalfCheetah-v4"
  int obs_dim = 0;
  int act_dim = 0;
  int max_episode_steps = 0;     // time limit; reaching it sets truncated
  std::vector<float> act_low;    // (act_dim) action bounds (actuator ctrlrange for MuJoCo tasks)
  std::vector<float> act_high;   // (act_dim)
  double dt = 0;                 // seconds per env step
  int frame_skip = 1;            // physics steps per env step (1 for native tasks)
  // the plane of the state-visitation histogram by default: two observation indices and their
  // ranges, or a point computed from the observation (`derive`, with x = y = -1: an angle unwrapped
  // from its cos / sin entries, a fingertip from joint angles); neither: none (training's
  // visitation.* keys choose one for any task)
  struct VisitPlane {
    int x = -1, y = -1;
    double x_lo = 0, x_hi = 0, y_lo = 0, y_hi = 0;
    void (*derive)(const float* obs, double* xy) = nullptr;  // obs (obs_dim) -> xy (2)
    const char* x_name = "";  // axis names of the plane (documentation and plots)
    const char* y_name = "";
  } visit_plane;
  bool termination_is_goal = false;  // terminating means reaching the goal (MountainCar)
  // the reward is positive only in the goal region (the DeepMind Control sparse tasks): the first
  // training step with a positive reward is the first goal
  bool positive_reward_is_goal = false;
};

// small per-slot task state carried between steps and saved in the state record:
// native tasks keep their whole simulation state here; MuJoCo tasks keep quantities read
// "before the step" (e.g. Ant's lagged torso x), so that a restored slot continues identically.
inline constexpr int kCarryDim = 8;

struct Slot {
  MjDataPtr data;                            // null for native tasks
  std::array<double, kCarryDim> carry{};     // task-carried state (see above)
  std::vector<double> act_clamped;           // (act_dim) action clamped to the bounds, for the simulation
  Rng rng;                                   // reset noise stream, keyed by (seed, kEnvReset, env index)
  std::int32_t episode_step = 0;             // steps taken in the current episode
  double episode_return = 0;                 // sum of rewards in the current episode
  std::int64_t episode_id = 0;               // episodes started by this slot, minus one
  std::array<int, mjNWARNING> warnings_seen{};  // snapshot of mjData::warning[].number
};

struct StepOutcome {
  double reward = 0;
  bool terminated = false;
};

class Task {
 public:
  virtual ~Task() = default;
  const TaskInfo& info() const { return info_; }
  const ParamSet& params() const { return params_; }
  // the shared model, owned by the task (valid while the task lives); null for native tasks
  virtual const mjModel* model() const { return nullptr; }
  // make a fresh slot's simulation data (MuJoCo tasks allocate mjData here)
  virtual void init_slot(Slot& slot) const {}
  // start a new episode: draws from slot.rng; leaves the slot ready to observe
  virtual void reset(Slot& slot) const = 0;
  // advance one env step. `raw` is the action as given (control costs use it), slot.act_clamped the
  // action clamped to the bounds (the simulation uses it).
  virtual StepOutcome step(Slot& slot, const float* raw) const = 0;
  // write the observation (obs_dim floats)
  virtual void observe(const Slot& slot, float* obs) const = 0;
  // whether the slot's simulation is still numerically sound after a step (finite state, no new
  // MuJoCo warnings); the pool resets an unsound slot and counts it
  virtual bool sound(Slot& slot) const;

 protected:
  TaskInfo info_;
  ParamSet params_;
};

// Base of every MuJoCo task: implements reset (mj_resetData → episode hook → mj_forward) and step
// (ctrl ← clamped action → mj_step × frame_skip → mj_rnePostConstraint once if needed → reward hook).
// Derived classes supply the hooks only. With an action repeat of k (DeepMind Control tasks), the
// frame_skip physics steps are cut into k equal groups, each followed by a refresh of the
// kinematics (refresh_kinematics_) and the reward hook; the step's reward is the sum of the k.
class MjTask : public Task {
 public:
  const mjModel* model() const override { return model_->get(); }
  void init_slot(Slot& slot) const override;
  void reset(Slot& slot) const final;
  StepOutcome step(Slot& slot, const float* raw) const final;
  bool sound(Slot& slot) const override;

 protected:
  // loads the model, fills info_ (dims from the model and `obs_dim`, bounds from actuator_ctrlrange)
  MjTask(std::string id, std::string_view xml, int obs_dim, int frame_skip, int max_episode_steps,
         bool rne_post_constraint);
  // draw the episode's start (called after mj_resetData, so qpos / qvel hold qpos0 and 0); by
  // default reset_model when the `reset_noise_scale` parameter is not 0
  virtual void initialize_episode(mjData* d, Rng& rng) const;
  // add reset noise to d->qpos / d->qvel (called after mj_resetData, so they hold qpos0 and 0);
  // not called when the `reset_noise_scale` parameter is 0: then the episode starts exactly at
  // the model's qpos0 / qvel0, the deterministic centre of the initial-state distribution. By
  // default Gymnasium's form, as reset_noise_ says (s = reset_noise_scale): every qpos += U[-s, s],
  // then every qvel += U[-s, s] (kUniform) or s N(0, 1) (kNormal); nothing for kNone
  virtual void reset_model(mjData* d, Rng& rng) const;
  // record the quantities the next step's reward reads "before" the step (called after reset's
  // mj_forward and after every step, before `observe`)
  virtual void record_carry(const mjData* d, std::array<double, kCarryDim>& carry) const {}
  // reward and termination after the physics; `before` is the carry recorded before this step
  virtual StepOutcome reward(const mjData* d, const std::array<double, kCarryDim>& before,
                             const float* raw) const = 0;

  // helpers for hooks
  // the observation's usual head: qpos[qpos_from:] then qvel, each qvel clipped to [-clip, clip]
  // when clip > 0; returns the number of entries written
  int observe_qpos_qvel(const mjData* d, int qpos_from, float* obs, double clip = 0) const;
  int body_id(const char* name) const;
  int site_id(const char* name) const;
  int geom_id(const char* name) const;
  double reset_noise_scale() const { return params_.get("reset_noise_scale"); }

  std::shared_ptr<const SharedModel> model_;
  bool rne_post_constraint_ = false;
  enum class ResetNoise { kNone, kUniform, kNormal };
  ResetNoise reset_noise_ = ResetNoise::kNone;  // the velocity noise of the default reset_model
  int action_repeat_ = 1;            // reward groups per step (divides frame_skip)
  bool refresh_kinematics_ = false;  // frames at the new qpos after each group (task.cpp: how);
                                     // not with rne_post_constraint_ (contact forces would lag)
};

// sum of squares of the raw action (control costs)
inline double sum_sq(const float* a, int n) {
  double s = 0;
  for (int i = 0; i < n; ++i) s += static_cast<double>(a[i]) * static_cast<double>(a[i]);
  return s;
}

}  // namespace curio
