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
//
// Asynchronous form (EnvPool's headline mode; options.batch_size < n_env): send(actions, env_ids)
// hands envs to the pool and returns at once; n_threads - 1 worker threads step them, and so
// does the caller inside recv(), until the first batch_size envs have finished; recv() returns
// them (rows in finishing order, Batch::env_id naming each),
// with the same same-step auto-reset and true final observation as step(). async_reset() resets
// every env and makes all of them ready for the first recv(). Each env's own trajectory is still
// a function of its seed and its actions, but which envs a recv() returns depends on timing: a
// training run on it is not reproducible across runs or thread counts. Nothing allocates after
// construction. step() and save_slot()/load_slot() need no env in flight.
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <span>
#include <thread>
#include <vector>

#include "engine/batch.hpp"
#include "engine/parallel.hpp"
#include "engine/task.hpp"

namespace curio {

struct EnvPoolOptions {
  int n_env = 1;
  // threads that step envs, the caller's included: the TBB arena's size (synchronous); n_threads - 1
  // worker threads plus the caller while it waits in recv() (asynchronous)
  int n_threads = 1;
  std::uint64_t seed = 0;
  int batch_size = 0;       // 0 or n_env: synchronous; 1 .. n_env - 1: asynchronous (recv returns this many)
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
  ~EnvPool();

  // reset every env (new episodes from each slot's stream) and fill batch().obs
  const Batch& reset();
  // step every env with actions (n_env x act_dim, row-major); returns the filled batch
  const Batch& step(std::span<const float> actions);

  // ---- asynchronous form (options.batch_size < n_env) ----
  bool asynchronous() const { return batch_size_ < n_env(); }
  int batch_size() const { return batch_size_; }
  // reset every env (no env may be in flight); all become ready for recv()
  void async_reset();
  // step the envs env_ids (k of them, each ready: returned by a recv() and not sent since) with
  // actions (k x act_dim, row-major); returns without waiting
  void send(std::span<const float> actions, std::span<const std::int32_t> env_ids);
  // step pending envs on this thread until batch_size envs are ready (waiting only while every
  // pending env is being stepped by a worker) and return them (batch_size rows; Batch::env_id).
  // One thread calls send() and recv() (a single consumer: recv's wake-up is for one waiter)
  const Batch& recv();
  // seconds from send() to the end of the step, per row of the last recv() (0 for rows that
  // came from async_reset)
  std::span<const double> recv_latency() const { return latency_out_; }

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
  // f(i) for every slot i: inline on one thread, else through the step partitioner (env_pool.cpp)
  template <class F>
  void for_each_slot(F&& f);
  void worker(int w);
  int pop_pending(int w);  // under mutex_, pending_size_ > 0
  bool publish_ready(int env);  // under mutex_
  void step_pending(int env);   // outside mutex_
  void require_sync(const char* what) const;

  std::shared_ptr<const Task> task_;
  std::vector<Slot> slots_;
  Batch batch_;
  Arena arena_;
  std::vector<std::uint8_t> slot_unstable_;  // (n_env) scratch, summed after each step
  std::int64_t unstable_count_ = 0;

  // the asynchronous form: batch_ holds each env's latest step (row = env); the stepping threads
  // (workers, and the caller in recv()) take env ids from their `pending_` rings (or steal), step
  // them and put them in the `ready_` ring (all guarded by mutex_); recv() copies batch_size ready
  // rows into out_
  using Clock = std::chrono::steady_clock;
  enum class EnvState : std::uint8_t { kIdle, kPending, kReady };
  int batch_size_;
  Batch out_;
  std::vector<float> actions_;        // (n_env x act_dim) the action each env was sent
  std::vector<EnvState> state_;       // (n_env), guarded by mutex_
  std::vector<std::int32_t> pending_;  // one ring of capacity n_env per stepping thread (its home envs)
  std::vector<int> pending_head_, pending_count_;  // per stepping thread
  std::vector<std::int32_t> ready_;    // ring of capacity n_env
  int pending_size_ = 0, ready_head_ = 0, ready_size_ = 0;  // pending_size_: all workers' rings
  std::vector<Clock::time_point> sent_at_;  // (n_env)
  std::vector<double> latency_;             // (n_env) of each env's last step
  std::vector<double> latency_out_;         // (batch_size) of the last recv()
  mutable std::mutex mutex_;
  std::condition_variable work_cv_, ready_cv_;
  bool stop_ = false;
  bool recv_waiting_ = false;  // recv() sleeps on ready_cv_ until batch_size envs are ready
  // the synchronous step's TBB affinity partitioner: it remembers which thread stepped which
  // slots (step(); defined in env_pool.cpp, so that TBB's headers stay there)
  struct StepPartitioner;
  std::unique_ptr<StepPartitioner> partitioner_;
  std::vector<std::thread> workers_;  // last: started once everything above exists
};

}  // namespace curio
