#pragma once
// Internal to io/files/checkpoint*.cpp: everything a checkpoint holds under /state, declared once
// (checkpoint.hpp gives the layout). Each entry is one dataset — path, dtype, shape, where its
// values are staged — with the checks a loader applies to it. write_state writes every entry of
// the walk; read_state reads and checks every entry into the staging and only then applies it to
// the trainer (the replay's rows, last, straight into place), so a field cannot be saved and
// forgotten on load, and `--digest` covers exactly these datasets.
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "algorithms/trainer.hpp"
#include "engine/env_pool.hpp"
#include "io/files/checkpoint_parts.hpp"
#include "io/files/hdf5.hpp"

namespace curio::ckpt {

enum class Check {
  kNone,
  kFinite,       // every value finite
  kNonNegative,  // every value finite and >= 0 (counters, second moments)
  kRng,          // four words, not all zero (a xoshiro256++ state)
};

struct StateEntry {
  std::string path;  // below /state
  h5::Dtype dtype;
  h5::Shape shape;   // h5::kAnyDim as the first extent: as long as the staged vector (write) / the file's (read)
  void* data = nullptr;
  // variable-length entries: size the staging to n rows (n x the other extents) and return its data
  std::function<void*(h5::Size n)> resize = {};
  Check check = Check::kNone;
  std::function<void()> if_absent = {};  // set: the entry may be absent (older files), and this stands in
  std::function<void()> then = {};  // after the entry is read: the invariants it completes
};

// the trainer's state, staged: the loop, both pools' slots, the replay's extent, the agent's
// tensors (row-major, as the file holds them), counters, streams and statistics
class CheckpointState {
 public:
  // `file` names the checkpoint in the loader's messages
  CheckpointState(Trainer& t, std::string file);
  // trainer -> staging (before a write)
  void capture();
  // every entry in file order; an entry's shape may follow entries before it (the replay's rows
  // follow its size), so f sees each entry after the previous one was written or read
  void walk(const std::function<void(StateEntry&)>& f);
  // staging -> trainer, after the components' own checks (a read's last step)
  void apply();
  // the loop's wall-clock seconds, which live outside /state (/meta/wall_s: not in the digest)
  double wall_seconds() const { return loop_.wall_s; }
  void set_wall_seconds(double s) { loop_.wall_s = s; }

 private:
  // one pool's slots as the file holds them: per field, every env's row
  struct PoolStage {
    std::vector<std::vector<double>> mj;  // per MuJoCo state-record field: (n_env x size)
    std::vector<double> carry, episode_return;
    std::vector<std::uint64_t> rng;
    std::vector<std::int32_t> episode_step;
    std::vector<std::int64_t> episode_id;
    std::int64_t unstable = 0;
    void capture(const EnvPool& pool);
    void check(const std::string& file, const std::string& group, int max_episode_steps) const;
    void apply(EnvPool& pool) const;
  };

  void walk_loop(const std::function<void(StateEntry&)>& f);
  void walk_pool(const std::string& group, EnvPool& pool, PoolStage& p, const std::function<void(StateEntry&)>& f);
  void walk_agent(const std::function<void(StateEntry&)>& f);
  void walk_replay(const std::function<void(StateEntry&)>& f);
  void check_replay_rows() const;

  Trainer& t_;
  std::string file_;
  LoopState loop_;
  std::int64_t has_eval_ = 0;
  RngState replay_rng_;
  PoolStage train_, eval_;
  std::int64_t replay_size_ = 0, replay_cursor_ = 0, replay_capacity_ = 0;
  AgentStateRefs agent_;
  std::vector<std::vector<float>> tensors_;  // row-major, one per agent_.tensors
  std::vector<std::int64_t> counters_;
  std::vector<RngState> rngs_;
  std::vector<std::vector<double>> stats_;
};

// write every entry (the staging captured) / read and check every entry, then apply
void write_state(h5::File& f, CheckpointState& s);
void read_state(const h5::File& f, CheckpointState& s);

}  // namespace curio::ckpt
