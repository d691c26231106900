#include "engine/env_pool.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/partitioner.h>

#include <algorithm>
#include <cmath>
#include <string>

#include "engine/error.hpp"

namespace curio {

struct EnvPool::StepPartitioner {
  tbb::affinity_partitioner affinity;
};

// One thread: a plain loop, no dispatch overhead (it dominates very cheap tasks). Otherwise
// TBB's affinity partitioner: each call replays the last call's assignment of slot ranges to
// threads (a slot's mjData stays in one core's cache, as a static partition keeps it) and
// rebalances where a thread fell behind, whose envs had costlier contacts or resets. The static
// partition made every step wait for the slowest block: at 2 threads, 32 envs, ratio_parallel
// Ant-v5 0.81-0.83 against 0.95-0.96, Humanoid-v5 0.77-0.95 against 0.96-1.00, Walker2d-v4
// 0.82-0.96 against 0.96-0.98 (docs/BENCHMARKS.md). Plain work stealing without the replay moved
// slots between cores at random and cost ~8 % on Ant. Each slot is still visited by exactly one
// task per call: results do not depend on it. The constructor builds the slots and reset() resets
// them through it too, so the first steps replay the threads that first touched each mjData.
template <class F>
void EnvPool::for_each_slot(F&& f) {
  if (arena_.threads() == 1) {
    for (int i = 0; i < n_env(); ++i) f(i);
    return;
  }
  arena_.get().execute([&] {
    tbb::parallel_for(
        tbb::blocked_range<int>(0, n_env()),
        [&](const tbb::blocked_range<int>& r) {
          for (int i = r.begin(); i != r.end(); ++i) f(i);
        },
        partitioner_->affinity);
  });
}

EnvPool::EnvPool(std::shared_ptr<const Task> task, const EnvPoolOptions& options)
    // never more threads than envs: a single env runs inline, with no TBB worker spinning beside
    // the learner's threads (Pendulum, or a single MuJoCo env)
    : task_(std::move(task)),
      arena_(std::max(1, std::min(options.n_threads, options.n_env))),
      batch_size_(options.batch_size == 0 ? options.n_env : options.batch_size),
      partitioner_(std::make_unique<StepPartitioner>()) {
  if (!task_) throw Error("EnvPool: no task given");
  if (options.n_env < 1) throw Error("EnvPool: n_env = " + std::to_string(options.n_env) + " must be >= 1");
  if (options.n_threads < 1)
    throw Error("EnvPool: n_threads = " + std::to_string(options.n_threads) + " must be >= 1");
  const TaskInfo& ti = task_->info();
  slots_.resize(static_cast<size_t>(options.n_env));
  // the slots are built on the pool's threads: building a MuJoCo env is mj_makeData's 3.2 MB
  // zero-fill and its page faults (~3.5 ms each here), which for 16384 envs took a minute on one
  // thread. A slot's contents depend only on its index (a test compares 1, 2 and 7 threads)
  const auto build = [&](int i) {
    Slot& s = slots_[static_cast<size_t>(i)];
    task_->init_slot(s);
    s.act_clamped.assign(static_cast<size_t>(ti.act_dim), 0.0);
    s.rng = Rng(options.seed, StreamPurpose::kEnvReset, static_cast<std::uint64_t>(i));
    s.episode_id = -1;
  };
  for_each_slot(build);
  batch_.resize(options.n_env, ti.obs_dim);
  slot_unstable_.assign(slots_.size(), 0);
  if (batch_size_ < 1 || batch_size_ > options.n_env)
    throw Error("EnvPool: batch_size = " + std::to_string(options.batch_size) + " must be in [1, n_env = " +
                std::to_string(options.n_env) + "] (0 = n_env, synchronous)");
  if (asynchronous()) {
    const auto n = static_cast<size_t>(options.n_env);
    out_.resize(batch_size_, ti.obs_dim);
    actions_.assign(n * ti.act_dim, 0.f);
    state_.assign(n, EnvState::kIdle);
    const auto stepping = static_cast<size_t>(arena_.threads());  // the workers and the caller
    pending_.assign(stepping * n, 0);
    pending_head_.assign(stepping, 0);
    pending_count_.assign(stepping, 0);
    ready_.assign(n, 0);
    sent_at_.assign(n, Clock::time_point{});
    latency_.assign(n, 0.0);
    latency_out_.assign(static_cast<size_t>(batch_size_), 0.0);
    // threads() - 1 workers; the caller steps envs too while it waits in recv() (one thread: no
    // worker, recv() steps every env itself)
    for (int t = 0; t + 1 < arena_.threads(); ++t) workers_.emplace_back([this, t] { worker(t); });
  }
}

EnvPool::~EnvPool() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  work_cv_.notify_all();
  for (auto& w : workers_) w.join();
}

void EnvPool::require_sync(const char* what) const {
  if (!asynchronous()) return;
  // no env in flight (the workers touch only pending envs' slots)
  std::lock_guard<std::mutex> lock(mutex_);
  for (EnvState e : state_)
    if (e == EnvState::kPending)
      throw Error(std::string("EnvPool::") + what + ": an env is still being stepped asynchronously; recv() it first");
}

// the pending ring of stepping thread w (a worker, or threads() - 1: the caller in recv()): env ids
// [w * n_env, (w + 1) * n_env) of pending_
int EnvPool::pop_pending(int w) {
  const int n_rings = static_cast<int>(pending_count_.size());
  int from = w;
  if (pending_count_[static_cast<size_t>(w)] == 0) {
    // steal from the longest other ring
    for (int v = 0; v < n_rings; ++v)
      if (pending_count_[static_cast<size_t>(v)] > pending_count_[static_cast<size_t>(from)]) from = v;
  }
  const auto f = static_cast<size_t>(from);
  const int env = pending_[f * static_cast<size_t>(n_env()) + static_cast<size_t>(pending_head_[f])];
  pending_head_[f] = (pending_head_[f] + 1) % n_env();
  --pending_count_[f];
  --pending_size_;
  return env;
}

// under mutex_: env has been stepped; it joins the ready ring. Returns whether recv() sleeps
// waiting for the batch this env completes (the caller then notifies ready_cv_)
bool EnvPool::publish_ready(int env) {
  ready_[static_cast<size_t>((ready_head_ + ready_size_) % n_env())] = env;
  ++ready_size_;
  state_[static_cast<size_t>(env)] = EnvState::kReady;
  // wake recv() only when its batch is complete: a wake-up per finished env costs a context
  // switch each on a machine whose cores the workers occupy (measured: the async pool at 0.86 of
  // the synchronous one on Walker2d-v4 at 2 threads with a notify per env)
  const bool wake = recv_waiting_ && ready_size_ >= batch_size_;
  if (wake) recv_waiting_ = false;
  return wake;
}

// outside mutex_: the env is pending and popped, so its slot and batch_ row are this thread's alone
void EnvPool::step_pending(int env) {
  step_slot(env, actions_.data() + static_cast<size_t>(env) * task_->info().act_dim);
  latency_[static_cast<size_t>(env)] =
      std::chrono::duration<double>(Clock::now() - sent_at_[static_cast<size_t>(env)]).count();
}

void EnvPool::worker(int w) {
  int env = -1;  // the env this thread has just stepped (-1: none yet)
  for (;;) {
    bool wake = false;
    {
      // one lock per env: publish the env just stepped and take the next pending one
      std::unique_lock<std::mutex> lock(mutex_);
      if (env >= 0) wake = publish_ready(env);
      if (wake && pending_size_ == 0) {
        lock.unlock();
        ready_cv_.notify_one();
        wake = false;
        lock.lock();
      }
      work_cv_.wait(lock, [&] { return stop_ || pending_size_ > 0; });
      if (stop_) {
        lock.unlock();
        if (wake) ready_cv_.notify_one();
        return;
      }
      env = pop_pending(w);
    }
    if (wake) ready_cv_.notify_one();
    step_pending(env);
  }
}

void EnvPool::async_reset() {
  if (!asynchronous()) throw Error("EnvPool::async_reset: this pool is synchronous (batch_size = n_env); use reset()");
  require_sync("async_reset");
  reset();
  std::lock_guard<std::mutex> lock(mutex_);
  ready_head_ = 0;
  ready_size_ = n_env();
  for (int i = 0; i < n_env(); ++i) {
    ready_[static_cast<size_t>(i)] = i;
    state_[static_cast<size_t>(i)] = EnvState::kReady;
    latency_[static_cast<size_t>(i)] = 0.0;
  }
}

void EnvPool::send(std::span<const float> actions, std::span<const std::int32_t> env_ids) {
  if (!asynchronous()) throw Error("EnvPool::send: this pool is synchronous (batch_size = n_env); use step()");
  const int act_dim = task_->info().act_dim;
  if (actions.size() != env_ids.size() * static_cast<size_t>(act_dim))
    throw Error("EnvPool::send: got " + std::to_string(actions.size()) + " action values for " +
                std::to_string(env_ids.size()) + " envs of act_dim " + std::to_string(act_dim));
  const auto now = Clock::now();
  {
    std::lock_guard<std::mutex> lock(mutex_);
    // check every id first (range, idle, no repeats), so a refused send changes nothing
    for (size_t k = 0; k < env_ids.size(); ++k) {
      const int env = env_ids[k];
      std::string problem;
      if (env < 0 || env >= n_env())
        problem = "env id " + std::to_string(env) + " out of range [0, " + std::to_string(n_env()) + ")";
      else if (state_[static_cast<size_t>(env)] != EnvState::kIdle)
        problem = "env " + std::to_string(env) + " is not idle (send only envs a recv() returned, once each)";
      if (!problem.empty()) {
        for (size_t u = 0; u < k; ++u) state_[static_cast<size_t>(env_ids[u])] = EnvState::kIdle;
        throw Error("EnvPool::send: " + problem);
      }
      state_[static_cast<size_t>(env)] = EnvState::kPending;
    }
    for (size_t k = 0; k < env_ids.size(); ++k) {
      const int env = env_ids[k];
      std::copy_n(actions.data() + k * act_dim, act_dim, actions_.data() + static_cast<size_t>(env) * act_dim);
      sent_at_[static_cast<size_t>(env)] = now;
      // each env has a home stepping thread (a worker, or the caller in recv()), so that its mjData
      // stays in one core's cache; an idle one steals (pop_pending). Homes are contiguous blocks
      // of ids (env * stepping threads / n_env), so that
      // neighbouring envs' rows of the batch arrays (reward, flags, episode ids, latencies: many
      // envs per cache line) are written by one core, where env mod workers had the two cores
      // write into the same lines at every step.
      // Measured on Walker2d-v4 at 2 threads, 32 envs, batch 16: docs/BENCHMARKS.md, "The
      // asynchronous env pool"
      const auto h = static_cast<size_t>(static_cast<std::int64_t>(env) * static_cast<std::int64_t>(pending_count_.size()) / n_env());
      pending_[h * static_cast<size_t>(n_env()) + static_cast<size_t>((pending_head_[h] + pending_count_[h]) % n_env())] = env;
      ++pending_count_[h];
      ++pending_size_;
    }
  }
  if (env_ids.size() == 1)
    work_cv_.notify_one();
  else
    work_cv_.notify_all();
}

const Batch& EnvPool::recv() {
  if (!asynchronous()) throw Error("EnvPool::recv: this pool is synchronous (batch_size = n_env); use step()");
  std::unique_lock<std::mutex> lock(mutex_);
  int in_flight = ready_size_;
  for (EnvState e : state_) in_flight += e == EnvState::kPending;
  if (in_flight < batch_size_)
    throw Error("EnvPool::recv: only " + std::to_string(in_flight) + " envs are sent or ready, fewer than batch_size " +
                std::to_string(batch_size_) + ": it would wait for ever");
  // the calling thread is the pool's last stepping thread (ring threads() - 1) while it waits:
  // it steps pending envs itself until batch_size are ready, and sleeps only when every pending
  // env is already being stepped. n_threads counts it, as the synchronous pool's TBB arena counts
  // the thread that calls step(): with a worker per core beside a sleeping caller, every recv()
  // had to preempt a worker to run the caller (two workers and the caller on two cores)
  while (ready_size_ < batch_size_) {
    if (pending_size_ > 0) {
      const int env = pop_pending(threads() - 1);
      lock.unlock();
      step_pending(env);
      lock.lock();
      publish_ready(env);  // the caller is recv's only consumer: no one to wake
    } else {
      recv_waiting_ = true;
      ready_cv_.wait(lock);
    }
  }
  recv_waiting_ = false;
  const int obs_dim = batch_.obs_dim;
  for (int r = 0; r < batch_size_; ++r) {
    const int env = ready_[static_cast<size_t>(ready_head_)];
    ready_head_ = (ready_head_ + 1) % n_env();
    --ready_size_;
    state_[static_cast<size_t>(env)] = EnvState::kIdle;
    const auto e = static_cast<size_t>(env), o = static_cast<size_t>(r);
    std::copy_n(batch_.obs.data() + e * obs_dim, obs_dim, out_.obs.data() + o * obs_dim);
    std::copy_n(batch_.final_obs.data() + e * obs_dim, obs_dim, out_.final_obs.data() + o * obs_dim);
    out_.reward[o] = batch_.reward[e];
    out_.terminated[o] = batch_.terminated[e];
    out_.truncated[o] = batch_.truncated[e];
    out_.unstable[o] = batch_.unstable[e];
    out_.episode_return[o] = batch_.episode_return[e];
    out_.episode_length[o] = batch_.episode_length[e];
    out_.episode_id[o] = batch_.episode_id[e];
    out_.env_id[o] = env;
    latency_out_[o] = latency_[e];
    unstable_count_ += slot_unstable_[e];
    slot_unstable_[e] = 0;
  }
  return out_;
}

void EnvPool::reset_slot(int env) {
  Slot& s = slots_[env];
  task_->reset(s);
  s.episode_step = 0;
  s.episode_return = 0;
  s.episode_id += 1;
}

const Batch& EnvPool::reset() {
  require_sync("reset");
  for_each_slot([&](int i) {
    reset_slot(i);
    task_->observe(slots_[i], batch_.obs.data() + static_cast<size_t>(i) * batch_.obs_dim);
    batch_.reward[i] = 0.f;
    batch_.terminated[i] = batch_.truncated[i] = batch_.unstable[i] = 0;
    batch_.episode_id[i] = slots_[i].episode_id;
  });
  return batch_;
}

void EnvPool::step_slot(int env, const float* action) {
  Slot& s = slots_[env];
  const TaskInfo& ti = task_->info();
  const int obs_dim = batch_.obs_dim;
  float* obs = batch_.obs.data() + static_cast<size_t>(env) * obs_dim;
  // clamp for the simulation; the task's control cost uses the raw action
  for (int j = 0; j < ti.act_dim; ++j) {
    const float a = action[j];
    // a NaN action is not clamped into range by std::clamp; treat it as 0 force
    s.act_clamped[j] = std::isnan(a) ? 0.0 : std::clamp<double>(a, ti.act_low[j], ti.act_high[j]);
  }
  const StepOutcome out = task_->step(s, action);
  s.episode_step += 1;
  batch_.episode_id[env] = s.episode_id;
  const bool sound = task_->sound(s) && std::isfinite(out.reward);
  if (!sound) {
    // never a training sample: truncated + unstable, the env starts over
    slot_unstable_[env] = 1;
    batch_.reward[env] = 0.f;
    batch_.terminated[env] = 0;
    batch_.truncated[env] = 1;
    batch_.unstable[env] = 1;
    task_->observe(s, batch_.final_obs.data() + static_cast<size_t>(env) * obs_dim);
    for (int j = 0; j < obs_dim; ++j) {
      float& v = batch_.final_obs[static_cast<size_t>(env) * obs_dim + j];
      if (!std::isfinite(v)) v = 0.f;
    }
    batch_.episode_return[env] = static_cast<float>(s.episode_return);
    batch_.episode_length[env] = s.episode_step;
    reset_slot(env);
    task_->observe(s, obs);
    return;
  }
  s.episode_return += out.reward;
  const bool terminated = out.terminated;
  const bool truncated = !terminated && s.episode_step >= ti.max_episode_steps;
  batch_.reward[env] = static_cast<float>(out.reward);
  batch_.terminated[env] = terminated;
  batch_.truncated[env] = truncated;
  batch_.unstable[env] = 0;
  if (terminated || truncated) {
    // keep the true final observation, then start the next episode in the same step
    task_->observe(s, batch_.final_obs.data() + static_cast<size_t>(env) * obs_dim);
    batch_.episode_return[env] = static_cast<float>(s.episode_return);
    batch_.episode_length[env] = s.episode_step;
    reset_slot(env);
  }
  task_->observe(s, obs);
}

const Batch& EnvPool::step(std::span<const float> actions) {
  const int act_dim = task_->info().act_dim;
  if (asynchronous()) throw Error("EnvPool::step: this pool is asynchronous (batch_size < n_env); use send() and recv()");
  if (actions.size() != static_cast<size_t>(n_env()) * act_dim)
    throw Error("EnvPool::step: got " + std::to_string(actions.size()) + " action values, expected n_env x act_dim = " +
                std::to_string(n_env()) + " x " + std::to_string(act_dim));
  for_each_slot([&](int i) { step_slot(i, actions.data() + static_cast<size_t>(i) * act_dim); });
  // count unsound steps outside the parallel region (no shared counter in the hot loop)
  for (auto& u : slot_unstable_) {
    unstable_count_ += u;
    u = 0;
  }
  return batch_;
}

SlotRecord EnvPool::save_slot(int env) const {
  require_sync("save_slot");
  const Slot& s = slots_.at(static_cast<size_t>(env));
  SlotRecord r;
  if (const mjModel* m = task_->model()) {
    r.mj_state.resize(static_cast<size_t>(mj_state_size(m)));
    mj_state_save(m, s.data.get(), r.mj_state);
  }
  r.carry = s.carry;
  r.rng = s.rng.state();
  r.episode_step = s.episode_step;
  r.episode_return = s.episode_return;
  r.episode_id = s.episode_id;
  return r;
}

void EnvPool::load_slot(int env, const SlotRecord& r) {
  require_sync("load_slot");
  Slot& s = slots_.at(static_cast<size_t>(env));
  if (const mjModel* m = task_->model()) {
    if (r.mj_state.size() != static_cast<size_t>(mj_state_size(m)))
      throw Error("EnvPool::load_slot: state record of env " + std::to_string(env) + " has " +
                  std::to_string(r.mj_state.size()) + " values, expected " + std::to_string(mj_state_size(m)));
    mjData* d = s.data.get();
    mj_state_load(m, d, r.mj_state);
    // recompute derived quantities for the observation; mj_forward overwrites qacc_warmstart,
    // so the record is written once more afterwards
    mj_forward(m, d);
    mj_rnePostConstraint(m, d);  // cfrc_ext for tasks that observe contact forces
    mj_state_load(m, d, r.mj_state);
    for (int i = 0; i < mjNWARNING; ++i) s.warnings_seen[i] = d->warning[i].number;
  }
  s.carry = r.carry;
  s.rng.set_state(r.rng);
  s.episode_step = r.episode_step;
  s.episode_return = r.episode_return;
  s.episode_id = r.episode_id;
  task_->observe(s, batch_.obs.data() + static_cast<size_t>(env) * batch_.obs_dim);
}

}  // namespace curio
