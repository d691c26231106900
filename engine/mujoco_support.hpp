#pragma once
// MuJoCo plumbing shared by every MuJoCo task: error handlers, the shared read-only model,
// owned mjData, and the env state record (the mjData fields that make a resumable state).
#include <mujoco/mujoco.h>

#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace curio {

// install curio's MuJoCo error and warning handlers (idempotent, thread-safe). MuJoCo's default
// error handler prints and calls exit(); curio's records the message in a thread-local slot that
// the caller checks (take_mujoco_error) so the engine reports an error instead. Warnings are not
// printed (they would corrupt CSV on stdout); the pool detects them from mjData::warning counters.
void install_mujoco_handlers();
// the last MuJoCo error raised on this thread since the previous call, or empty
std::string take_mujoco_error();

struct MjModelDeleter {
  void operator()(mjModel* m) const { mj_deleteModel(m); }
};
struct MjDataDeleter {
  void operator()(mjData* d) const { mj_deleteData(d); }
};
using MjDataPtr = std::unique_ptr<mjData, MjDataDeleter>;

// one compiled model per task, shared read-only by every slot (constness is the thread-safety
// contract). Loading happens under a global mutex: MuJoCo's XML loader keeps global state.
class SharedModel {
 public:
  // compile MJCF text; `name` is used in error messages
  static std::shared_ptr<const SharedModel> from_xml(std::string_view name, std::string_view xml);
  const mjModel* get() const { return model_.get(); }
  const std::string& name() const { return name_; }
  // mj_makeData, then the pages of its buffer that hold only zeros handed back to the kernel
  // (release_zero_pages): the same bytes, a small part resident (curio bench env: a Walker2d env
  // of the pool holds 122 KiB, a plain mj_makeData 3218 KiB)
  MjDataPtr make_data() const;

 private:
  std::string name_;
  std::unique_ptr<mjModel, MjModelDeleter> model_;
};

// --- env state record ---
// The fields that make a resumable MuJoCo state (2.2 has no mj_getState). Declared once as an
// X-macro; size, save, load and diff are derived from this one list.
//   X(field, size expression in terms of mjModel* m)
#define CURIO_MJ_STATE_FIELDS(X)          \
  X(time, 1)                              \
  X(qpos, m->nq)                          \
  X(qvel, m->nv)                          \
  X(act, m->na)                           \
  X(qacc_warmstart, m->nv)                \
  X(ctrl, m->nu)                          \
  X(qfrc_applied, m->nv)                  \
  X(xfrc_applied, 6 * m->nbody)           \
  X(mocap_pos, 3 * m->nmocap)             \
  X(mocap_quat, 4 * m->nmocap)            \
  X(userdata, m->nuserdata)

// number of doubles in the state record of model m
int mj_state_size(const mjModel* m);
// names of the state record's fields, in order, with their sizes
std::vector<std::pair<std::string, int>> mj_state_layout(const mjModel* m);
// copy the state record out of / into d (out.size() == mj_state_size(m))
void mj_state_save(const mjModel* m, const mjData* d, std::span<double> out);
void mj_state_load(const mjModel* m, mjData* d, std::span<const double> in);
// reset the state record's fields to the model defaults (time 0, qpos0, zero velocity, act, ctrl,
// warm start and applied forces, mocap at the model's body poses) and clear the warning counters:
// the part of mj_resetData that the future depends on, without clearing the whole arena and
// stack (mj_resetData's memset dominated the step time of cheap tasks with frequent resets;
// tests/engine/env_pool_test.cpp proves the trajectories equal mj_resetData's bit for bit)
void mj_reset_state(const mjModel* m, mjData* d);

// Hand every resident page of [p, p + n) whose bytes are all zero back to the kernel
// (madvise MADV_DONTNEED): on Linux a private anonymous page then reads as zeros again, and is
// given a fresh zeroed page only when written, so the bytes of the range do not change while its
// resident memory shrinks. Pages only partly inside the range, pages not resident and pages with
// any non-zero byte are left alone. Returns the number of pages released (0 where the platform
// lacks these semantics: everything but Linux).
//   Why: MuJoCo 2.2 sizes mjData's constraint arrays by njmax (500 rows by default) and
//   mj_makeData zero-fills its whole buffer, 3.2-3.4 MB for the MuJoCo tasks, of which a step
//   writes the first nefc rows (tens): without this a pool of 4096 envs holds 13 GB of zeros.
// A page that maps the kernel's shared zero page (released, then read) counts as released again.
// Only for memory from malloc (or any private anonymous mapping); never for file mappings.
//   Not done: marking the range MADV_NOHUGEPAGE. mjData's blocks come from the heap (MuJoCo's
//   model compiler frees large blocks, which raises glibc's mmap threshold), and flagging part
//   of the heap splits its VMA: measured 2 VMAs per env, so a pool of some 30000 envs would
//   exhaust vm.max_map_count. Where transparent huge pages are "always", the buffer may sit on
//   huge pages: no single madvise covers a whole aligned 2 MiB block (that would drop the huge
//   mapping and the next write would fault in a fresh 2 MiB page), so huge pages are split and
//   stay split (a test). khugepaged may still, over minutes to hours, fold a split block back
//   into a huge page; set THP to "madvise" (or "never") where that matters.
std::size_t release_zero_pages(void* p, std::size_t n);

}  // namespace curio
