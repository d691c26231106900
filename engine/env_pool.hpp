#pragma once
// EnvPool: n_env instances of one task stepped in parallel with oneTBB.
//
// - one shared read-only task (and mjModel); one Slot (mjData + RNG stream + counters) per env;
// - step(actions) is synchronous and fills the preallocated Batch in place; an env that finishes
//   is reset in the same step: its obs row is the first observation of the new episode and its
//   pre-reset observation, return and length are in final_obs / episode_return / episode_length,
//   so no dummy step and no bogus transition exists;
// - time limits set truncated, never terminated; an unsound step (MuJoCo warning, non-finite
//   state) is marked truncated + unstable, the env resets and unstable_count() counts it;
// - env i's reset stream is keyed by (seed, kEnvReset, i): the same seed gives bit-identical
//   batches whatever the thread count, since each slot is only ever touched by one task;
// - step() allocates nothing.
#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "engine/batch.hpp"
#include "engine/parallel.hpp"
#include "engine/task.hpp"

namespace curio {

struct EnvPoolOptions {
  int n_env = 1;
  int n_threads = 1;        // size of the TBB arena
  std::uint64_t seed = 0;
};

// everything that determines a slot's future (for checkpoints and state-completeness tests)
struct SlotRecord {
  std::vector<double> mj_state;            // mj_state_save() layout; empty for native tasks
  std::array<double, kCarryDim> carry{};
  RngState rng;
  std::int32_t episode_step = 0;
  double episode_return = 0;
  std::int64_t episode_id = 0;
  bool operator==(const SlotRecord&) const = default;
};

class EnvPool {
 public:
  EnvPool(std::shared_ptr<const Task> task, const EnvPoolOptions& options);
  EnvPool(const EnvPool&) = delete;
  EnvPool& operator=(const EnvPool&) = delete;

  // reset every env (new episodes from each slot's stream) and fill batch().obs
  const Batch& reset();
  // step every env with actions (n_env x act_dim, row-major); returns the filled batch
  const Batch& step(std::span<const float> actions);

  const Batch& batch() const { return batch_; }
  const Task& task() const { return *task_; }
  const TaskInfo& info() const { return task_->info(); }
  int n_env() const { return static_cast<int>(slots_.size()); }
  // the episode env `env`'s current observation belongs to (per slot: 0, 1, ...; -1 before reset())
  std::int64_t episode_id(int env) const { return slots_[static_cast<size_t>(env)].episode_id; }
  int threads() const { return arena_.threads(); }  // min(n_threads, n_env)
  // steps that were unsound (warnings or non-finite state), since construction
  std::int64_t unstable_count() const { return unstable_count_; }
  void set_unstable_count(std::int64_t n) { unstable_count_ = n; }  // restore (checkpoints)

  // save / restore one slot's complete state. Restoring rewrites that env's obs row from the
  // restored state; tasks that observe arrays MuJoCo computes inside the last substep (RK4 xpos,
  // cinert, ...) then see the exact kinematics rather than the lagged ones (differences ~1e-7..1e-4),
  // so a checkpoint stores the batch's observations as well. Every later step is identical.
  SlotRecord save_slot(int env) const;
  void load_slot(int env, const SlotRecord& record);

 private:
  void step_slot(int env, const float* action);
  void reset_slot(int env);

  std::shared_ptr<const Task> task_;
  std::vector<Slot> slots_;
  Batch batch_;
  Arena arena_;
  std::vector<std::uint8_t> slot_unstable_;  // (n_env) scratch, summed after each step
  std::int64_t unstable_count_ = 0;
};

}  // namespace curio
