#pragma once
// replay-<env_steps>.h5: a replay-buffer snapshot in the D4RL layout (the keys of d4rl's
// get_dataset, terminals and timeouts apart), so h5py one-liners, d4rl-style loaders and `qlearning_dataset` read it unchanged.
//
//   / attrs: format="curio.replay", schema_version=1, curio_version, mujoco_version, created_utc,
//            config, env_id, algo, row_order="chronological", obs_dim, act_dim, n_envs, capacity,
//            size, env_steps
//   observations       (N, obs_dim) float32
//   actions            (N, act_dim) float32
//   rewards            (N,)         float32
//   terminals          (N,)         bool (h5py enum)   terminated: no bootstrap
//   timeouts           (N,)         bool (h5py enum)   truncated: bootstrap from next_observations
//   next_observations  (N, obs_dim) float32            the pre-reset final observation at episode ends
//   infos/env_index    (N,)         int32              the vectorised env that produced the row
//   infos/episode_id   (N,)         int64              per-env episode id
//   infos/source       (N,)         uint8              which policy acted (attribute `codes`: 0 = the
//                                                      exploring policy, CAE's target; 1 = CAE's explorer;
//                                                      2 = random warm-up; 255 = unknown)
//
// N is the buffer's size; rows are the ring unrolled oldest -> newest, so readers need no cursor.
// Datasets are chunked (≈256 KiB), shuffle + gzip(1) + fletcher32 when N > 0 (contiguous empties
// when N == 0). The file is written to `path + ".tmp"`, fsynced and renamed over `path`.
#include <cstdint>
#include <string>

#include "engine/replay.hpp"

namespace curio {

struct ReplaySnapshotInfo {
  std::string env_id;
  std::string algo;
  std::int64_t env_steps = 0;
  int n_env = 0;
  std::string config_text;     // the resolved configuration (root attribute `config`)
  std::string mujoco_version;  // e.g. std::to_string(mj_version())
};

// what read_replay_snapshot_summary found in a checked snapshot
struct ReplaySnapshotSummary {
  std::string env_id;
  int obs_dim = 0;
  int act_dim = 0;
  std::int64_t size = 0;
  std::int64_t env_steps = 0;
};

// write the buffer's rows in chronological order; throws curio::Error naming the file on failure
// (the temporary file is removed then, and an existing `path` is left untouched)
void write_replay_snapshot(const ReplayBuffer& rb, const std::string& path, const ReplaySnapshotInfo& info);

// open a snapshot and check its format, every dataset's dtype and shape (same N everywhere, widths
// equal to the obs_dim / act_dim attributes, N equal to the size attribute); throws curio::Error
// naming the file and the problem
ReplaySnapshotSummary read_replay_snapshot_summary(const std::string& path);

}  // namespace curio
