#include "algorithms/visitation.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "engine/error.hpp"

namespace curio {

VisitationConfig resolve_visitation(const VisitationRequest& r, const TaskInfo& task) {
  VisitationConfig c;
  c.bins = r.bins;
  c.termination_is_goal = task.termination_is_goal;
  c.positive_reward_is_goal = task.positive_reward_is_goal;
  if (r.mode == "off") return c;
  const TaskInfo::VisitPlane& p = task.visit_plane;
  const bool own_plane = r.x >= 0 || r.y >= 0;
  if (!own_plane && p.derive) {  // the task's computed plane (with its ranges, or the request's)
    c.x = c.y = -1;
    c.derive = p.derive;
    c.x_name = p.x_name;
    c.y_name = p.y_name;
    if (!r.range.empty() && r.range.size() != 4) throw Error("visitation.range needs four numbers x_lo, x_hi, y_lo, y_hi");
    const bool own_range = !r.range.empty();
    c.x_lo = own_range ? r.range[0] : p.x_lo, c.x_hi = own_range ? r.range[1] : p.x_hi;
    c.y_lo = own_range ? r.range[2] : p.y_lo, c.y_hi = own_range ? r.range[3] : p.y_hi;
    c.enabled = true;
    return c;
  }
  c.x = r.x >= 0 ? r.x : p.x;
  c.y = r.y >= 0 ? r.y : p.y;
  if (c.x < 0 || c.y < 0) {
    if (r.mode == "on")
      throw Error("visitation.mode = on: " + task.id + " has no default plane; set visitation.x, visitation.y and visitation.range");
    return c;
  }
  if (c.x >= task.obs_dim || c.y >= task.obs_dim)
    throw Error("visitation.x / visitation.y = " + std::to_string(c.x) + " / " + std::to_string(c.y) + ": " + task.id +
                " has " + std::to_string(task.obs_dim) + " observation dimensions");
  if (!r.range.empty()) {
    if (r.range.size() != 4) throw Error("visitation.range needs four numbers x_lo, x_hi, y_lo, y_hi");
    c.x_lo = r.range[0], c.x_hi = r.range[1], c.y_lo = r.range[2], c.y_hi = r.range[3];
  } else if (own_plane && (c.x != p.x || c.y != p.y)) {
    throw Error("visitation.x / visitation.y choose a plane " + task.id + " has no ranges for; set visitation.range");
  } else {
    c.x_lo = p.x_lo, c.x_hi = p.x_hi, c.y_lo = p.y_lo, c.y_hi = p.y_hi;
  }
  c.enabled = true;
  return c;
}

Visitation::Visitation(const VisitationConfig& c) : c_(c) {
  if (!c_.enabled) return;
  if (c_.bins < 1) throw Error("visitation: bins must be >= 1");
  if (!(c_.x_hi > c_.x_lo) || !(c_.y_hi > c_.y_lo))
    throw Error("visitation: each range needs lo < hi (x [" + std::to_string(c_.x_lo) + ", " + std::to_string(c_.x_hi) +
                "], y [" + std::to_string(c_.y_lo) + ", " + std::to_string(c_.y_hi) + "])");
  s_.counts.assign(static_cast<size_t>(c_.bins) * c_.bins, 0);
  s_.max_x = -std::numeric_limits<double>::infinity();
}

void Visitation::add(std::span<const float> obs, int n, int obs_dim) {
  if (!c_.enabled) return;
  const double sx = c_.bins / (c_.x_hi - c_.x_lo), sy = c_.bins / (c_.y_hi - c_.y_lo);
  for (int i = 0; i < n; ++i) {
    const float* row = obs.data() + static_cast<size_t>(i) * obs_dim;
    double xy[2];
    if (c_.derive) {
      c_.derive(row, xy);
    } else {
      xy[0] = row[c_.x];
      xy[1] = row[c_.y];
    }
    const double x = xy[0], y = xy[1];
    if (x > s_.max_x) s_.max_x = x;
    // a value on the upper bound belongs to the last cell
    const double fx = (x - c_.x_lo) * sx, fy = (y - c_.y_lo) * sy;
    if (!(fx >= 0 && fx <= c_.bins && fy >= 0 && fy <= c_.bins)) {
      ++s_.outside;
      continue;
    }
    const int ix = std::min(static_cast<int>(fx), c_.bins - 1), iy = std::min(static_cast<int>(fy), c_.bins - 1);
    ++s_.counts[static_cast<size_t>(ix) * c_.bins + iy];
  }
}

void Visitation::terminated(std::int64_t step) {
  if (c_.enabled && c_.termination_is_goal && s_.first_goal_step < 0) s_.first_goal_step = step;
}

void Visitation::rewarded(std::int64_t step) {
  if (c_.enabled && c_.positive_reward_is_goal && s_.first_goal_step < 0) s_.first_goal_step = step;
}

double Visitation::coverage() const {
  if (!c_.enabled) return std::numeric_limits<double>::quiet_NaN();
  std::int64_t visited = 0;
  for (auto v : s_.counts) visited += v > 0;
  return static_cast<double>(visited) / static_cast<double>(s_.counts.size());
}

double Visitation::entropy() const {
  if (!c_.enabled) return std::numeric_limits<double>::quiet_NaN();
  double total = 0;
  for (auto v : s_.counts) total += static_cast<double>(v);
  if (total <= 0) return 0;
  double h = 0;
  for (auto v : s_.counts)
    if (v > 0) {
      const double p = static_cast<double>(v) / total;
      h -= p * std::log(p);
    }
  return h;
}

double Visitation::max_x() const {
  return std::isfinite(s_.max_x) ? s_.max_x : std::numeric_limits<double>::quiet_NaN();
}

double Visitation::first_goal_step() const {
  return s_.first_goal_step < 0 ? std::numeric_limits<double>::quiet_NaN() : static_cast<double>(s_.first_goal_step);
}

void Visitation::set_state(const VisitationState& s) {
  if (!c_.enabled) return;
  if (s.counts.size() != s_.counts.size())
    throw Error("visitation state has " + std::to_string(s.counts.size()) + " cells, expected " +
                std::to_string(s_.counts.size()));
  for (auto v : s.counts)
    if (v < 0) throw Error("visitation state has a negative count");
  if (s.outside < 0 || s.first_goal_step < -1 || std::isnan(s.max_x)) throw Error("visitation state is out of range");
  s_ = s;
}

}  // namespace curio
