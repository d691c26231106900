// The parts of a checkpoint (checkpoint_parts.hpp): what write_checkpoint and read_checkpoint
// (checkpoint.cpp) assemble.
#include "io/files/checkpoint_parts.hpp"

#include <mujoco/mujoco.h>

#include <algorithm>
#include <map>

#include "engine/mujoco_support.hpp"
#include "engine/nn/eigen.hpp"

namespace curio::ckpt {

// ---- small typed writes and checked reads ---------------------------------------------------

void put_i64(h5::Location& f, const std::string& path, std::int64_t v) { f.write<std::int64_t>(path, {&v, 1}, {1}); }
void put_f64(h5::Location& f, const std::string& path, double v) { f.write<double>(path, {&v, 1}, {1}); }
void put_rng(h5::Location& f, const std::string& path, const RngState& s) {
  f.write<std::uint64_t>(path, s.s, {4});
}

std::int64_t get_i64(const h5::Location& f, const std::string& path) { return f.read<std::int64_t>(path, {1})[0]; }
double get_f64(const h5::Location& f, const std::string& path) { return f.read<double>(path, {1})[0]; }
RngState get_rng(const h5::Location& f, const std::string& path) {
  const auto v = f.read<std::uint64_t>(path, {4});
  RngState s;
  std::copy(v.begin(), v.end(), s.s.begin());
  if (s.s[0] == 0 && s.s[1] == 0 && s.s[2] == 0 && s.s[3] == 0)
    throw Error("file " + f.file() + ": random stream /" + path + " is all zeros (not a valid xoshiro256++ state)");
  return s;
}

// ---- the agent's tensors --------------------------------------------------------------------

AgentStateRefs agent_state(Agent& agent) {
  AgentStateRefs refs;
  std::vector<AgentTensor> raw;
  agent.visit({.tensor = [&](const std::string& name, float* d, std::int64_t r, std::int64_t c) { raw.push_back({name, d, r, c}); },
               .counter = [&](const std::string& name, std::int64_t& v) { refs.counters.emplace_back(name, &v); },
               .rng = [&](const std::string& name, RngState& s) { refs.rngs.emplace_back(name, &s); },
               .stats = [&](const std::string& name, double* d, std::int64_t n) { refs.stats.emplace_back(name, d, n); }});
  std::map<std::string, std::vector<const AgentTensor*>> nets;
  for (const auto& t : raw) {
    const auto slash = t.path.find('/');
    if (slash != std::string::npos && t.path.find("_adam/") == std::string::npos)
      nets[t.path.substr(0, t.path.rfind('/'))].push_back(&t);
  }
  std::vector<AgentTensor>& out = refs.tensors;
  for (const auto& t : raw) {
    const auto pos = t.path.find("_adam/");
    const std::string leaf = pos == std::string::npos ? "" : t.path.substr(pos + 6);
    const auto net = pos == std::string::npos ? nets.end() : nets.find(t.path.substr(0, pos));
    if ((leaf == "m" || leaf == "v") && net != nets.end()) {
      const float* base = net->second.front()->data;
      for (const AgentTensor* p : net->second) base = std::min<const float*>(base, p->data);
      // the moments cover the network's parameter vector, alignment padding included (the
      // padding's moments stay zero: its gradient is zero); each tensor maps to its own range
      for (const AgentTensor* p : net->second)
        if (p->data - base + p->rows * p->cols > t.rows * t.cols)
          throw Error("agent state: " + t.path + " (" + std::to_string(t.rows * t.cols) +
                      " values) does not cover tensor " + p->path);
      for (const AgentTensor* p : net->second) {
        const std::string tensor = p->path.substr(p->path.rfind('/') + 1);
        out.push_back({t.path.substr(0, pos) + "_adam/" + (leaf == "m" ? "exp_avg/" : "exp_avg_sq/") + tensor,
                       t.data + (p->data - base), p->rows, p->cols});
      }
    } else {
      out.push_back({leaf == "m" ? t.path.substr(0, pos) + "_adam/exp_avg"
                     : leaf == "v" ? t.path.substr(0, pos) + "_adam/exp_avg_sq"
                                   : t.path,
                     t.data, t.rows, t.cols});
    }
  }
  return refs;
}

Shape tensor_shape(const AgentTensor& t) {
  return t.cols == 1 ? Shape{sz(t.rows)} : Shape{sz(t.rows), sz(t.cols)};
}

// ---- env pools ------------------------------------------------------------------------------

void write_pool(h5::Location& f, const std::string& g, const EnvPool& pool) {
  const int n = pool.n_env();
  std::vector<SlotRecord> rec;
  rec.reserve(static_cast<size_t>(n));
  for (int i = 0; i < n; ++i) rec.push_back(pool.save_slot(i));
  if (const mjModel* m = pool.task().model()) {
    int offset = 0;
    for (const auto& [name, size] : mj_state_layout(m)) {
      if (size > 0) {
        std::vector<double> v(static_cast<size_t>(n) * size);
        for (int i = 0; i < n; ++i)
          std::copy_n(rec[i].mj_state.data() + offset, size, v.data() + static_cast<size_t>(i) * size);
        f.write<double>(g + "/" + name, v, {sz(n), sz(size)});
      }
      offset += size;
    }
  }
  std::vector<double> carry, ret;
  std::vector<std::uint64_t> rng;
  std::vector<std::int32_t> step;
  std::vector<std::int64_t> id;
  for (const auto& r : rec) {
    carry.insert(carry.end(), r.carry.begin(), r.carry.end());
    rng.insert(rng.end(), r.rng.s.begin(), r.rng.s.end());
    step.push_back(r.episode_step);
    ret.push_back(r.episode_return);
    id.push_back(r.episode_id);
  }
  f.write<double>(g + "/carry", carry, {sz(n), sz(kCarryDim)});
  f.write<std::uint64_t>(g + "/rng", rng, {sz(n), 4});
  f.write<std::int32_t>(g + "/episode_step", step, {sz(n)});
  f.write<double>(g + "/episode_return", ret, {sz(n)});
  f.write<std::int64_t>(g + "/episode_id", id, {sz(n)});
  put_i64(f, g + "/unstable_count", pool.unstable_count());
}

// read and check every slot record first, then restore them
void read_pool(const h5::Location& f, const std::string& g, EnvPool& pool, int max_episode_steps) {
  const int n = pool.n_env();
  std::vector<SlotRecord> rec(static_cast<size_t>(n));
  if (const mjModel* m = pool.task().model()) {
    const int total = mj_state_size(m);
    for (auto& r : rec) r.mj_state.assign(static_cast<size_t>(total), 0.0);
    int offset = 0;
    for (const auto& [name, size] : mj_state_layout(m)) {
      if (size > 0) {
        const auto v = f.read<double>(g + "/" + name, {sz(n), sz(size)});
        require_finite<double>(f.file(), g + "/" + name, v);
        for (int i = 0; i < n; ++i)
          std::copy_n(v.data() + static_cast<size_t>(i) * size, size, rec[i].mj_state.data() + offset);
      }
      offset += size;
    }
  }
  const auto carry = f.read<double>(g + "/carry", {sz(n), sz(kCarryDim)});
  const auto rng = f.read<std::uint64_t>(g + "/rng", {sz(n), 4});
  const auto step = f.read<std::int32_t>(g + "/episode_step", {sz(n)});
  const auto ret = f.read<double>(g + "/episode_return", {sz(n)});
  const auto id = f.read<std::int64_t>(g + "/episode_id", {sz(n)});
  require_finite<double>(f.file(), g + "/carry", carry);
  require_finite<double>(f.file(), g + "/episode_return", ret);
  for (int i = 0; i < n; ++i) {
    SlotRecord& r = rec[static_cast<size_t>(i)];
    std::copy_n(carry.data() + static_cast<size_t>(i) * kCarryDim, kCarryDim, r.carry.begin());
    std::copy_n(rng.data() + static_cast<size_t>(i) * 4, 4, r.rng.s.begin());
    r.episode_step = step[static_cast<size_t>(i)];
    r.episode_return = ret[static_cast<size_t>(i)];
    r.episode_id = id[static_cast<size_t>(i)];
    if (r.episode_step < 0 || (max_episode_steps > 0 && r.episode_step >= max_episode_steps) || r.episode_id < -1)
      throw Error("file " + f.file() + ": env " + std::to_string(i) + " of /" + g + " has episode step " +
                  std::to_string(r.episode_step) + " (time limit " + std::to_string(max_episode_steps) +
                  ") or episode id " + std::to_string(r.episode_id) + " out of range");
  }
  const std::int64_t unstable = get_i64(f, g + "/unstable_count");
  if (unstable < 0) throw Error("file " + f.file() + ": /" + g + "/unstable_count is negative");
  for (int i = 0; i < n; ++i) pool.load_slot(i, rec[static_cast<size_t>(i)]);
  pool.set_unstable_count(unstable);
}

// ---- the replay buffer ----------------------------------------------------------------------

void write_replay(h5::Location& f, const std::string& g, const ReplayBuffer& rb) {
  const Size n = sz(rb.size());
  const Size od = sz(rb.obs_dim()), ad = sz(rb.act_dim());
  f.write<float>(g + "/observations", rb.obs().first(n * od), {n, od});
  f.write<float>(g + "/actions", rb.action().first(n * ad), {n, ad});
  f.write<float>(g + "/rewards", rb.reward().first(n), {n});
  f.write<float>(g + "/next_observations", rb.next_obs().first(n * od), {n, od});
  f.write_bool(g + "/terminals", rb.terminated().first(n), {n});
  f.write_bool(g + "/timeouts", rb.truncated().first(n), {n});
  f.write<std::int32_t>(g + "/env_index", rb.env_index().first(n), {n});
  f.write<std::int64_t>(g + "/episode_id", rb.episode_id().first(n), {n});
  f.write<std::uint8_t>(g + "/source", rb.source().first(n), {n});
  put_i64(f, g + "/size", rb.size());
  put_i64(f, g + "/cursor", rb.cursor());
  put_i64(f, g + "/capacity", rb.capacity());
}

namespace {

template <class T>
void read_rows_into(const h5::Location& f, const std::string& path, h5::Dtype dtype, const Shape& shape, T* out) {
  h5::Dataset ds = f.open_dataset(path);
  ds.check(dtype, shape);
  if (shape[0] > 0) ds.read_rows_raw(0, shape[0], dtype, out);
}

}  // namespace

void read_replay(const h5::Location& f, const std::string& g, ReplayBuffer& rb, int n_env) {
  const std::int64_t capacity = get_i64(f, g + "/capacity");
  if (capacity != rb.capacity())
    throw Error("file " + f.file() + ": replay capacity " + std::to_string(capacity) + ", the run's configuration says " +
                std::to_string(rb.capacity()));
  const std::int64_t size = get_i64(f, g + "/size"), cursor = get_i64(f, g + "/cursor");
  if (size < 0 || size > capacity || cursor < 0 || cursor >= capacity || (size < capacity && cursor != size))
    throw Error("file " + f.file() + ": replay size " + std::to_string(size) + " / cursor " + std::to_string(cursor) +
                " are inconsistent with capacity " + std::to_string(capacity));
  const Size n = sz(size), od = sz(rb.obs_dim()), ad = sz(rb.act_dim());
  auto m = rb.mutable_fields();
  read_rows_into(f, g + "/observations", h5::Dtype::kFloat32, {n, od}, m.obs.data());
  read_rows_into(f, g + "/actions", h5::Dtype::kFloat32, {n, ad}, m.action.data());
  read_rows_into(f, g + "/rewards", h5::Dtype::kFloat32, {n}, m.reward.data());
  read_rows_into(f, g + "/next_observations", h5::Dtype::kFloat32, {n, od}, m.next_obs.data());
  read_rows_into(f, g + "/terminals", h5::Dtype::kBool, {n}, m.terminated.data());
  read_rows_into(f, g + "/timeouts", h5::Dtype::kBool, {n}, m.truncated.data());
  read_rows_into(f, g + "/env_index", h5::Dtype::kInt32, {n}, m.env_index.data());
  read_rows_into(f, g + "/episode_id", h5::Dtype::kInt64, {n}, m.episode_id.data());
  // which policy acted: recorded since CAE; older checkpoints say kUnknown
  if (f.exists(g + "/source"))
    read_rows_into(f, g + "/source", h5::Dtype::kUint8, {n}, m.source.data());
  else
    std::fill_n(m.source.data(), n, static_cast<std::uint8_t>(ReplaySource::kUnknown));
  for (Size i = 0; i < n; ++i) {
    if (m.terminated[i] > 1 || m.truncated[i] > 1 || m.env_index[i] < 0 || m.env_index[i] >= n_env)
      throw Error("file " + f.file() + ": replay row " + std::to_string(i) + " has an invalid flag or env index");
    if (m.source[i] > static_cast<std::uint8_t>(ReplaySource::kRandom) &&
        m.source[i] != static_cast<std::uint8_t>(ReplaySource::kUnknown))
      throw Error("file " + f.file() + ": replay row " + std::to_string(i) + " has source code " +
                  std::to_string(m.source[i]) + " (known: " + replay_source_codes() + ")");
  }
  require_finite<float>(f.file(), g + "/observations", m.obs.first(n * od));
  require_finite<float>(f.file(), g + "/actions", m.action.first(n * ad));
  require_finite<float>(f.file(), g + "/rewards", m.reward.first(n));
  require_finite<float>(f.file(), g + "/next_observations", m.next_obs.first(n * od));
  rb.set_extent(size, cursor);
}

// ---- probe ----------------------------------------------------------------------------------

std::vector<float> probe_obs(int obs_dim) {
  Rng r(0x70726f6265ULL, StreamPurpose::kEval, 7);
  std::vector<float> o(static_cast<size_t>(kProbeRows) * obs_dim);
  for (auto& x : o) x = static_cast<float>(r.normal());
  return o;
}

// the actions of every policy the agent acts with on the probe observations: the deterministic
// target policy, then the exploring one (SAC's sample, TD3's noise, OAC's shift, ...) with noise
// from a fixed stream; a restored agent must reproduce both bit for bit
std::vector<float> probe_action(Agent& agent, const std::vector<float>& obs, int act_dim, bool explore) {
  std::vector<float> a(static_cast<size_t>(kProbeRows) * act_dim);
  Rng noise(0x70726f6265ULL, StreamPurpose::kEval, 8);
  agent.act(obs, kProbeRows, explore, noise, a);
  return a;
}

// ---- curves ---------------------------------------------------------------------------------

void write_curves(h5::Location& f, const std::vector<LogRow>& rows) {
  h5::Group g = f.create_group("curves");
  std::vector<std::string> metrics;
  if (!rows.empty())
    for (const auto& [k, v] : rows.front().values) metrics.push_back(k);
  g.write_string_list_attr("metrics", metrics);
  std::vector<std::int64_t> steps;
  for (const auto& r : rows) steps.push_back(r.step);
  f.write<std::int64_t>("curves/global_step", steps, {sz(static_cast<std::int64_t>(rows.size()))});
  for (size_t k = 0; k < metrics.size(); ++k) {
    std::vector<double> v;
    for (const auto& r : rows) {
      if (r.values.size() != metrics.size() || r.values[k].first != metrics[k])
        throw Error("checkpoint: learning-curve rows do not all have the same columns");
      v.push_back(r.values[k].second);
    }
    f.write<double>("curves/" + metrics[k], v, {sz(static_cast<std::int64_t>(rows.size()))});
  }
  // the visitation histogram at each row, when the run keeps one
  if (!rows.empty() && !rows.front().visitation.empty()) {
    const std::size_t cells = rows.front().visitation.size();
    std::vector<std::int64_t> grid;
    grid.reserve(rows.size() * cells);
    for (const auto& r : rows) {
      if (r.visitation.size() != cells) throw Error("checkpoint: learning-curve rows hold visitation grids of unequal size");
      grid.insert(grid.end(), r.visitation.begin(), r.visitation.end());
    }
    f.write<std::int64_t>("curves/visitation", grid, {sz(static_cast<std::int64_t>(rows.size())), sz(static_cast<std::int64_t>(cells))});
  }
}

std::vector<LogRow> read_curves_rows(const h5::File& f) {
  const h5::Group g = f.open_group("curves");
  const auto metrics = g.read_string_list_attr("metrics");
  const auto steps = f.read<std::int64_t>("curves/global_step");
  std::vector<LogRow> rows(steps.size());
  for (size_t i = 0; i < steps.size(); ++i) rows[i].step = steps[i];
  for (const auto& name : metrics) {
    const auto v = f.read<double>("curves/" + name, {sz(static_cast<std::int64_t>(steps.size()))});
    for (size_t i = 0; i < steps.size(); ++i) rows[i].values.emplace_back(name, v[i]);
  }
  if (f.exists("curves/visitation")) {
    const h5::Dataset ds = f.open_dataset("curves/visitation");
    ds.check(h5::Dtype::kInt64, {sz(static_cast<std::int64_t>(steps.size())), h5::kAnyDim});
    const auto grid = ds.read_all<std::int64_t>();
    const std::size_t cells = steps.empty() ? 0 : grid.size() / steps.size();
    for (size_t i = 0; i < steps.size(); ++i)
      rows[i].visitation.assign(grid.begin() + static_cast<std::ptrdiff_t>(i * cells),
                                grid.begin() + static_cast<std::ptrdiff_t>((i + 1) * cells));
  }
  return rows;
}

}  // namespace curio::ckpt
