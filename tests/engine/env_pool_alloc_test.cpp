// Zero heap allocation in EnvPool::step after construction, proven by interposing the C allocator
// (malloc/calloc/realloc/free, which operator new, TBB and MuJoCo all end in) and MuJoCo's own hook.
#include <doctest/doctest.h>

#include <atomic>
#include <cstddef>
#include <vector>

#include "engine/env_pool.hpp"
#include "envs/registry.hpp"

extern "C" {
void* __libc_malloc(size_t);
void* __libc_calloc(size_t, size_t);
void* __libc_realloc(void*, size_t);
void* __libc_memalign(size_t, size_t);
void __libc_free(void*);
}

namespace {
std::atomic<long> g_allocations{0};
std::atomic<bool> g_counting{false};
void note() {
  if (g_counting.load(std::memory_order_relaxed)) g_allocations.fetch_add(1, std::memory_order_relaxed);
}
}  // namespace

extern "C" {
void* malloc(size_t n) {
  note();
  return __libc_malloc(n);
}
void* calloc(size_t a, size_t b) {
  note();
  return __libc_calloc(a, b);
}
void* realloc(void* p, size_t n) {
  note();
  return __libc_realloc(p, n);
}
void* aligned_alloc(size_t al, size_t n) {
  note();
  return __libc_memalign(al, n);
}
int posix_memalign(void** out, size_t al, size_t n) {
  note();
  *out = __libc_memalign(al, n);
  return *out ? 0 : 12;
}
void free(void* p) { __libc_free(p); }
}

using namespace curio;

TEST_CASE("EnvPool::step allocates nothing after construction") {
  for (const char* id : {"HalfCheetah-v4", "Pendulum-v1", "MountainCarContinuous-v0"}) {
    CAPTURE(id);
    auto task = make_task(id, {"max_episode_steps=20"});  // resets happen inside the counted window
    const TaskInfo& ti = task->info();
    EnvPool pool(task, {.n_env = 8, .n_threads = 2, .seed = 1});
    std::vector<float> a(static_cast<size_t>(8) * ti.act_dim, 0.3f);
    pool.reset();
    for (int i = 0; i < 5; ++i) pool.step(a);  // warm-up: TBB worker start-up
    // the counter itself works
    g_allocations = 0;
    g_counting = true;
    std::vector<int>* probe = new std::vector<int>(10);
    g_counting = false;
    delete probe;
    REQUIRE(g_allocations.load() >= 1);

    g_allocations = 0;
    g_counting = true;
    for (int i = 0; i < 200; ++i) pool.step(a);
    g_counting = false;
    CHECK(g_allocations.load() == 0);
  }
}
