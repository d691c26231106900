// The one declaration of a checkpoint's /state (checkpoint_state.hpp): the walk, and the write and
// the checked read of every entry it yields.
#include "io/files/checkpoint_state.hpp"

#include <mujoco/mujoco.h>

#include <algorithm>
#include <cmath>

#include "engine/mujoco_support.hpp"
#include "engine/nn/eigen.hpp"

namespace curio::ckpt {

namespace {

using Fn = std::function<void(StateEntry&)>;

void emit(const Fn& f, std::string path, h5::Dtype dtype, h5::Shape shape, void* data, Check check = Check::kNone) {
  StateEntry e{std::move(path), dtype, std::move(shape), data};
  e.check = check;
  f(e);
}

// a variable-length 1-D entry staged in v
template <class T>
void emit_vector(const Fn& f, std::string path, std::vector<T>& v, Check check) {
  StateEntry e{std::move(path), h5::dtype_of<T>(), {sz(static_cast<std::int64_t>(v.size()))}, v.data()};
  e.resize = [&v](h5::Size n) -> void* {
    v.resize(n);
    return v.data();
  };
  e.check = check;
  f(e);
}

void emit_rng(const Fn& f, std::string path, RngState& s) {
  emit(f, std::move(path), h5::Dtype::kUint64, {4}, s.s.data(), Check::kRng);
}

// the entry's checks on its values (n of them)
void check_values(const std::string& file, const StateEntry& e, h5::Size n) {
  const std::string where = "/state/" + e.path;
  if (e.check == Check::kFinite) {
    const auto finite = [&](auto* v) {
      for (h5::Size i = 0; i < n; ++i)
        if (!std::isfinite(v[i])) throw Error("file " + file + ": dataset " + where + " holds a non-finite value");
    };
    if (e.dtype == h5::Dtype::kFloat32) finite(static_cast<const float*>(e.data));
    if (e.dtype == h5::Dtype::kFloat64) finite(static_cast<const double*>(e.data));
  } else if (e.check == Check::kRng) {
    const auto* w = static_cast<const std::uint64_t*>(e.data);
    if (w[0] == 0 && w[1] == 0 && w[2] == 0 && w[3] == 0)
      throw Error("file " + file + ": random stream " + where + " is all zeros (not a valid xoshiro256++ state)");
  }
}

h5::Size element_count(const h5::Shape& shape) {
  h5::Size n = 1;
  for (h5::Size d : shape) n *= d;
  return n;
}

}  // namespace

// ---- the staging --------------------------------------------------------------------------

CheckpointState::CheckpointState(Trainer& t, std::string file) : t_(t), file_(std::move(file)), agent_(agent_state(t.agent())) {
  tensors_.resize(agent_.tensors.size());
  for (size_t k = 0; k < tensors_.size(); ++k)
    tensors_[k].resize(static_cast<size_t>(agent_.tensors[k].rows * agent_.tensors[k].cols));
  counters_.resize(agent_.counters.size());
  rngs_.resize(agent_.rngs.size());
  stats_.resize(agent_.stats.size());
  for (size_t k = 0; k < stats_.size(); ++k) stats_[k].resize(static_cast<size_t>(std::get<2>(agent_.stats[k])));
  const int n_env = t.config().n_env;
  loop_.obs.resize(static_cast<size_t>(n_env) * t.task_info().obs_dim);
  if (t.visitation().enabled()) {
    const int bins = t.visitation().config().bins;
    loop_.visitation.counts.resize(static_cast<size_t>(bins) * bins);
  }
  for (auto [pool, p] : {std::pair<EnvPool*, PoolStage*>{&t.pool(), &train_}, {&t.eval_pool(), &eval_}}) {
    const int n = pool->n_env();
    if (const mjModel* m = pool->task().model())
      for (const auto& [name, size] : mj_state_layout(m)) p->mj.emplace_back(static_cast<size_t>(n) * size);
    p->carry.resize(static_cast<size_t>(n) * kCarryDim);
    p->episode_return.resize(static_cast<size_t>(n));
    p->rng.resize(static_cast<size_t>(n) * 4);
    p->episode_step.resize(static_cast<size_t>(n));
    p->episode_id.resize(static_cast<size_t>(n));
  }
}

void CheckpointState::PoolStage::capture(const EnvPool& pool) {
  const int n = pool.n_env();
  for (int i = 0; i < n; ++i) {
    const SlotRecord r = pool.save_slot(i);
    if (const mjModel* m = pool.task().model()) {
      int offset = 0, field = 0;
      for (const auto& [name, size] : mj_state_layout(m)) {
        std::copy_n(r.mj_state.data() + offset, size, mj[static_cast<size_t>(field++)].data() + static_cast<size_t>(i) * size);
        offset += size;
      }
    }
    std::copy(r.carry.begin(), r.carry.end(), carry.begin() + static_cast<std::ptrdiff_t>(i) * kCarryDim);
    std::copy(r.rng.s.begin(), r.rng.s.end(), rng.begin() + static_cast<std::ptrdiff_t>(i) * 4);
    episode_step[static_cast<size_t>(i)] = r.episode_step;
    episode_return[static_cast<size_t>(i)] = r.episode_return;
    episode_id[static_cast<size_t>(i)] = r.episode_id;
  }
  unstable = pool.unstable_count();
}

void CheckpointState::PoolStage::check(const std::string& file, const std::string& group, int max_episode_steps) const {
  for (size_t i = 0; i < episode_step.size(); ++i)
    if (episode_step[i] < 0 || (max_episode_steps > 0 && episode_step[i] >= max_episode_steps) || episode_id[i] < -1)
      throw Error("file " + file + ": env " + std::to_string(i) + " of /" + group + " has episode step " +
                  std::to_string(episode_step[i]) + " (time limit " + std::to_string(max_episode_steps) +
                  ") or episode id " + std::to_string(episode_id[i]) + " out of range");
  if (unstable < 0) throw Error("file " + file + ": /" + group + "/unstable_count is negative");
}

void CheckpointState::PoolStage::apply(EnvPool& pool) const {
  const int n = pool.n_env();
  const mjModel* m = pool.task().model();
  for (int i = 0; i < n; ++i) {
    SlotRecord r;
    if (m) {
      r.mj_state.assign(static_cast<size_t>(mj_state_size(m)), 0.0);
      int offset = 0, field = 0;
      for (const auto& [name, size] : mj_state_layout(m)) {
        std::copy_n(mj[static_cast<size_t>(field++)].data() + static_cast<size_t>(i) * size, size, r.mj_state.data() + offset);
        offset += size;
      }
    }
    std::copy_n(carry.begin() + static_cast<std::ptrdiff_t>(i) * kCarryDim, kCarryDim, r.carry.begin());
    std::copy_n(rng.begin() + static_cast<std::ptrdiff_t>(i) * 4, 4, r.rng.s.begin());
    r.episode_step = episode_step[static_cast<size_t>(i)];
    r.episode_return = episode_return[static_cast<size_t>(i)];
    r.episode_id = episode_id[static_cast<size_t>(i)];
    pool.load_slot(i, r);
  }
  pool.set_unstable_count(unstable);
}

void CheckpointState::capture() {
  loop_ = t_.loop_state();
  has_eval_ = loop_.has_eval ? 1 : 0;
  replay_rng_ = t_.replay().rng().state();
  train_.capture(t_.pool());
  eval_.capture(t_.eval_pool());
  const ReplayBuffer& rb = t_.replay();
  replay_size_ = rb.size();
  replay_cursor_ = rb.cursor();
  replay_capacity_ = rb.capacity();
  for (size_t k = 0; k < agent_.tensors.size(); ++k) {
    const AgentTensor& a = agent_.tensors[k];
    nn::copy_to_row_major(nn::TensorRef<float>{a.data, a.rows, a.cols}, tensors_[k].data());
  }
  for (size_t k = 0; k < counters_.size(); ++k) counters_[k] = *agent_.counters[k].second;
  for (size_t k = 0; k < rngs_.size(); ++k) rngs_[k] = *agent_.rngs[k].second;
  for (size_t k = 0; k < stats_.size(); ++k) {
    const auto& [name, d, n] = agent_.stats[k];
    std::copy_n(d, n, stats_[k].begin());
  }
}

// ---- the walk -----------------------------------------------------------------------------

void CheckpointState::walk(const Fn& f) {
  walk_loop(f);
  walk_pool("env/train", t_.pool(), train_, f);
  walk_pool("env/eval", t_.eval_pool(), eval_, f);
  walk_agent(f);
  walk_replay(f);  // last: its rows are read straight into place once everything else checked out
}

void CheckpointState::walk_loop(const Fn& f) {
  const Size n_env = sz(t_.config().n_env), obs_dim = sz(t_.task_info().obs_dim);
  emit(f, "loop/env_steps", h5::Dtype::kInt64, {1}, &loop_.env_steps);
  emit(f, "loop/episodes", h5::Dtype::kInt64, {1}, &loop_.episodes);
  emit(f, "loop/next_log", h5::Dtype::kInt64, {1}, &loop_.next_log);
  emit(f, "loop/next_eval", h5::Dtype::kInt64, {1}, &loop_.next_eval);
  emit(f, "loop/has_eval", h5::Dtype::kInt64, {1}, &has_eval_);
  emit(f, "loop/updates_owed", h5::Dtype::kFloat64, {1}, &loop_.updates_owed);
  emit(f, "loop/obs", h5::Dtype::kFloat32, {n_env, obs_dim}, loop_.obs.data(), Check::kFinite);
  emit_vector(f, "loop/recent_returns", loop_.recent_returns, Check::kNone);
  emit_vector(f, "loop/recent_lengths", loop_.recent_lengths, Check::kNone);
  if (has_eval_ != 0) {
    loop_.last_eval.returns.resize(static_cast<size_t>(t_.config().eval_episodes));
    emit(f, "loop/last_eval_returns", h5::Dtype::kFloat64, {loop_.last_eval.returns.size()}, loop_.last_eval.returns.data());
  }
  if (t_.visitation().enabled()) {
    const Size bins = sz(t_.visitation().config().bins);
    emit(f, "loop/visitation/counts", h5::Dtype::kInt64, {bins, bins}, loop_.visitation.counts.data());
    emit(f, "loop/visitation/outside", h5::Dtype::kInt64, {1}, &loop_.visitation.outside);
    emit(f, "loop/visitation/max_x", h5::Dtype::kFloat64, {1}, &loop_.visitation.max_x);
    emit(f, "loop/visitation/first_goal_step", h5::Dtype::kInt64, {1}, &loop_.visitation.first_goal_step);
  }
  emit_rng(f, "rng/sampler", loop_.sampler);
  emit_rng(f, "rng/learner", loop_.learner);
  emit_rng(f, "rng/eval", loop_.eval);
  emit_rng(f, "rng/replay", replay_rng_);
}

void CheckpointState::walk_pool(const std::string& group, EnvPool& pool, PoolStage& p, const Fn& f) {
  const Size n = sz(pool.n_env());
  if (const mjModel* m = pool.task().model()) {
    size_t field = 0;
    for (const auto& [name, size] : mj_state_layout(m)) {
      auto& v = p.mj[field++];
      if (size > 0) emit(f, group + "/" + name, h5::Dtype::kFloat64, {n, sz(size)}, v.data(), Check::kFinite);
    }
  }
  emit(f, group + "/carry", h5::Dtype::kFloat64, {n, sz(kCarryDim)}, p.carry.data(), Check::kFinite);
  emit(f, group + "/rng", h5::Dtype::kUint64, {n, 4}, p.rng.data());
  emit(f, group + "/episode_step", h5::Dtype::kInt32, {n}, p.episode_step.data());
  emit(f, group + "/episode_return", h5::Dtype::kFloat64, {n}, p.episode_return.data(), Check::kFinite);
  emit(f, group + "/episode_id", h5::Dtype::kInt64, {n}, p.episode_id.data());
  StateEntry unstable{group + "/unstable_count", h5::Dtype::kInt64, {1}, &p.unstable};
  unstable.then = [this, group, &p] { p.check(file_, "state/" + group, t_.task_info().max_episode_steps); };
  f(unstable);
}

void CheckpointState::walk_agent(const Fn& f) {
  // networks (out, in) row-major, Adam moments per tensor under torch's names, counters, streams,
  // statistics
  for (size_t k = 0; k < agent_.tensors.size(); ++k) {
    const AgentTensor& a = agent_.tensors[k];
    StateEntry e{"agent/" + a.path, h5::Dtype::kFloat32, tensor_shape(a), tensors_[k].data()};
    e.check = Check::kFinite;
    if (a.path.find("exp_avg_sq") != std::string::npos)
      e.then = [this, k, path = e.path] {
        for (float x : tensors_[k])
          if (x < 0) throw Error("file " + file_ + ": dataset /state/" + path + " holds a negative second moment");
      };
    f(e);
  }
  for (size_t k = 0; k < counters_.size(); ++k) {
    StateEntry e{"agent/" + agent_.counters[k].first, h5::Dtype::kInt64, {1}, &counters_[k]};
    e.then = [this, k] {
      if (counters_[k] < 0) throw Error("file " + file_ + ": /state/agent/" + agent_.counters[k].first + " is negative");
    };
    f(e);
  }
  for (size_t k = 0; k < rngs_.size(); ++k) emit_rng(f, "agent/" + agent_.rngs[k].first, rngs_[k]);
  for (size_t k = 0; k < stats_.size(); ++k)
    emit(f, "agent/" + std::get<0>(agent_.stats[k]), h5::Dtype::kFloat64, {stats_[k].size()}, stats_[k].data(),
         Check::kFinite);
}

void CheckpointState::walk_replay(const Fn& f) {
  ReplayBuffer& rb = t_.replay();
  StateEntry capacity{"replay/capacity", h5::Dtype::kInt64, {1}, &replay_capacity_};
  capacity.then = [this, &rb] {
    if (replay_capacity_ != rb.capacity())
      throw Error("file " + file_ + ": replay capacity " + std::to_string(replay_capacity_) +
                  ", the run's configuration says " + std::to_string(rb.capacity()));
  };
  f(capacity);
  emit(f, "replay/size", h5::Dtype::kInt64, {1}, &replay_size_);
  StateEntry cursor{"replay/cursor", h5::Dtype::kInt64, {1}, &replay_cursor_};
  cursor.then = [this] {
    const std::int64_t size = replay_size_, c = replay_cursor_, cap = replay_capacity_;
    if (size < 0 || size > cap || c < 0 || c >= cap || (size < cap && c != size))
      throw Error("file " + file_ + ": replay size " + std::to_string(size) + " / cursor " + std::to_string(c) +
                  " are inconsistent with capacity " + std::to_string(cap));
  };
  f(cursor);
  // the rows [0, size) in ring order, in place
  const Size n = sz(replay_size_), od = sz(rb.obs_dim()), ad = sz(rb.act_dim());
  auto m = rb.mutable_fields();
  emit(f, "replay/observations", h5::Dtype::kFloat32, {n, od}, m.obs.data(), Check::kFinite);
  emit(f, "replay/actions", h5::Dtype::kFloat32, {n, ad}, m.action.data(), Check::kFinite);
  emit(f, "replay/rewards", h5::Dtype::kFloat32, {n}, m.reward.data(), Check::kFinite);
  emit(f, "replay/next_observations", h5::Dtype::kFloat32, {n, od}, m.next_obs.data(), Check::kFinite);
  emit(f, "replay/terminals", h5::Dtype::kBool, {n}, m.terminated.data());
  emit(f, "replay/timeouts", h5::Dtype::kBool, {n}, m.truncated.data());
  emit(f, "replay/env_index", h5::Dtype::kInt32, {n}, m.env_index.data());
  emit(f, "replay/episode_id", h5::Dtype::kInt64, {n}, m.episode_id.data());
  // which policy acted: recorded since CAE; older checkpoints say kUnknown
  StateEntry source{"replay/source", h5::Dtype::kUint8, {n}, m.source.data()};
  source.if_absent = [m, n] { std::fill_n(m.source.data(), n, static_cast<std::uint8_t>(ReplaySource::kUnknown)); };
  source.then = [this] { check_replay_rows(); };
  f(source);
}

void CheckpointState::check_replay_rows() const {
  ReplayBuffer& rb = t_.replay();
  auto m = rb.mutable_fields();
  const int n_env = t_.config().n_env;
  for (std::int64_t i = 0; i < replay_size_; ++i) {
    const auto r = static_cast<size_t>(i);
    if (m.terminated[r] > 1 || m.truncated[r] > 1 || m.env_index[r] < 0 || m.env_index[r] >= n_env)
      throw Error("file " + file_ + ": replay row " + std::to_string(i) + " has an invalid flag or env index");
    if (m.source[r] > static_cast<std::uint8_t>(ReplaySource::kRandom) &&
        m.source[r] != static_cast<std::uint8_t>(ReplaySource::kUnknown))
      throw Error("file " + file_ + ": replay row " + std::to_string(i) + " has source code " + std::to_string(m.source[r]) +
                  " (known: " + replay_source_codes() + ")");
  }
}

void CheckpointState::apply() {
  loop_.has_eval = has_eval_ != 0;
  if (loop_.has_eval) loop_.last_eval = summarize_returns(loop_.last_eval.returns);
  train_.apply(t_.pool());
  eval_.apply(t_.eval_pool());
  t_.replay().set_extent(replay_size_, replay_cursor_);
  t_.replay().rng().set_state(replay_rng_);
  for (size_t k = 0; k < agent_.tensors.size(); ++k) {
    const AgentTensor& a = agent_.tensors[k];
    nn::copy_from_row_major(tensors_[k].data(), nn::TensorRef<float>{a.data, a.rows, a.cols});
  }
  for (size_t k = 0; k < counters_.size(); ++k) *agent_.counters[k].second = counters_[k];
  for (size_t k = 0; k < rngs_.size(); ++k) *agent_.rngs[k].second = rngs_[k];
  for (size_t k = 0; k < stats_.size(); ++k) std::copy(stats_[k].begin(), stats_[k].end(), std::get<1>(agent_.stats[k]));
  t_.set_loop_state(loop_);
}

// ---- write and read -----------------------------------------------------------------------

void write_state(h5::File& f, CheckpointState& s) {
  s.walk([&](StateEntry& e) {
    const std::string path = "state/" + e.path;
    const h5::Size n = element_count(e.shape);
    if (e.dtype == h5::Dtype::kBool) {
      (void)f.write_bool(path, {static_cast<const std::uint8_t*>(e.data), n}, e.shape);
      return;
    }
    h5::Dataset ds = f.create_dataset(path, e.dtype, e.shape);
    if (n > 0) ds.write_all_raw(n, e.dtype, e.data);
  });
}

void read_state(const h5::File& f, CheckpointState& s) {
  s.walk([&](StateEntry& e) {
    const std::string path = "state/" + e.path;
    if (e.if_absent && !f.exists(path)) {
      e.if_absent();
      if (e.then) e.then();
      return;
    }
    const h5::Dataset ds = f.open_dataset(path);
    h5::Shape want = e.shape;
    if (e.resize) want[0] = h5::kAnyDim;
    ds.check(e.dtype, want);
    const h5::Shape have = ds.shape();
    if (e.resize) e.data = e.resize(have.empty() ? 1 : have[0]);
    const h5::Size n = element_count(have);
    if (n > 0) ds.read_all_raw(e.dtype, e.data);
    check_values(f.file(), e, n);
    if (e.then) e.then();
  });
  s.apply();
}

}  // namespace curio::ckpt
