#include "envs/dmc.hpp"

#include <cmath>
#include <numbers>

#include "engine/error.hpp"

namespace curio::dmc {

double tolerance(double x, double lo, double hi, double margin, Sigmoid sigmoid, double value_at_margin) {
  if (lo <= x && x <= hi) return 1.0;
  if (margin <= 0) return 0.0;
  const double d = (x < lo ? lo - x : x - hi) / margin;
  switch (sigmoid) {
    case Sigmoid::kGaussian: {
      const double scale = std::sqrt(-2.0 * std::log(value_at_margin));
      return std::exp(-0.5 * (d * scale) * (d * scale));
    }
    case Sigmoid::kQuadratic: {
      const double scaled = d * std::sqrt(1.0 - value_at_margin);
      return std::abs(scaled) < 1.0 ? 1.0 - scaled * scaled : 0.0;
    }
  }
  return 0.0;
}

double wrap_angle(double x) {
  constexpr double kPi = std::numbers::pi;
  const double y = std::fmod(x + kPi, 2 * kPi);
  return (y < 0 ? y + 2 * kPi : y) - kPi;
}

ParamSet params(std::string id, std::vector<ParamDef> own) {
  own.push_back({"action_repeat", 1, 1, 1000,
                 "dm_control steps per agent step, one action held, the rewards summed (dm_control: 1; "
                 "many published DMC results use 2)",
                 ParamKind::kInteger});
  own.push_back({"reset_noise_scale", 1, 0, 1,
                 "1: dm_control's start distribution; 0: no draws, each drawn quantity at the centre of its "
                 "distribution (docs/tasks.md §14)",
                 ParamKind::kFlag});
  own.push_back({"max_episode_steps", 1000, 1, 1e9,
                 "time limit in dm_control steps (1000 = the suite's); the agent sees max_episode_steps / "
                 "action_repeat steps",
                 ParamKind::kInteger});
  return ParamSet(std::move(id), std::move(own));
}

namespace {
int agent_steps(const std::string& id, const ParamSet& p) {
  const auto limit = static_cast<long long>(p.get("max_episode_steps"));
  const auto repeat = static_cast<long long>(p.get("action_repeat"));
  if (limit % repeat != 0)
    throw Error(id + ": max_episode_steps = " + std::to_string(limit) + " is not a multiple of action_repeat = " +
                std::to_string(repeat));
  return static_cast<int>(limit / repeat);
}
}  // namespace

DmcTask::DmcTask(const std::string& id, std::string_view xml, int obs_dim, int n_sub_steps, const ParamSet& p)
    : MjTask(id, xml, obs_dim, n_sub_steps * static_cast<int>(p.get("action_repeat")), agent_steps(id, p),
             /*rne_post_constraint=*/false) {
  params_ = p;
  action_repeat_ = static_cast<int>(p.get("action_repeat"));
  refresh_kinematics_ = true;
}

void DmcTask::initialize_episode(mjData* d, Rng& rng) const {
  if (params_.flag("reset_noise_scale"))
    draw_start(d, rng);
  else
    fixed_start(d);
}

}  // namespace curio::dmc
