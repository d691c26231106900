#pragma once
// Threads of the learning kernels, set here and only here (a worker pool, or OpenMP with
// CURIO_NN_BACKEND=openmp; see threads.cpp). Work is cut into units whose
// results do not depend on which thread runs them (a network on a fixed mini-batch shard, or a
// fixed range of parameters), so the thread count changes speed, never results.
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <initializer_list>
#include <utility>
#include <vector>

namespace curio::nn {

// threads used by the kernels' parallel regions (default 1); n_threads >= 1
void set_threads(int n_threads);
int threads();
// let the pool's workers sleep now instead of spinning for more work: called before other
// work that needs the cores (the env pool's MuJoCo steps); costs a wake-up at the next dispatch
void park_threads();

// A fixed dataflow over two lanes, for updates whose networks are too small to cut into shards
// (Pendulum's 64x64 at batch 100): each task is bound to lane 0 (the calling thread) or lane 1
// (a worker) and waits only for the tasks it names, instead of a barrier for every phase. Each
// network's parameters, moments and activations then stay on one core; only the small tensors
// that really cross (a sample, a TD target, one critic's output and input gradient) move between
// caches. Cross-core traffic and barriers, not arithmetic, were what kept a second core from
// helping at these sizes (measured: one actor forward took 2x longer on the worker than on the
// core that had just updated the actor's parameters).
//
// Tasks are added in an order that respects the dependencies; with one thread they run in that
// order, with two or more each lane runs its own tasks in that order. A task reads only what its
// dependencies (or earlier tasks on its lane) wrote, so the bits never depend on the thread count.
class LanePlan {
 public:
  // a task on lane 0 or 1 that starts after the tasks in `after` (ids returned earlier; tasks on
  // the same lane are ordered anyway); returns its id
  int add(int lane, std::initializer_list<int> after);
  int size() const { return static_cast<int>(lane_.size()); }
  // after its last task and task `after`, lane 1 hands the run back to the caller and then pulls
  // [p, p + bytes) into its core's cache (prefetch hints) while the caller goes on: for data that
  // lane 0 writes at the end of a run and lane 1 reads first in the next (the actor's parameters).
  // Changes timing only. Pool backend only; p and bytes may change between runs.
  void set_tail(int after, const void* p, std::size_t bytes) {
    tail_after_ = after;
    tail_p_ = p;
    tail_bytes_ = bytes;
  }

  LanePlan() = default;
  LanePlan(const LanePlan& o) : lane_(o.lane_), after_(o.after_), order_{o.order_[0], o.order_[1]}, done_(o.size()) {}
  LanePlan& operator=(const LanePlan& o) {
    if (this != &o) *this = LanePlan(o);
    return *this;
  }
  LanePlan(LanePlan&&) = default;
  LanePlan& operator=(LanePlan&&) = default;

 private:
  friend void run_plan_impl(LanePlan&, void (*)(void*, int), void*);
  struct alignas(64) Flag {
    std::atomic<std::uint64_t> epoch{0};
    Flag() = default;
    Flag(const Flag&) {}
    Flag& operator=(const Flag&) { return *this; }
  };
  std::vector<int> lane_;
  std::vector<std::vector<int>> after_;  // cross-lane dependencies of each task
  std::vector<int> order_[2];            // each lane's tasks in plan order
  std::vector<Flag> done_;               // epoch of the run in which each task finished
  std::uint64_t epoch_ = 0;              // runs so far
  int tail_after_ = -1;
  const void* tail_p_ = nullptr;
  std::size_t tail_bytes_ = 0;
};

void run_plan_impl(LanePlan& plan, void (*fn)(void*, int), void* ctx);

// f(task) for every task of the plan, as the plan orders them (see LanePlan)
template <class F>
void run_plan(LanePlan& plan, F&& f) {
  run_plan_impl(
      plan, [](void* ctx, int task) { (*static_cast<std::remove_reference_t<F>*>(ctx))(task); },
      const_cast<void*>(static_cast<const void*>(&f)));
}

// One piece of work for a pool worker while the calling thread goes on (the next update's noise
// while the env steps): start_background hands fn(ctx) to worker 1 and returns at once;
// wait_background returns when it is done (at once if none runs). With one thread, or more
// threads than cores, fn runs inside start_background. One at a time; parallel_units,
// parallel_ranges and run_plan wait for it before they start. ctx must live until it is done.
void start_background(void (*fn)(void*), void* ctx);
void wait_background();

namespace detail {
void run_units(int n_units, void (*fn)(void*, int), void* ctx);
void run_ranges(std::int64_t n, std::int64_t grain, void (*fn)(void*, std::int64_t, std::int64_t), void* ctx);
}  // namespace detail

// f(unit) for unit in [0, n_units), spread over the threads (static schedule)
template <class F>
void parallel_units(int n_units, F&& f) {
  detail::run_units(
      n_units, [](void* ctx, int unit) { (*static_cast<std::remove_reference_t<F>*>(ctx))(unit); },
      const_cast<void*>(static_cast<const void*>(&f)));
}

// f(begin, end) over [0, n) cut into one contiguous range per thread, each a multiple of grain
// (elementwise work: Adam, Polyak, gradient reduction, whose results do not depend on the cut)
template <class F>
void parallel_ranges(std::int64_t n, std::int64_t grain, F&& f) {
  detail::run_ranges(
      n, grain,
      [](void* ctx, std::int64_t b, std::int64_t e) { (*static_cast<std::remove_reference_t<F>*>(ctx))(b, e); },
      const_cast<void*>(static_cast<const void*>(&f)));
}

}  // namespace curio::nn
