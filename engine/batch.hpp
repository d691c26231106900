#pragma once
// The pool's output of one step: structure-of-arrays, float32, row-major (n_env x dim), so a row
// is one env and the whole block reads as a column-major (dim x n_env) matrix without a copy.
// Owned by the pool and preallocated once; step() overwrites it in place.
#include <cstdint>
#include <span>
#include <vector>

namespace curio {

struct Batch {
  int n_env = 0;
  int obs_dim = 0;
  std::vector<float> obs;              // (n_env x obs_dim) observation after the step; for an env that
                                       // finished, the first observation of its new episode
  std::vector<float> reward;           // (n_env)
  std::vector<std::uint8_t> terminated;  // (n_env) the task ended the episode (no bootstrap)
  std::vector<std::uint8_t> truncated;   // (n_env) time limit or instability (bootstrap)
  std::vector<std::uint8_t> unstable;    // (n_env) the step was numerically unsound: never a sample
  std::vector<float> final_obs;        // (n_env x obs_dim) pre-reset observation, valid where done
  std::vector<float> episode_return;   // (n_env) return of the finished episode, valid where done
  std::vector<std::int32_t> episode_length;  // (n_env) length of the finished episode, valid where done
  std::vector<std::int64_t> episode_id;      // (n_env) id (per env) of the episode the step belonged to
  std::vector<std::int32_t> env_id;          // (n_env) the env of each row: i for a synchronous step,
                                             // the envs that finished first for an asynchronous recv()

  void resize(int n_env_, int obs_dim_) {
    n_env = n_env_;
    obs_dim = obs_dim_;
    const auto n = static_cast<size_t>(n_env_);
    obs.assign(n * obs_dim_, 0.f);
    final_obs.assign(n * obs_dim_, 0.f);
    reward.assign(n, 0.f);
    terminated.assign(n, 0);
    truncated.assign(n, 0);
    unstable.assign(n, 0);
    episode_return.assign(n, 0.f);
    episode_length.assign(n, 0);
    episode_id.assign(n, 0);
    env_id.resize(n);
    for (size_t i = 0; i < n; ++i) env_id[i] = static_cast<std::int32_t>(i);
  }
  bool done(int i) const { return terminated[i] || truncated[i]; }
  std::span<const float> obs_row(int i) const { return {obs.data() + static_cast<size_t>(i) * obs_dim, static_cast<size_t>(obs_dim)}; }
  std::span<const float> final_obs_row(int i) const {
    return {final_obs.data() + static_cast<size_t>(i) * obs_dim, static_cast<size_t>(obs_dim)};
  }
};

}  // namespace curio
