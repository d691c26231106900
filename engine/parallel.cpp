#include "engine/parallel.hpp"

#include <sched.h>

#include <tbb/task_arena.h>

#include <thread>

namespace curio {

int hardware_threads() {
  cpu_set_t set;
  if (sched_getaffinity(0, sizeof(set), &set) == 0) {
    const int n = CPU_COUNT(&set);
    if (n > 0) return n;
  }
  const unsigned n = std::thread::hardware_concurrency();
  return n > 0 ? static_cast<int>(n) : 1;
}

Arena::Arena(int n_threads) : n_threads_(n_threads), arena_(std::make_unique<tbb::task_arena>(n_threads)) {
  arena_->initialize();
}
Arena::~Arena() = default;
Arena::Arena(Arena&&) noexcept = default;
Arena& Arena::operator=(Arena&&) noexcept = default;

}  // namespace curio
