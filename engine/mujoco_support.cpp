#include "engine/mujoco_support.hpp"

#if defined(__linux__)
#include <sys/mman.h>
#include <unistd.h>
#endif

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <mutex>

#include "engine/error.hpp"

namespace curio {
namespace {

thread_local std::string t_last_error;

void on_mujoco_error(const char* msg) {
  // never throw through MuJoCo's C frames: record and return
  t_last_error = msg ? msg : "unknown MuJoCo error";
}

void on_mujoco_warning(const char*) {
  // counted through mjData::warning; nothing is printed
}

std::mutex& loader_mutex() {
  static std::mutex m;
  return m;
}

}  // namespace

void install_mujoco_handlers() {
  static std::once_flag once;
  std::call_once(once, [] {
    mju_user_error = on_mujoco_error;
    mju_user_warning = on_mujoco_warning;
  });
}

std::string take_mujoco_error() {
  std::string e;
  e.swap(t_last_error);
  return e;
}

std::shared_ptr<const SharedModel> SharedModel::from_xml(std::string_view name, std::string_view xml) {
  install_mujoco_handlers();
  std::lock_guard lock(loader_mutex());
  // load from an in-memory VFS: the MJCF is compiled into the binary, so curio runs from anywhere
  auto vfs = std::make_unique<mjVFS>();
  mj_defaultVFS(vfs.get());
  const std::string file = std::string(name) + ".xml";
  if (mj_makeEmptyFileVFS(vfs.get(), file.c_str(), static_cast<int>(xml.size())) != 0)
    throw Error("model " + std::string(name) + ": could not create the in-memory file");
  const int idx = mj_findFileVFS(vfs.get(), file.c_str());
  std::memcpy(vfs->filedata[idx], xml.data(), xml.size());
  char err[1024] = {0};
  mjModel* m = mj_loadXML(file.c_str(), vfs.get(), err, sizeof(err));
  mj_deleteVFS(vfs.get());
  std::string mj_err = take_mujoco_error();
  if (!m)
    throw Error("model " + std::string(name) + ": MuJoCo could not compile it: " + err +
                (mj_err.empty() ? "" : " (" + mj_err + ")"));
  auto sm = std::shared_ptr<SharedModel>(new SharedModel());
  sm->name_ = std::string(name);
  sm->model_.reset(m);
  return sm;
}

MjDataPtr SharedModel::make_data() const {
  mjData* d = mj_makeData(model_.get());
  std::string mj_err = take_mujoco_error();
  if (!d) throw Error("model " + name_ + ": mj_makeData failed" + (mj_err.empty() ? "" : ": " + mj_err));
  // the buffer's njmax-sized constraint arrays are zeros nothing reads before writing; the stack
  // is not touched by mj_makeData (its pages are not resident, and are skipped)
  release_zero_pages(d->buffer, static_cast<std::size_t>(d->nbuffer));
  release_zero_pages(d->stack, sizeof(mjtNum) * static_cast<std::size_t>(d->nstack));
  return MjDataPtr(d);
}

int mj_state_size(const mjModel* m) {
  int n = 0;
#define X(field, size) n += (size);
  CURIO_MJ_STATE_FIELDS(X)
#undef X
  return n;
}

std::vector<std::pair<std::string, int>> mj_state_layout(const mjModel* m) {
  std::vector<std::pair<std::string, int>> out;
#define X(field, size) out.emplace_back(#field, (size));
  CURIO_MJ_STATE_FIELDS(X)
#undef X
  return out;
}

namespace {
// uniform access to scalar (`time`) and array fields of mjData
inline mjtNum* field_ptr(mjtNum& x) { return &x; }
inline mjtNum* field_ptr(mjtNum* x) { return x; }
inline const mjtNum* field_ptr(const mjtNum& x) { return &x; }
}  // namespace

void mj_state_save(const mjModel* m, const mjData* d, std::span<double> out) {
  double* p = out.data();
#define X(field, size)                                                                    \
  {                                                                                       \
    const int k = (size);                                                                 \
    if (k) std::memcpy(p, field_ptr(d->field), sizeof(double) * static_cast<size_t>(k)); \
    p += k;                                                                               \
  }
  CURIO_MJ_STATE_FIELDS(X)
#undef X
}

void mj_state_load(const mjModel* m, mjData* d, std::span<const double> in) {
  const double* p = in.data();
#define X(field, size)                                                                    \
  {                                                                                       \
    const int k = (size);                                                                 \
    if (k) std::memcpy(field_ptr(d->field), p, sizeof(double) * static_cast<size_t>(k)); \
    p += k;                                                                               \
  }
  CURIO_MJ_STATE_FIELDS(X)
#undef X
}

std::size_t release_zero_pages(void* p, std::size_t n) {
#if defined(__linux__)
  static const std::uintptr_t page = static_cast<std::uintptr_t>(sysconf(_SC_PAGESIZE));
  const auto begin = reinterpret_cast<std::uintptr_t>(p);
  const std::uintptr_t first = (begin + page - 1) / page * page, last = (begin + n) / page * page;
  if (n == 0 || first >= last) return 0;
  std::size_t released = 0;
  std::uintptr_t run = 0, run_end = 0;  // the current run of zero pages
  // One madvise per run, cut one page past every 2 MiB boundary so that no call covers a whole
  // aligned 2 MiB block. Where transparent huge pages are "always", the buffer may be mapped by
  // huge pages; a call that covers one whole drops its mapping entirely, and the next write
  // anywhere in it faults in a fresh 2 MiB page (measured: 374 KiB per Walker2d env instead of
  // 122). A call that covers part of one splits it into 4 KiB mappings, which stay split.
  constexpr std::uintptr_t kHuge = std::uintptr_t{2} << 20;
  const auto flush = [&] {
    for (std::uintptr_t a = run; a < run_end;) {
      const std::uintptr_t cut = (a - page) / kHuge * kHuge + kHuge + page;  // first cut after a
      const std::uintptr_t b = std::min(run_end, cut);
      if (madvise(reinterpret_cast<void*>(a), b - a, MADV_DONTNEED) == 0) released += (b - a) / page;
      a = b;
    }
    run = run_end = 0;
  };
  constexpr std::size_t kChunk = 512;  // pages whose residency one mincore call reports
  unsigned char resident[kChunk];
  for (std::uintptr_t c = first; c < last; c += kChunk * page) {
    const std::uintptr_t c_end = std::min<std::uintptr_t>(last, c + kChunk * page);
    if (mincore(reinterpret_cast<void*>(c), c_end - c, resident) != 0) {
      flush();
      continue;
    }
    for (std::uintptr_t a = c; a < c_end; a += page) {
      // a page that is not resident costs nothing, and reading it would map it
      bool zero = resident[(a - c) / page] & 1;
      const auto* w = reinterpret_cast<const std::uint64_t*>(a);
      for (std::size_t i = 0; i < page / sizeof(std::uint64_t) && zero; ++i) zero = w[i] == 0;
      if (!zero) {
        flush();
      } else {
        if (run_end != a) {
          flush();
          run = a;
        }
        run_end = a + page;
      }
    }
  }
  flush();
  return released;
#else
  (void)p;
  (void)n;
  return 0;
#endif
}

void mj_reset_state(const mjModel* m, mjData* d) {
#define X(field, size)                                                                      \
  {                                                                                         \
    const int k = (size);                                                                   \
    if (k) std::memset(field_ptr(d->field), 0, sizeof(double) * static_cast<size_t>(k));   \
  }
  CURIO_MJ_STATE_FIELDS(X)
#undef X
  std::memcpy(d->qpos, m->qpos0, sizeof(double) * static_cast<size_t>(m->nq));
  // mocap bodies start at their model poses, as in mj_resetData
  for (int b = 0; b < m->nbody; ++b) {
    const int id = m->body_mocapid[b];
    if (id < 0) continue;
    std::memcpy(d->mocap_pos + 3 * id, m->body_pos + 3 * b, 3 * sizeof(double));
    std::memcpy(d->mocap_quat + 4 * id, m->body_quat + 4 * b, 4 * sizeof(double));
  }
  for (int i = 0; i < mjNWARNING; ++i) {
    d->warning[i].number = 0;
    d->warning[i].lastinfo = 0;
  }
}

}  // namespace curio
