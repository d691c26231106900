#pragma once
// Resumable checkpoints (format "curio.checkpoint", schema 1): everything that determines the
// rest of a run, so that a run resumed from one continues bit for bit (same binary, seed and
// thread counts). Layout (row-major arrays; h5py reads them untransposed):
//
//   / attrs: format, schema_version, curio_version, mujoco_version, created_utc, config (TOML),
//            env, algo, env_steps
//   /state/                               everything the future depends on (the digest covers this)
//     loop/{env_steps, episodes, next_log, next_eval, has_eval} int64 (1,); updates_owed float64 (1,)
//     loop/obs (n_env, obs_dim) float32, recent_returns, recent_lengths (k,) float64,
//     loop/last_eval_returns (E,) float64 (when has_eval)
//     loop/visitation/{counts, outside, max_x, first_goal_step} (when visitation is on)
//     rng/{sampler, learner, eval, replay} uint64 (4,)   raw xoshiro256++ words
//     env/{train,eval}/<field> (n, size) float64 for each MuJoCo state-record field (time, qpos,
//       qvel, act, qacc_warmstart, ctrl, qfrc_applied, xfrc_applied, mocap_pos, mocap_quat,
//       userdata; empty fields are omitted), carry (n, 8) float64, rng (n, 4) uint64,
//       episode_step int32 (n,), episode_return float64 (n,), episode_id int64 (n,),
//       unstable_count int64 (1,)
//     replay/{observations, actions, rewards, next_observations, terminals, timeouts, env_index,
//       episode_id, source} rows [0, size) in ring order, with replay/{size, cursor, capacity}
//       int64 (1,); source uint8: 0 = the target policy, 1 = CAE's explorer, 2 = random warm-up
//     agent/<net>/{W0 (out, in), b0 (out,), ...}; agent/<net>_adam/{exp_avg, exp_avg_sq}/<tensor>
//       (torch's names, split per tensor of <net>) and agent/<net>_adam/step int64 (1,);
//       other tensors (log_alpha ...) as they are; agent/n_updates int64 (1,)
//   /probe/{obs (8, obs_dim), action, explore_action (8, act_dim)}   the deterministic and the
//                                       exploring policy on fixed inputs; loading recomputes both
//   /curves/global_step int64 (rows,), /curves/<metric> float64 (rows,), group attr metrics,
//     /curves/visitation (the rows' histograms, as in curves.h5)
//   /meta/wall_s float64 (1,)                       wall-clock time (not in the digest)
//
// /state is declared once (io/files/checkpoint_state.hpp): the writer and the checked reader walk
// the same list of datasets.
// Files are sealed (io/files/checksum.hpp): a loader checks size and SHA-256 before libhdf5 opens them,
// then format, schema version, env, algorithm, configuration, every dataset's dtype and shape,
// finiteness, and the loop's invariants, and names the file and the problem when one fails.
#include <cstdint>
#include <string>
#include <vector>

#include "algorithms/trainer.hpp"

namespace curio {

inline constexpr std::int64_t kCheckpointSchemaVersion = 1;

// write a sealed checkpoint of the trainer (between two step() calls) to `path` through a
// temporary file in the same directory: write, close, fsync, seal, rename, fsync the directory.
// `rows` are the learning-curve rows emitted so far.
void write_checkpoint(const std::string& path, Trainer& trainer, const std::string& config_text,
                      const std::vector<LogRow>& rows);

// restore a trainer built from the run's configuration from a checkpoint; returns the curve rows
// stored in it. Everything is checked before the trainer is touched where possible; on any
// failure curio::Error names the file and the problem.
std::vector<LogRow> read_checkpoint(const std::string& path, Trainer& trainer, const std::string& config_text);

// SHA-256 over every dataset under /state (paths in name order, dtype, shape and bytes): equal
// digests mean equal futures. Verifies the seal first.
std::string checkpoint_digest(const std::string& path);

// the run directory's checkpoints: DIR/checkpoints/ckpt-<env_steps, 12 digits>.h5 and a LATEST
// file naming the newest published one (updated last, by rename)
class CheckpointDir {
 public:
  CheckpointDir(std::string run_dir, int keep);
  // write the checkpoint for the trainer's current step, point LATEST at it, then delete all
  // but the newest `keep`; returns its path
  std::string publish(Trainer& trainer, const std::string& config_text, const std::vector<LogRow>& rows);
  // checkpoint files present, newest first (LATEST's target first when it exists)
  std::vector<std::string> candidates() const;
  // remove temporary files left by a killed writer; returns how many
  int remove_leftovers() const;
  const std::string& dir() const { return dir_; }

 private:
  std::vector<std::string> names() const;  // checkpoint file names, newest first
  std::string dir_;
  int keep_;
};

// what a failed write says about the storage (a full disk, a read-only or forbidden file system),
// from the error text of HDF5 (errno = N), the C library or the filesystem library; empty when
// the failure is of another kind
std::string storage_problem(const std::string& error_text);
// " (X MiB free)" for the file system holding `dir`, empty when it cannot be asked
std::string free_space_note(const std::string& dir);

// test hook: CURIO_FAULT="kill-in-checkpoint:K" raises SIGKILL in the middle of writing the K-th
// checkpoint of this process (after the replay is written, before the seal); "kill-after-publish:K"
// raises it after the K-th checkpoint is renamed into place, before LATEST is updated
void maybe_fault(const char* point);

}  // namespace curio
