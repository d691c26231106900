// MountainCarContinuous-v0 (Gymnasium classic_control/continuous_mountain_car.py), native task;
// facts in docs/tasks.md §12.
// State (position p, velocity v) in the slot's carry, stored back as float32 after each step as
// Gymnasium does (np.float32 state array).
//   f = clip(a, -1, 1);  v += power f - 0.0025 cos(3p), clip to +-0.07;  p += v, clip to [-1.2, 0.6];
//   if p == -1.2 and v < 0: v = 0  (inelastic left wall)
//   terminated = p >= 0.45 and v >= goal_velocity;  reward = 100 [terminated] - 0.1 a^2 (raw a)
// Initial p ~ U[-0.6, -0.4], v = 0; time limit 999.
#include <algorithm>
#include <cmath>

#include "envs/registry.hpp"

namespace curio {
namespace {

class MountainCar final : public Task {
 public:
  explicit MountainCar(const ParamSet& p) {
    params_ = p;
    power_ = p.get("power");
    goal_velocity_ = p.get("goal_velocity");
    noise_ = p.get("reset_noise_scale");
    info_.id = "MountainCarContinuous-v0";
    info_.obs_dim = 2;
    info_.act_dim = 1;
    info_.max_episode_steps = static_cast<int>(p.get("max_episode_steps"));
    info_.act_low = {-1.0f};
    info_.act_high = {1.0f};
    // position x velocity over the observation bounds (Gymnasium's low / high)
    info_.visit_plane = {0, 1, kMinPosition, kMaxPosition, -kMaxSpeed, kMaxSpeed};
    info_.termination_is_goal = true;
    info_.dt = 1.0;
  }

  void reset(Slot& s) const override {
    s.carry.fill(0.0);
    // p ~ U[-0.6, -0.4] = -0.5 + U[-0.1, 0.1] x reset_noise_scale (0: the centre, -0.5)
    const double p = noise_ != 0.0 ? s.rng.uniform(-0.5 - 0.1 * noise_, -0.5 + 0.1 * noise_) : -0.5;
    s.carry[0] = p;  // float64 at reset, as Gymnasium's reset state; float32 from the first step on
  }

  StepOutcome step(Slot& s, const float* raw) const override {
    double p = s.carry[0];
    double v = s.carry[1];
    const double force = s.act_clamped[0];
    v += force * power_ - 0.0025 * std::cos(3.0 * p);
    v = std::clamp(v, -kMaxSpeed, kMaxSpeed);
    p += v;
    p = std::clamp(p, kMinPosition, kMaxPosition);
    if (p == kMinPosition && v < 0) v = 0;
    const bool terminated = p >= kGoalPosition && v >= goal_velocity_;
    double reward = terminated ? 100.0 : 0.0;
    reward -= 0.1 * static_cast<double>(raw[0]) * static_cast<double>(raw[0]);
    s.carry[0] = static_cast<float>(p);
    s.carry[1] = static_cast<float>(v);
    return {reward, terminated};
  }

  void observe(const Slot& s, float* obs) const override {
    obs[0] = static_cast<float>(s.carry[0]);
    obs[1] = static_cast<float>(s.carry[1]);
  }

 private:
  static constexpr double kMinPosition = -1.2, kMaxPosition = 0.6, kMaxSpeed = 0.07, kGoalPosition = 0.45;
  double power_, goal_velocity_, noise_;
};

}  // namespace

ParamSet mountain_car_params() {
  return ParamSet("MountainCarContinuous-v0", {
      {"goal_velocity", 0.0, -0.07, 0.07, "minimum velocity at the goal for termination"},
      {"power", 0.0015, 0.0, 1.0, "force multiplier"},
      {"reset_noise_scale", 1.0, 0.0, 1.0, "multiplier on the initial position spread U[-0.6,-0.4]; 0 starts at -0.5"},
      {"max_episode_steps", 999, 1, 1e9, "time limit in env steps (sets truncated)", ParamKind::kInteger},
  });
}

std::shared_ptr<const Task> make_mountain_car(const ParamSet& p) { return std::make_shared<MountainCar>(p); }

}  // namespace curio
