// Pendulum-v1 (Gymnasium classic_control/pendulum.py), a native batched task without MuJoCo;
// facts in docs/tasks.md §13.
// State (theta, thetadot) is kept in the slot's carry; theta = 0 is upright.
//   cost   = normalize(theta)^2 + 0.1 thetadot^2 + 0.001 u^2   (pre-step state, clipped u)
//   thetadot' = clip(thetadot + (3g/(2l) sin(theta) + 3/(m l^2) u) dt, -8, 8)
//   theta'    = theta + thetadot' dt      (the clipped velocity is integrated, as in Gymnasium)
// Observation (cos theta, sin theta, thetadot); no termination; time limit 200.
#include <algorithm>
#include <cmath>
#include <numbers>

#include "envs/registry.hpp"

namespace curio {
namespace {

constexpr double kPi = std::numbers::pi;

double angle_normalize(double x) {
  // ((x + pi) mod 2pi) - pi with Python's floor-mod semantics
  const double y = x + kPi;
  return y - 2 * kPi * std::floor(y / (2 * kPi)) - kPi;
}

class Pendulum final : public Task {
 public:
  explicit Pendulum(const ParamSet& p) {
    params_ = p;
    g_ = p.get("g");
    noise_ = p.get("reset_noise_scale");
    theta_high_ = p.get("init_theta_high");
    thetadot_high_ = p.get("init_thetadot_high");
    info_.id = "Pendulum-v1";
    info_.obs_dim = 3;
    info_.act_dim = 1;
    info_.max_episode_steps = static_cast<int>(p.get("max_episode_steps"));
    info_.act_low = {-kMaxTorque};
    info_.act_high = {kMaxTorque};
    info_.dt = kDt;
  }

  void reset(Slot& s) const override {
    s.carry.fill(0.0);
    // theta ~ U[-pi, pi], thetadot ~ U[-1, 1] (bounds scaled by reset_noise_scale; 0 = upright at rest)
    if (noise_ != 0.0) {
      s.carry[0] = s.rng.uniform(-theta_high_ * noise_, theta_high_ * noise_);
      s.carry[1] = s.rng.uniform(-thetadot_high_ * noise_, thetadot_high_ * noise_);
    }
  }

  StepOutcome step(Slot& s, const float* raw) const override {
    const double th = s.carry[0];
    const double thdot = s.carry[1];
    const double u = s.act_clamped[0];
    const double cost = angle_normalize(th) * angle_normalize(th) + 0.1 * thdot * thdot + 0.001 * u * u;
    double new_thdot = thdot + (3.0 * g_ / (2.0 * kL) * std::sin(th) + 3.0 / (kM * kL * kL) * u) * kDt;
    new_thdot = std::clamp(new_thdot, -kMaxSpeed, kMaxSpeed);
    s.carry[0] = th + new_thdot * kDt;
    s.carry[1] = new_thdot;
    return {-cost, false};
  }

  void observe(const Slot& s, float* obs) const override {
    obs[0] = static_cast<float>(std::cos(s.carry[0]));
    obs[1] = static_cast<float>(std::sin(s.carry[0]));
    obs[2] = static_cast<float>(s.carry[1]);
  }

 private:
  static constexpr double kDt = 0.05, kM = 1.0, kL = 1.0, kMaxSpeed = 8.0;
  static constexpr float kMaxTorque = 2.0f;
  double g_, noise_, theta_high_, thetadot_high_;
};

}  // namespace

ParamSet pendulum_params() {
  return ParamSet("Pendulum-v1", {
      {"g", 10.0, 0.0, 100.0, "gravity (Gymnasium's constructor argument g)"},
      {"init_theta_high", kPi, 0.0, kPi, "initial angle drawn from U[-x, x] (Gymnasium reset option x_init)"},
      {"init_thetadot_high", 1.0, 0.0, 8.0, "initial angular velocity drawn from U[-y, y] (option y_init)"},
      {"reset_noise_scale", 1.0, 0.0, 1.0, "multiplier on both initial ranges; 0 starts upright at rest"},
      {"max_episode_steps", 200, 1, 1e9, "time limit in env steps (sets truncated)", ParamKind::kInteger},
  });
}

std::shared_ptr<const Task> make_pendulum(const ParamSet& p) { return std::make_shared<Pendulum>(p); }

}  // namespace curio
