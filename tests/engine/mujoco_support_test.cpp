// SharedModel::make_data hands mjData's zero pages back to the kernel (release_zero_pages): the
// bytes must be those of a plain mj_makeData, every later step the same bit for bit, and the
// resident memory a small part of the buffer's.
#include <doctest/doctest.h>

#if defined(__linux__)
#include <sys/mman.h>
#include <unistd.h>
#endif

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <vector>

#include "engine/mujoco_support.hpp"
#include "engine/rng.hpp"
#include "envs/registry.hpp"

namespace curio {
namespace {

#if defined(__linux__)
const std::uintptr_t kPage = static_cast<std::uintptr_t>(sysconf(_SC_PAGESIZE));

// pages lying wholly inside [p, p + n) that hold memory of their own (/proc/self/pagemap: present
// and mapped exclusively), and how many there are. Not mincore: a released page that has been
// read since maps the kernel's shared zero page, which mincore reports as resident although it
// costs this process nothing (and RSS does not count it)
std::pair<std::size_t, std::size_t> resident_pages(const void* p, std::size_t n) {
  const auto begin = reinterpret_cast<std::uintptr_t>(p);
  const std::uintptr_t first = (begin + kPage - 1) / kPage * kPage, last = (begin + n) / kPage * kPage;
  std::FILE* f = std::fopen("/proc/self/pagemap", "rb");
  REQUIRE(f != nullptr);
  std::size_t resident = 0, total = 0;
  for (std::uintptr_t a = first; a < last; a += kPage, ++total) {
    std::uint64_t entry = 0;
    REQUIRE(std::fseek(f, static_cast<long>(a / kPage * sizeof entry), SEEK_SET) == 0);
    REQUIRE(std::fread(&entry, sizeof entry, 1, f) == 1);
    resident += (entry >> 63 & 1) && (entry >> 56 & 1);
  }
  std::fclose(f);
  return {resident, total};
}

TEST_CASE("release_zero_pages drops exactly the resident all-zero pages and keeps every byte") {
  const std::size_t n = 64 * kPage + 123;
  auto* block = static_cast<unsigned char*>(std::malloc(n));
  REQUIRE(block != nullptr);
  std::memset(block, 0, n);  // every page resident
  // the first whole page inside the block, and marks in three of the whole pages
  const std::uintptr_t first = (reinterpret_cast<std::uintptr_t>(block) + kPage - 1) / kPage * kPage;
  const std::size_t offset = first - reinterpret_cast<std::uintptr_t>(block);
  const std::size_t marks[] = {offset + 5 * kPage, offset + 17 * kPage + kPage - 1, offset + 40 * kPage + 100};
  for (std::size_t m : marks) block[m] = 0x5a;
  const auto [resident_before, whole] = resident_pages(block, n);
  REQUIRE(resident_before == whole);

  const std::size_t released = release_zero_pages(block, n);
  CHECK(released == whole - 3);
  CHECK(resident_pages(block, n).first == 3);  // the marked pages only
  // the bytes are unchanged: zeros everywhere but the marks, the edges' partial pages included
  std::size_t nonzero = 0;
  for (std::size_t i = 0; i < n; ++i) nonzero += block[i] != 0;
  CHECK(nonzero == 3);
  for (std::size_t m : marks) CHECK(block[m] == 0x5a);
  // a released page takes writes again, and the range can be released again
  block[offset + 9 * kPage + 7] = 0x11;
  CHECK(block[offset + 9 * kPage + 7] == 0x11);
  CHECK(resident_pages(block, n).first == 4);
  block[offset + 9 * kPage + 7] = 0;
  CHECK(release_zero_pages(block, n) >= 1);  // (pages that read the zero page count again)
  CHECK(resident_pages(block, n).first == 3);
  CHECK(release_zero_pages(block, 0) == 0);
  CHECK(release_zero_pages(block, kPage / 2) == 0);  // no whole page inside
  std::free(block);
}

TEST_CASE("release_zero_pages on huge pages: a later write maps 4 KiB, not a fresh 2 MiB page") {
  // memory the kernel may back with transparent huge pages (asked for here with MADV_HUGEPAGE, as
  // any malloc'd block is when the system's mode is "always"); where THP is off the bound holds too
  constexpr std::size_t kHuge = std::size_t{2} << 20, kBlocks = 4;
  void* raw = mmap(nullptr, (kBlocks + 1) * kHuge, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
  REQUIRE(raw != MAP_FAILED);
  auto* base = reinterpret_cast<unsigned char*>((reinterpret_cast<std::uintptr_t>(raw) + kHuge - 1) / kHuge * kHuge);
  const std::size_t n = kBlocks * kHuge;
  madvise(base, n, MADV_HUGEPAGE);
  std::memset(base, 0, n);
  const std::size_t pages = n / kPage;
  REQUIRE(resident_pages(base, n).first == pages);
  CHECK(release_zero_pages(base, n) == pages);
  CHECK(resident_pages(base, n).first == 0);
  for (std::size_t b = 0; b < kBlocks; ++b) base[b * kHuge + 12345] = 1;  // one write per 2 MiB block
  CHECK(resident_pages(base, n).first <= kBlocks);
  munmap(raw, (kBlocks + 1) * kHuge);
}

TEST_CASE("make_data: the bytes of mj_makeData, a small part of its memory resident, every step the same") {
  for (const char* id : {"Walker2d-v4", "Humanoid-v4", "Ant-v4", "Pusher-v4"}) {
    CAPTURE(id);
    auto task = make_task(id);
    const mjModel* m = task->model();
    REQUIRE(m != nullptr);
    Slot slot;
    task->init_slot(slot);  // SharedModel::make_data
    mjData* a = slot.data.get();
    MjDataPtr plain(mj_makeData(m));
    mjData* b = plain.get();
    REQUIRE(a->nbuffer == b->nbuffer);
    CHECK(std::memcmp(a->buffer, b->buffer, static_cast<size_t>(a->nbuffer)) == 0);
    // MuJoCo 2.2 zero-fills the whole njmax-sized buffer (3.2-3.4 MB for these tasks)
    const auto [res_a, pages] = resident_pages(a->buffer, static_cast<size_t>(a->nbuffer));
    const auto res_b = resident_pages(b->buffer, static_cast<size_t>(b->nbuffer)).first;
    CHECK(pages > 500);
    CHECK(res_b >= pages * 9 / 10);
    CHECK(res_a <= pages / 20);
    // the same random controls through both: bit-identical buffers (every array MuJoCo computes)
    Rng rng(7, StreamPurpose::kEnvSample, 0);
    for (int c = 0; c < 200; ++c) {
      for (int j = 0; j < m->nu; ++j) a->ctrl[j] = b->ctrl[j] = rng.uniform(-1.0, 1.0);
      for (int k = 0; k < task->info().frame_skip; ++k) {
        mj_step(m, a);
        mj_step(m, b);
      }
    }
    CHECK(std::memcmp(a->buffer, b->buffer, static_cast<size_t>(a->nbuffer)) == 0);
    CHECK(resident_pages(a->buffer, static_cast<size_t>(a->nbuffer)).first <= pages / 10);
  }
}

#if !defined(__SANITIZE_ADDRESS__)  // ASan's allocator maps every large block on its own
std::size_t mapping_count() {
  std::FILE* f = std::fopen("/proc/self/maps", "r");
  REQUIRE(f != nullptr);
  std::size_t lines = 0;
  for (int c; (c = std::fgetc(f)) != EOF;) lines += c == '\n';
  std::fclose(f);
  return lines;
}

TEST_CASE("make_data: releasing pages does not split the heap into a mapping per env") {
  // madvise flags that change a range's attributes (MADV_NOHUGEPAGE, say) split its mapping:
  // two more per env, and a pool of ~30000 envs would exhaust vm.max_map_count (65530)
  auto task = make_task("Walker2d-v4");
  std::vector<Slot> slots(256);
  const std::size_t before = mapping_count();
  for (Slot& s : slots) task->init_slot(s);
  CHECK(mapping_count() < before + 32);
}
#endif
#endif

}  // namespace
}  // namespace curio
