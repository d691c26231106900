#pragma once
// The one place that decides thread counts: the TBB arena that steps env slots. (The learning
// kernels' OpenMP settings join here when they arrive; Eigen's own threading stays off.)
#include <memory>

#include <tbb/task_arena.h>

namespace curio {

// number of hardware threads this process may use (affinity mask aware)
int hardware_threads();

// a fixed-size TBB arena; all env stepping of one pool runs inside it
class Arena {
 public:
  explicit Arena(int n_threads);
  ~Arena();
  Arena(Arena&&) noexcept;
  Arena& operator=(Arena&&) noexcept;
  int threads() const { return n_threads_; }
  tbb::task_arena& get() { return *arena_; }

 private:
  int n_threads_;
  std::unique_ptr<tbb::task_arena> arena_;
};

}  // namespace curio
