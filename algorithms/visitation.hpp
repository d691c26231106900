#pragma once
// State visitation of the behaviour policy: a 2-D histogram of two observation dimensions (or of
// the task's plane computed from the observation: TaskInfo::VisitPlane::derive) of every
// behaviour state added to the replay buffer (the paper's missing figure; docs/method.md §5), with the
// summary numbers logged under explore/:
//   coverage         fraction of the bins x bins cells visited at least once
//   entropy          -sum p log p of the normalised histogram (nats; log(bins^2) when uniform)
//   max_position     the largest x seen (MountainCar's position)
//   first_goal_step  the env step of the first training episode that reached the goal, for
//                    tasks whose termination is the goal, and of the first training step with a
//                    positive reward for the sparse-reward tasks (NaN before it, and for other tasks)
// Cells: x and y each cut into `bins` equal intervals of [lo, hi]; a state outside the ranges is
// counted in `outside` only. counts[ix * bins + iy], so counts read as a (bins_x, bins_y) array.
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "engine/task.hpp"

namespace curio {

struct VisitationConfig {
  bool enabled = false;
  int x = 0, y = 1;  // observation indices (-1 with derive)
  double x_lo = 0, x_hi = 1, y_lo = 0, y_hi = 1;
  void (*derive)(const float* obs, double* xy) = nullptr;  // the task's computed plane, or null
  const char* x_name = "";  // the computed plane's axis names
  const char* y_name = "";
  int bins = 50;
  bool termination_is_goal = false;
  bool positive_reward_is_goal = false;
};

// what a run asks for (the visitation.* keys), resolved against the task by resolve_visitation
struct VisitationRequest {
  std::string mode = "auto";  // auto: on where the task or x/y + range name a plane; on; off
  int x = -1, y = -1;         // observation indices; -1: the task's plane
  std::vector<double> range{};  // {x_lo, x_hi, y_lo, y_hi}; empty: the task's plane
  int bins = 50;
};
// throws curio::Error naming the key when the request cannot be met (mode on without a plane,
// an index beyond the observation, indices without a range)
VisitationConfig resolve_visitation(const VisitationRequest& r, const TaskInfo& task);

// the histogram's state (cumulative since step 0; saved in checkpoints)
struct VisitationState {
  std::vector<std::int64_t> counts;  // (bins x bins)
  std::int64_t outside = 0;
  double max_x = 0;                  // -inf before the first state
  std::int64_t first_goal_step = -1;
};

class Visitation {
 public:
  Visitation() = default;
  explicit Visitation(const VisitationConfig& c);
  bool enabled() const { return c_.enabled; }
  const VisitationConfig& config() const { return c_; }

  // n behaviour states (n x obs_dim, row-major); allocates nothing
  void add(std::span<const float> obs, int n, int obs_dim);
  // a training env terminated at env step `step` (the first such step is the first goal)
  void terminated(std::int64_t step);
  // a training env was given a positive reward at env step `step` (the first goal on sparse tasks)
  void rewarded(std::int64_t step);

  double coverage() const;
  double entropy() const;
  double max_x() const;  // NaN before the first state
  double first_goal_step() const;  // NaN when none

  const VisitationState& state() const { return s_; }
  // restores a saved state; throws curio::Error when its sizes or values do not fit
  void set_state(const VisitationState& s);

 private:
  VisitationConfig c_;
  VisitationState s_;
};

}  // namespace curio
