#include "engine/replay.hpp"

#include <algorithm>
#include <string>

#include "engine/error.hpp"

namespace curio {

void MiniBatch::resize(int batch_size_, int obs_dim_, int act_dim_) {
  batch_size = batch_size_;
  obs_dim = obs_dim_;
  act_dim = act_dim_;
  const auto b = static_cast<size_t>(batch_size_);
  obs.assign(b * obs_dim_, 0.f);
  next_obs.assign(b * obs_dim_, 0.f);
  action.assign(b * act_dim_, 0.f);
  reward.assign(b, 0.f);
  done.assign(b, 0.f);
  index.assign(b, 0);
}

ReplayBuffer::ReplayBuffer(std::int64_t capacity, int obs_dim, int act_dim, std::uint64_t seed)
    : capacity_(capacity), obs_dim_(obs_dim), act_dim_(act_dim), rng_(seed, StreamPurpose::kLearner, 1) {
  if (capacity < 1) throw Error("replay buffer: capacity " + std::to_string(capacity) + " must be >= 1");
  if (obs_dim < 1 || act_dim < 1) throw Error("replay buffer: obs_dim and act_dim must be >= 1");
  const auto c = static_cast<size_t>(capacity);
  // one exact-size allocation per field
  obs_.resize(c * obs_dim);
  next_obs_.resize(c * obs_dim);
  action_.resize(c * act_dim);
  reward_.resize(c);
  terminated_.resize(c);
  truncated_.resize(c);
  env_index_.resize(c);
  episode_id_.resize(c);
  source_.resize(c);
}

void ReplayBuffer::set_extent(std::int64_t size, std::int64_t cursor) {
  if (size < 0 || size > capacity_ || cursor < 0 || cursor >= capacity_ || (size < capacity_ && cursor != size))
    throw Error("replay buffer: size " + std::to_string(size) + " and cursor " + std::to_string(cursor) +
                " are inconsistent with capacity " + std::to_string(capacity_));
  size_ = size;
  cursor_ = cursor;
}

void ReplayBuffer::add_one(const float* obs, const float* action, float reward, const float* next_obs, bool terminated,
                           bool truncated, std::int32_t env_index, std::int64_t episode_id,
                           ReplaySource source) {
  const auto r = static_cast<size_t>(cursor_);
  std::copy_n(obs, obs_dim_, obs_.data() + r * obs_dim_);
  std::copy_n(next_obs, obs_dim_, next_obs_.data() + r * obs_dim_);
  std::copy_n(action, act_dim_, action_.data() + r * act_dim_);
  reward_[r] = reward;
  terminated_[r] = terminated;
  truncated_[r] = truncated;
  env_index_[r] = env_index;
  episode_id_[r] = episode_id;
  source_[r] = static_cast<std::uint8_t>(source);
  cursor_ = (cursor_ + 1) % capacity_;
  size_ = std::min(size_ + 1, capacity_);
}

int ReplayBuffer::add(std::span<const float> obs_before, std::span<const float> actions, const Batch& b,
                      std::span<const std::uint8_t> sources, int rows) {
  int stored = 0;
  const int n = rows < 0 ? b.n_env : std::min(rows, b.n_env);
  for (int i = 0; i < n; ++i) {
    // an unsound step is never a training sample
    if (b.unstable[i]) continue;
    const float* next = b.done(i) ? b.final_obs.data() + static_cast<size_t>(i) * obs_dim_
                                  : b.obs.data() + static_cast<size_t>(i) * obs_dim_;
    add_one(obs_before.data() + static_cast<size_t>(i) * obs_dim_, actions.data() + static_cast<size_t>(i) * act_dim_,
            b.reward[i], next, b.terminated[i], b.truncated[i], b.env_id[static_cast<size_t>(i)], b.episode_id[i],
            sources.empty() ? ReplaySource::kPolicy : static_cast<ReplaySource>(sources[static_cast<size_t>(i)]));
    ++stored;
  }
  return stored;
}

void ReplayBuffer::sample(MiniBatch& out) {
  const auto n = static_cast<std::uint64_t>(size_);
  for (int k = 0; k < out.batch_size; ++k) {
    const auto r = static_cast<size_t>(rng_.below(n));
    out.index[k] = static_cast<std::int64_t>(r);
    std::copy_n(obs_.data() + r * obs_dim_, obs_dim_, out.obs.data() + static_cast<size_t>(k) * obs_dim_);
    std::copy_n(next_obs_.data() + r * obs_dim_, obs_dim_, out.next_obs.data() + static_cast<size_t>(k) * obs_dim_);
    std::copy_n(action_.data() + r * act_dim_, act_dim_, out.action.data() + static_cast<size_t>(k) * act_dim_);
    out.reward[k] = reward_[r];
    // time-limit truncation bootstraps; only termination stops it
    out.done[k] = terminated_[r] ? 1.f : 0.f;
  }
}

std::size_t ReplayBuffer::raw_bytes_per_transition(int obs_dim, int act_dim) {
  return sizeof(float) * (2 * static_cast<size_t>(obs_dim) + act_dim + 1) + 3 * sizeof(std::uint8_t) +
         sizeof(std::int32_t) + sizeof(std::int64_t);
}

std::size_t ReplayBuffer::allocated_bytes() const {
  return obs_.capacity() * sizeof(float) + next_obs_.capacity() * sizeof(float) + action_.capacity() * sizeof(float) +
         reward_.capacity() * sizeof(float) + terminated_.capacity() + truncated_.capacity() +
         env_index_.capacity() * sizeof(std::int32_t) + episode_id_.capacity() * sizeof(std::int64_t) + source_.capacity();
}

}  // namespace curio
