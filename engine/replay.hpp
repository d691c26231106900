#pragma once
// ReplayBuffer: a structure-of-arrays ring of transitions, float32, one allocation per field.
// The only other state is the cursor, the size and the sampling stream, so a checkpoint holds
// exactly the arrays plus three numbers.
//
// Rows come straight from the env pool's Batch: for env i the transition is
// (obs_before[i], action[i], reward[i], next_obs, terminated[i], truncated[i]) where next_obs is
// the pre-reset final observation when the episode ended in this step (never the reset one).
// Unstable steps are never stored.
#include <cstdint>
#include <span>
#include <vector>

#include "engine/batch.hpp"
#include "engine/rng.hpp"

namespace curio {

// which policy produced a stored transition (replay `source`, snapshot `infos/source`)
enum class ReplaySource : std::uint8_t {
  kPolicy = 0,    // the algorithm's exploring policy (CAE: the target policy pi_theta)
  kExplorer = 1,  // CAE's exploration policy pi_phi
  kRandom = 2,    // uniform random actions of the warm-up
  kUnknown = 255, // restored from a checkpoint written before sources were recorded
};
// the codes as one line of text (the snapshot's `infos/source` attribute `codes`)
inline const char* replay_source_codes() {
  return "0 = the exploring policy (CAE: the target pi_theta), 1 = CAE's explorer pi_phi, 2 = uniform random warm-up, "
         "255 = unknown (restored from a checkpoint that did not record it)";
}

// a sampled mini-batch, preallocated once; row-major (batch_size x dim), which reads as a
// column-major (dim x batch_size) matrix for the kernels without a copy
struct MiniBatch {
  int batch_size = 0;
  int obs_dim = 0;
  int act_dim = 0;
  std::vector<float> obs;         // (batch_size x obs_dim)
  std::vector<float> action;      // (batch_size x act_dim)
  std::vector<float> reward;      // (batch_size)
  std::vector<float> next_obs;    // (batch_size x obs_dim)
  std::vector<float> done;        // (batch_size) 1 where terminated (no bootstrap), else 0
  std::vector<std::int64_t> index;  // (batch_size) buffer rows sampled

  void resize(int batch_size_, int obs_dim_, int act_dim_);
};

class ReplayBuffer {
 public:
  ReplayBuffer(std::int64_t capacity, int obs_dim, int act_dim, std::uint64_t seed);

  // store one pool step: obs_before (n_env x obs_dim) are the observations the actions
  // (n_env x act_dim) were taken in; the batch is the pool's output of that step.
  // sources (n_env, ReplaySource codes) says which policy acted in each env; empty = kPolicy.
  // rows >= 0: only the batch's first `rows` rows. Each transition's env is the row's env_id (i
  // for a synchronous step). Returns the number of rows stored (unstable rows are skipped).
  int add(std::span<const float> obs_before, std::span<const float> actions, const Batch& batch,
          std::span<const std::uint8_t> sources = {}, int rows = -1);
  // store one transition
  void add_one(const float* obs, const float* action, float reward, const float* next_obs, bool terminated,
               bool truncated, std::int32_t env_index, std::int64_t episode_id,
               ReplaySource source = ReplaySource::kPolicy);
  // uniform sample (with replacement) of out.batch_size rows; allocates nothing
  void sample(MiniBatch& out);

  std::int64_t size() const { return size_; }
  std::int64_t capacity() const { return capacity_; }
  std::int64_t cursor() const { return cursor_; }
  int obs_dim() const { return obs_dim_; }
  int act_dim() const { return act_dim_; }
  // bytes held by the arrays, and the raw bytes of what a full buffer stores
  std::size_t allocated_bytes() const;
  static std::size_t raw_bytes_per_transition(int obs_dim, int act_dim);

  // the fields, for checkpoints and snapshots (rows [0, capacity), ring order; see cursor())
  std::span<const float> obs() const { return obs_; }
  std::span<const float> action() const { return action_; }
  std::span<const float> reward() const { return reward_; }
  std::span<const float> next_obs() const { return next_obs_; }
  std::span<const std::uint8_t> terminated() const { return terminated_; }
  std::span<const std::uint8_t> truncated() const { return truncated_; }
  std::span<const std::int32_t> env_index() const { return env_index_; }
  std::span<const std::int64_t> episode_id() const { return episode_id_; }
  std::span<const std::uint8_t> source() const { return source_; }
  // row of the i-th oldest stored transition (chronological order)
  std::int64_t chronological_row(std::int64_t i) const {
    return size_ < capacity_ ? i : (cursor_ + i) % capacity_;
  }
  Rng& rng() { return rng_; }
  const Rng& rng() const { return rng_; }

  // restore (checkpoints): the same fields, writable, and the cursor and size; throws when
  // size > capacity, cursor >= capacity, or a buffer that is not full has cursor != size
  struct MutableFields {
    std::span<float> obs, action, reward, next_obs;
    std::span<std::uint8_t> terminated, truncated;
    std::span<std::int32_t> env_index;
    std::span<std::int64_t> episode_id;
    std::span<std::uint8_t> source;
  };
  MutableFields mutable_fields() {
    return {obs_, action_, reward_, next_obs_, terminated_, truncated_, env_index_, episode_id_, source_};
  }
  void set_extent(std::int64_t size, std::int64_t cursor);

 private:
  std::int64_t capacity_;
  int obs_dim_, act_dim_;
  std::int64_t cursor_ = 0;  // next row to write
  std::int64_t size_ = 0;    // rows holding data
  Rng rng_;
  std::vector<float> obs_;               // (capacity x obs_dim)
  std::vector<float> action_;            // (capacity x act_dim)
  std::vector<float> reward_;            // (capacity)
  std::vector<float> next_obs_;          // (capacity x obs_dim)
  std::vector<std::uint8_t> terminated_;  // (capacity)
  std::vector<std::uint8_t> truncated_;   // (capacity)
  std::vector<std::int32_t> env_index_;   // (capacity)
  std::vector<std::int64_t> episode_id_;  // (capacity)
  std::vector<std::uint8_t> source_;      // (capacity) ReplaySource codes
};

}  // namespace curio
