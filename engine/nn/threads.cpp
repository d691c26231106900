#include "engine/nn/threads.hpp"

#include <omp.h>

#include <algorithm>
#include <atomic>

namespace curio::nn {
namespace {
std::atomic<int> g_threads{1};
}

void set_threads(int n_threads) {
  g_threads.store(std::max(1, n_threads));
  // a fixed team: the runtime never picks fewer threads behind our back
  omp_set_dynamic(0);
}

int threads() { return g_threads.load(std::memory_order_relaxed); }

namespace detail {

void run_units(int n_units, void (*fn)(void*, int), void* ctx) {
  const int n_threads = std::min(threads(), n_units);
  if (n_threads <= 1) {
    for (int u = 0; u < n_units; ++u) fn(ctx, u);
    return;
  }
#pragma omp parallel for num_threads(n_threads) schedule(static, 1)
  for (int u = 0; u < n_units; ++u) fn(ctx, u);
}

void run_ranges(std::int64_t n, std::int64_t grain, void (*fn)(void*, std::int64_t, std::int64_t), void* ctx) {
  const std::int64_t n_grains = (n + grain - 1) / grain;
  const int n_threads = static_cast<int>(std::min<std::int64_t>(threads(), n_grains));
  if (n_threads <= 1) {
    if (n > 0) fn(ctx, 0, n);
    return;
  }
#pragma omp parallel num_threads(n_threads)
  {
    const std::int64_t t = omp_get_thread_num();
    const std::int64_t per = (n_grains + n_threads - 1) / n_threads;
    const std::int64_t b = std::min(n, t * per * grain);
    const std::int64_t e = std::min(n, (t + 1) * per * grain);
    if (b < e) fn(ctx, b, e);
  }
}

}  // namespace detail
}  // namespace curio::nn
