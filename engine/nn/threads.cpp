#include "engine/nn/threads.hpp"

#include <immintrin.h>
#include <omp.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <thread>
#include <vector>

// Two backends run the kernels' parallel units, with the same static assignment (unit u on thread
// u mod T, or one contiguous range per thread), so both give the same bits:
//  - "pool" (default): persistent workers that spin briefly on an atomic generation counter, then
//    sleep on a condition variable. Dispatch and completion cost one cache-line round trip. Measured
//    on the 2-core build VM: 0.3-0.5 us per dispatch against 3.1-3.6 us per OpenMP parallel region
//    (libgomp, spinning workers; 21-23 us with OMP_WAIT_POLICY=passive). A SAC update has ~10 such
//    regions, which at Pendulum's sizes (~110 us per update) decided whether a second core helps.
//  - "openmp": one `omp parallel` per call (CURIO_NN_BACKEND=openmp), kept for comparison.
namespace curio::nn {
namespace {

std::atomic<int> g_threads{1};

// More threads than the machine has hardware threads: every wait yields its core instead of
// spinning on it, and idle workers sleep at once. A spinning thread holds the core that the
// thread it waits for needs (measured on the 2-core VM: SAC on Pendulum with 3 threads took 65 s
// with spinning waits, against 1.1 s with 1 thread).
std::atomic<bool> g_oversubscribed{false};

inline void pause_or_yield() {
  if (g_oversubscribed.load(std::memory_order_relaxed))
    std::this_thread::yield();
  else
    _mm_pause();
}

// the completion counter of the part this worker is running (null on the calling thread and
// after release_caller)
thread_local std::atomic<int>* t_pending = nullptr;

// a worker tells the caller that its part is done while it goes on with work that touches no
// state of the dispatch (LanePlan's tail)
void release_caller() {
  if (t_pending) {
    t_pending->fetch_sub(1, std::memory_order_release);
    t_pending = nullptr;
  }
}

bool use_openmp() {
  static const bool v = [] {
    const char* b = std::getenv("CURIO_NN_BACKEND");
    return b && std::strcmp(b, "openmp") == 0;
  }();
  return v;
}

// spin this long for new work before sleeping (CURIO_NN_SPIN_US, default 1 ms): covers the gaps
// inside an update and between updates (a single MuJoCo env's step, ~0.2 ms for Ant); the trainer
// parks the workers explicitly before env steps that use every core (park_threads)
std::chrono::microseconds spin_time() {
  static const std::chrono::microseconds v = [] {
    const char* s = std::getenv("CURIO_NN_SPIN_US");
    return std::chrono::microseconds(s ? std::max(0, std::atoi(s)) : 1000);
  }();
  return v;
}

class Pool {
 public:
  explicit Pool(int n_threads) : n_threads_(n_threads) {
    for (int k = 1; k < n_threads; ++k) workers_.emplace_back([this, k] { work(k); });
  }
  ~Pool() {
    {
      std::lock_guard<std::mutex> lk(m_);
      stop_ = true;
      generation_.fetch_add(1);
    }
    cv_.notify_all();
    for (auto& w : workers_) w.join();
  }
  int threads() const { return n_threads_; }
  void park() { park_.store(true, std::memory_order_relaxed); }

  // run part(k) for k in [0, n_threads) with k = 0 on the calling thread; returns when all are done
  void run(void (*part)(void*, int), void* ctx) {
    start(part, ctx);
    part(ctx, 0);
    join();
  }

  // part(k) for k in [1, n_threads) on the workers, without the caller; join() waits for it
  void start(void (*part)(void*, int), void* ctx) {
    join();
    part_ = part;
    ctx_ = ctx;
    park_.store(false, std::memory_order_relaxed);
    pending_.store(n_threads_ - 1);
    generation_.fetch_add(1);  // seq_cst: ordered before the read of sleepers_ below
    if (sleepers_.load() > 0) {
      std::lock_guard<std::mutex> lk(m_);
      cv_.notify_all();
    }
    started_ = true;
  }
  void join() {
    if (!started_) return;
    while (pending_.load(std::memory_order_acquire) != 0) pause_or_yield();
    started_ = false;
  }

 private:
  void work(int k) {
    std::uint64_t seen = 0;
    for (;;) {
      // wait for a new generation: spin, then sleep
      const auto until = std::chrono::steady_clock::now() + spin_time();
      int spins = 0;
      while (generation_.load(std::memory_order_acquire) == seen) {
        _mm_pause();
        if (park_.load(std::memory_order_relaxed) || g_oversubscribed.load(std::memory_order_relaxed) ||
            (++spins % 64 == 0 && std::chrono::steady_clock::now() > until)) {
          std::unique_lock<std::mutex> lk(m_);
          sleepers_.fetch_add(1);
          cv_.wait(lk, [&] { return generation_.load() != seen; });
          sleepers_.fetch_sub(1);
          break;
        }
      }
      seen = generation_.load(std::memory_order_acquire);
      if (stop_) return;
      t_pending = &pending_;
      part_(ctx_, k);
      release_caller();
    }
  }

  const int n_threads_;
  std::vector<std::thread> workers_;
  alignas(64) std::atomic<std::uint64_t> generation_{0};
  alignas(64) std::atomic<int> pending_{0};
  alignas(64) std::atomic<int> sleepers_{0};
  std::atomic<bool> park_{false};
  void (*part_)(void*, int) = nullptr;
  void* ctx_ = nullptr;
  bool stop_ = false;
  bool started_ = false;  // a start() not yet joined (caller's side only)
  std::mutex m_;
  std::condition_variable cv_;
};

std::mutex g_pool_mutex;
std::unique_ptr<Pool> g_pool;

Pool& pool() {
  // rebuilt only when the thread count changes (set_threads); the hot path takes no lock after
  // the pool exists with the right size
  Pool* p = g_pool.get();
  if (p && p->threads() == g_threads.load(std::memory_order_relaxed)) return *p;
  std::lock_guard<std::mutex> lk(g_pool_mutex);
  if (!g_pool || g_pool->threads() != g_threads.load()) {
    g_pool.reset();
    g_pool = std::make_unique<Pool>(g_threads.load());
  }
  return *g_pool;
}

}  // namespace

void set_threads(int n_threads) {
  g_threads.store(std::max(1, n_threads));
  const unsigned hw = std::thread::hardware_concurrency();
  g_oversubscribed.store(hw > 0 && static_cast<unsigned>(g_threads.load()) > hw);
  // a fixed team: the runtime never picks fewer threads behind our back
  omp_set_dynamic(0);
  if (!use_openmp() && g_threads.load() > 1) pool();  // start the workers now, not inside an update
}

int threads() { return g_threads.load(std::memory_order_relaxed); }

void start_background(void (*fn)(void*), void* ctx) {
  if (threads() <= 1 || g_oversubscribed.load(std::memory_order_relaxed) || use_openmp()) {
    fn(ctx);
    return;
  }
  struct Job {
    void (*fn)(void*);
    void* ctx;
  };
  // read by worker 1 while it runs; rewritten only after the previous background job is joined
  static thread_local Job job;
  Pool& p = pool();
  p.join();
  job = {fn, ctx};
  p.start(
      [](void* c, int k) {
        if (k != 1) return;
        const Job& j = *static_cast<Job*>(c);
        j.fn(j.ctx);
      },
      &job);
}

void wait_background() {
  Pool* p = g_pool.get();
  if (p) p->join();
}

void park_threads() {
  Pool* p = g_pool.get();
  if (p) p->park();
}

int LanePlan::add(int lane, std::initializer_list<int> after) {
  const int id = size();
  std::vector<int> cross;
  for (int t : after) {
    if (t < 0 || t >= id) throw std::logic_error("LanePlan::add: a task can only wait for an earlier task");
    if (lane_[static_cast<size_t>(t)] != lane) cross.push_back(t);
  }
  lane_.push_back(lane == 0 ? 0 : 1);
  after_.push_back(std::move(cross));
  order_[lane == 0 ? 0 : 1].push_back(id);
  done_.resize(static_cast<size_t>(id + 1));
  return id;
}

void run_plan_impl(LanePlan& plan, void (*fn)(void*, int), void* ctx) {
  const int n = plan.size();
  if (threads() <= 1) {
    for (int t = 0; t < n; ++t) fn(ctx, t);
    return;
  }
  struct Job {
    LanePlan* plan;
    std::uint64_t epoch;
    void (*fn)(void*, int);
    void* ctx;
  } job{&plan, ++plan.epoch_, fn, ctx};
  // lane k's tasks in order, each after its cross-lane dependencies finished in this run
  const auto lane = [](void* c, int k) {
    if (k > 1) return;
    const Job& j = *static_cast<Job*>(c);
    LanePlan& pl = *j.plan;
    for (int t : pl.order_[k]) {
      for (int d : pl.after_[static_cast<size_t>(t)])
        while (pl.done_[static_cast<size_t>(d)].epoch.load(std::memory_order_acquire) != j.epoch) pause_or_yield();
      j.fn(j.ctx, t);
      pl.done_[static_cast<size_t>(t)].epoch.store(j.epoch, std::memory_order_release);
    }
    if (k != 1 || pl.tail_after_ < 0 || !t_pending) return;
    // the tail: wait for the task that writes the range, hand the run back, then only prefetch
    // (a hint that cannot fault: nothing of the job or the plan is touched after release_caller,
    // so the caller may even free them)
    const std::atomic<std::uint64_t>& flag = pl.done_[static_cast<size_t>(pl.tail_after_)].epoch;
    while (flag.load(std::memory_order_acquire) != j.epoch) pause_or_yield();
    const char* p = static_cast<const char*>(pl.tail_p_);
    const std::size_t bytes = pl.tail_bytes_;
    release_caller();
    for (std::size_t off = 0; off < bytes; off += 64) _mm_prefetch(p + off, _MM_HINT_T0);
  };
  if (use_openmp()) {
#pragma omp parallel num_threads(2)
    {
      if (omp_get_num_threads() >= 2)
        lane(&job, omp_get_thread_num());
      else  // a runtime that gave one thread: the plan order, which respects every dependency
        for (int t = 0; t < n; ++t) fn(ctx, t);
    }
    return;
  }
  pool().run(lane, &job);
}

namespace detail {

void run_units(int n_units, void (*fn)(void*, int), void* ctx) {
  const int n_threads = std::min(threads(), n_units);
  if (n_threads <= 1) {
    for (int u = 0; u < n_units; ++u) fn(ctx, u);
    return;
  }
  if (use_openmp()) {
#pragma omp parallel for num_threads(n_threads) schedule(static, 1)
    for (int u = 0; u < n_units; ++u) fn(ctx, u);
    return;
  }
  Pool& p = pool();
  struct Job {
    int n_units, stride;
    void (*fn)(void*, int);
    void* ctx;
  } job{n_units, p.threads(), fn, ctx};
  p.run(
      [](void* c, int k) {
        const Job& j = *static_cast<Job*>(c);
        for (int u = k; u < j.n_units; u += j.stride) j.fn(j.ctx, u);
      },
      &job);
}

void run_ranges(std::int64_t n, std::int64_t grain, void (*fn)(void*, std::int64_t, std::int64_t), void* ctx) {
  const std::int64_t n_grains = (n + grain - 1) / grain;
  const int n_threads = static_cast<int>(std::min<std::int64_t>(threads(), n_grains));
  if (n_threads <= 1) {
    if (n > 0) fn(ctx, 0, n);
    return;
  }
  if (use_openmp()) {
#pragma omp parallel num_threads(n_threads)
    {
      const std::int64_t t = omp_get_thread_num();
      const std::int64_t per = (n_grains + n_threads - 1) / n_threads;
      const std::int64_t b = std::min(n, t * per * grain);
      const std::int64_t e = std::min(n, (t + 1) * per * grain);
      if (b < e) fn(ctx, b, e);
    }
    return;
  }
  // the cut depends on n_threads = min(threads, n_grains), as in the OpenMP form; pool threads
  // beyond it get empty ranges
  struct Job {
    std::int64_t n, grain, per;
    void (*fn)(void*, std::int64_t, std::int64_t);
    void* ctx;
  } job{n, grain, (n_grains + n_threads - 1) / n_threads, fn, ctx};
  pool().run(
      [](void* c, int k) {
        const Job& j = *static_cast<Job*>(c);
        const std::int64_t b = std::min(j.n, k * j.per * j.grain);
        const std::int64_t e = std::min(j.n, (k + 1) * j.per * j.grain);
        if (b < e) j.fn(j.ctx, b, e);
      },
      &job);
}

}  // namespace detail
}  // namespace curio::nn
