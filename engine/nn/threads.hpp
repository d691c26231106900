#pragma once
// Threads of the learning kernels, set here and only here (a worker pool, or OpenMP with
// CURIO_NN_BACKEND=openmp; see threads.cpp). Work is cut into units whose
// results do not depend on which thread runs them (a network on a fixed mini-batch shard, or a
// fixed range of parameters), so the thread count changes speed, never results.
#include <cstdint>
#include <utility>

namespace curio::nn {

// threads used by the kernels' parallel regions (default 1); n_threads >= 1
void set_threads(int n_threads);
int threads();
// let the pool's workers sleep now instead of spinning for more work: called before other
// work that needs the cores (the env pool's MuJoCo steps); costs a wake-up at the next dispatch
void park_threads();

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
