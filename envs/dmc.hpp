#pragma once
// The DeepMind Control Suite tasks (dm_control/suite semantics; facts in docs/tasks.md §14): the base
// every such task derives from, and dm_control's reward helper. One file per domain
// (dmc_pendulum.cpp, dmc_cartpole.cpp, dmc_acrobot.cpp, dmc_ball_in_cup.cpp, dmc_reacher.cpp), each
// with its own MJCF (assets/dmc_<domain>.xml) written from the facts.
//   step    ctrl <- the clamped action; n_sub_steps physics steps, the frames refreshed at the new
//           qpos (dm_control's closing mj_step1), the reward on that post-step state; all of it
//           action_repeat times, the rewards summed; then the observation
//   limit   max_episode_steps dm_control steps (1000: 10 s or 20 s of physics), so the agent sees
//           max_episode_steps / action_repeat steps; never terminates: the last step is a time-limit
//           truncation (dm_control's discount 1: bootstrap through it)
//   reset   qpos0, zero velocity, then dm_control's draws (reset_noise_scale = 1) from the slot's
//           own stream (not NumPy's MT19937: the same distribution, not the same numbers), then mj_forward
#include <cmath>
#include <string>
#include <string_view>
#include <vector>

#include "envs/registry.hpp"

namespace curio::dmc {

// dm_control.utils.rewards.tolerance: 1 inside [lo, hi] (inclusive); outside, 0 when margin = 0,
// else sigmoid(distance to the nearer bound / margin) with value_at_margin at distance 1
enum class Sigmoid { kGaussian, kQuadratic };
double tolerance(double x, double lo, double hi, double margin = 0, Sigmoid sigmoid = Sigmoid::kGaussian,
                 double value_at_margin = 0.1);

// the angle of a (cos, sin) pair, in [-pi, pi]
inline double angle(double cos_value, double sin_value) { return std::atan2(sin_value, cos_value); }
// x wrapped into [-pi, pi)
double wrap_angle(double x);

// the parameters every DMC task has, after the task's own: action_repeat, reset_noise_scale (a
// flag: 0 makes no draws, each drawn quantity at its distribution's centre), max_episode_steps
// (dm_control steps)
ParamSet params(std::string id, std::vector<ParamDef> own = {});

class DmcTask : public MjTask {
 public:
  // the reward of a post-step state (frames refreshed) with the action `raw`: what a step returns
  // per dm_control step (tests evaluate it on states they construct)
  double reward_of(const mjData* d, const float* raw) const { return task_reward(d, raw); }

 protected:
  // id: EnvPool's spelling; obs_dim: the flat observation; n_sub_steps: physics steps per dm_control step
  DmcTask(const std::string& id, std::string_view xml, int obs_dim, int n_sub_steps, const ParamSet& p);

  // the reward of one dm_control step on the post-step state; raw: the action as given (dm_control
  // reads data.ctrl, which MuJoCo leaves unclamped)
  virtual double task_reward(const mjData* d, const float* raw) const = 0;
  // dm_control's initialize_episode draws (qpos, qvel and per-episode quantities)
  virtual void draw_start(mjData* d, Rng& rng) const = 0;
  // the start without draws (reset_noise_scale = 0): each drawn quantity at the centre of its
  // distribution (where that is not qpos0 at rest, the task says so here)
  virtual void fixed_start(mjData* d) const {}

  // entry (row, col) of body b's frame: xmat(d, b, 2, 2) is R_zz, xmat(d, b, 0, 2) is R_xz
  static double xmat(const mjData* d, int b, int row, int col) { return d->xmat[9 * b + 3 * row + col]; }

 private:
  void initialize_episode(mjData* d, Rng& rng) const final;
  StepOutcome reward(const mjData* d, const std::array<double, kCarryDim>& before, const float* raw) const final {
    return {task_reward(d, raw), false};
  }
};

}  // namespace curio::dmc
