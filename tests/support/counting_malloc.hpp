#pragma once
// Counting interposer of the C allocator for zero-allocation proofs. malloc / calloc / realloc /
// aligned_alloc / posix_memalign (which operator new, Eigen, TBB, libgomp and MuJoCo all end in)
// forward to glibc's implementations and count calls while counting is on.
// Include in exactly one translation unit of a test executable; not usable under sanitizers
// (they interpose the allocator themselves), so such tests are built only without them.
#include <atomic>
#include <cstddef>
#include <vector>

extern "C" {
void* __libc_malloc(size_t);
void* __libc_calloc(size_t, size_t);
void* __libc_realloc(void*, size_t);
void* __libc_memalign(size_t, size_t);
void __libc_free(void*);
}

namespace curio::test {
inline std::atomic<long> g_allocations{0};
inline std::atomic<bool> g_counting{false};
inline void note_allocation() {
  if (g_counting.load(std::memory_order_relaxed)) g_allocations.fetch_add(1, std::memory_order_relaxed);
}
// allocations made by f()
template <class F>
long count_allocations(F&& f) {
  g_allocations = 0;
  g_counting = true;
  f();
  g_counting = false;
  return g_allocations.load();
}
// the counter itself works: a new-expression is counted
inline long counted_probe() {
  return count_allocations([] {
    std::vector<int>* volatile probe = new std::vector<int>(10);  // volatile: the pair is not elided
    delete probe;
  });
}
}  // namespace curio::test

extern "C" {
void* malloc(size_t n) {
  curio::test::note_allocation();
  return __libc_malloc(n);
}
void* calloc(size_t a, size_t b) {
  curio::test::note_allocation();
  return __libc_calloc(a, b);
}
void* realloc(void* p, size_t n) {
  curio::test::note_allocation();
  return __libc_realloc(p, n);
}
void* aligned_alloc(size_t al, size_t n) {
  curio::test::note_allocation();
  return __libc_memalign(al, n);
}
int posix_memalign(void** out, size_t al, size_t n) {
  curio::test::note_allocation();
  *out = __libc_memalign(al, n);
  return *out ? 0 : 12;
}
void free(void* p) { __libc_free(p); }
}
