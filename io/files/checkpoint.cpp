#include "io/files/checkpoint.hpp"

#include <fcntl.h>
#include <mujoco/mujoco.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <map>
#include <set>
#include <tuple>

#include "engine/error.hpp"
#include "engine/mujoco_support.hpp"
#include "engine/nn/eigen.hpp"
#include "io/files/atomic_file.hpp"
#include "io/files/checksum.hpp"
#include "io/config/config.hpp"
#include "io/files/hdf5.hpp"
#include "io/config/train_config.hpp"

namespace curio {
namespace {

namespace fs = std::filesystem;
using h5::Shape;
using h5::Size;

constexpr int kProbeRows = 8;
constexpr const char* kFormat = "curio.checkpoint";

Size sz(std::int64_t v) { return static_cast<Size>(v); }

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

template <class T>
void require_finite(const std::string& file, const std::string& path, std::span<const T> v) {
  for (const T x : v)
    if (!std::isfinite(x)) throw Error("file " + file + ": dataset /" + path + " holds a non-finite value");
}

// ---- the agent's tensors --------------------------------------------------------------------

// one tensor of the agent as the file names it: column-major (rows x cols) in memory, row-major
// (rows, cols) in the file, or 1-D (rows,) when cols == 1
struct AgentTensor {
  std::string path;  // below /state/agent
  float* data;
  std::int64_t rows, cols;
};

// the agent's state as the file holds it: tensors (Adam's flat moment vectors split per tensor of
// their network under torch's names: <net>_adam/m -> <net>_adam/exp_avg/<tensor>, v ->
// exp_avg_sq), int64 counters, RNG streams and double statistics
struct AgentStateRefs {
  std::vector<AgentTensor> tensors;
  std::vector<std::pair<std::string, std::int64_t*>> counters;
  std::vector<std::pair<std::string, RngState*>> rngs;
  std::vector<std::tuple<std::string, double*, std::int64_t>> stats;
};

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

template <class T>
void read_rows_into(const h5::Location& f, const std::string& path, h5::Dtype dtype, const Shape& shape, T* out) {
  h5::Dataset ds = f.open_dataset(path);
  ds.check(dtype, shape);
  if (shape[0] > 0) ds.read_rows_raw(0, shape[0], dtype, out);
}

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

int g_checkpoints_written = 0;

// walk /state in name order, feeding each dataset's path, dtype, shape and bytes to the hash
void digest_group(const h5::File& f, const std::string& path, Sha256& h) {
  for (const std::string& name : f.list(path)) {
    const std::string child = path + "/" + name;
    if (f.is_group(child)) {
      digest_group(f, child, h);
      continue;
    }
    const h5::Dataset ds = f.open_dataset(child);
    const h5::Dtype dt = ds.dtype();
    const std::string head = child + "|" + std::string(h5::dtype_name(dt)) + "|" + h5::shape_text(ds.shape()) + "|";
    h.update(head.data(), head.size());
    std::vector<unsigned char> buf(ds.element_count() * h5::dtype_size(dt));
    if (!buf.empty()) ds.read_all_raw(dt, buf.data());
    h.update(buf.data(), buf.size());
  }
}

}  // namespace

void maybe_fault(const char* point) {
  const char* spec = std::getenv("CURIO_FAULT");
  if (!spec) return;
  const std::string s(spec);
  const auto colon = s.find(':');
  if (colon == std::string::npos || s.substr(0, colon) != point) return;
  if (std::atoi(s.c_str() + colon + 1) == g_checkpoints_written) std::raise(SIGKILL);
}

void write_checkpoint(const std::string& path, Trainer& t, const std::string& config_text, const std::vector<LogRow>& rows) {
  // the asynchronous pool's envs in flight (or stepped and not yet taken) belong to no saved state
  if (t.in_flight() > 0)
    throw Error("checkpoint " + path + ": " + std::to_string(t.in_flight()) +
                " envs of the asynchronous pool are still being stepped asynchronously (Trainer::drain() first)");
  ++g_checkpoints_written;
  const std::string tmp = path + ".tmp." + std::to_string(::getpid());
  const TaskInfo& ti = t.task_info();
  Agent& agent = t.agent();
  try {
    h5::FileOptions fo;
    fo.userblock = kSealBytes;
    fo.scratch = true;  // removed below when writing fails
    h5::File f = h5::File::create(tmp, fo);
    h5::RootStamp stamp;
    stamp.format = kFormat;
    stamp.schema_version = kCheckpointSchemaVersion;
    stamp.mujoco_version = std::to_string(mj_version());
    stamp.config = config_text;
    h5::stamp_root(f, stamp);
    f.write_string_attr("env", t.task_info().id);
    f.write_string_attr("algo", agent.algo());
    f.write_int_attr("env_steps", t.env_steps());

    // the loop
    const LoopState ls = t.loop_state();
    put_i64(f, "state/loop/env_steps", ls.env_steps);
    put_i64(f, "state/loop/episodes", ls.episodes);
    put_i64(f, "state/loop/next_log", ls.next_log);
    put_i64(f, "state/loop/next_eval", ls.next_eval);
    put_i64(f, "state/loop/has_eval", ls.has_eval ? 1 : 0);
    put_f64(f, "state/loop/updates_owed", ls.updates_owed);
    f.write<float>("state/loop/obs", ls.obs, {sz(t.config().n_env), sz(ti.obs_dim)});
    f.write<double>("state/loop/recent_returns", ls.recent_returns, {ls.recent_returns.size()});
    f.write<double>("state/loop/recent_lengths", ls.recent_lengths, {ls.recent_lengths.size()});
    if (ls.has_eval) f.write<double>("state/loop/last_eval_returns", ls.last_eval.returns, {ls.last_eval.returns.size()});
    if (t.visitation().enabled()) {
      const int bins = t.visitation().config().bins;
      f.write<std::int64_t>("state/loop/visitation/counts", ls.visitation.counts, {sz(bins), sz(bins)});
      put_i64(f, "state/loop/visitation/outside", ls.visitation.outside);
      put_f64(f, "state/loop/visitation/max_x", ls.visitation.max_x);
      put_i64(f, "state/loop/visitation/first_goal_step", ls.visitation.first_goal_step);
    }
    put_rng(f, "state/rng/sampler", ls.sampler);
    put_rng(f, "state/rng/learner", ls.learner);
    put_rng(f, "state/rng/eval", ls.eval);
    put_rng(f, "state/rng/replay", t.replay().rng().state());

    // the pools and the replay
    write_pool(f, "state/env/train", t.pool());
    write_pool(f, "state/env/eval", t.eval_pool());
    write_replay(f, "state/replay", t.replay());
    maybe_fault("kill-in-checkpoint");

    // the agent: networks (out, in) row-major, Adam moments per tensor, counters, streams, statistics
    const AgentStateRefs st = agent_state(agent);
    std::vector<float> row_major;
    for (const AgentTensor& a : st.tensors) {
      row_major.resize(static_cast<size_t>(a.rows * a.cols));
      nn::copy_to_row_major(nn::TensorRef<float>{a.data, a.rows, a.cols}, row_major.data());
      f.write<float>("state/agent/" + a.path, row_major, tensor_shape(a));
    }
    for (const auto& [name, v] : st.counters) put_i64(f, "state/agent/" + name, *v);
    for (const auto& [name, r] : st.rngs) put_rng(f, "state/agent/" + name, *r);
    for (const auto& [name, d, n] : st.stats) f.write<double>("state/agent/" + name, {d, sz(n)}, {sz(n)});

    // probe, curves, wall time
    const auto pobs = probe_obs(ti.obs_dim);
    f.write<float>("probe/obs", pobs, {kProbeRows, sz(ti.obs_dim)});
    f.write<float>("probe/action", probe_action(agent, pobs, ti.act_dim, false), {kProbeRows, sz(ti.act_dim)});
    f.write<float>("probe/explore_action", probe_action(agent, pobs, ti.act_dim, true), {kProbeRows, sz(ti.act_dim)});
    write_curves(f, rows);
    put_f64(f, "meta/wall_s", ls.wall_s);
    f.close();
    seal_file(tmp);  // fsyncs
    fs::rename(tmp, path);
  } catch (...) {
    std::error_code ec;
    fs::remove(tmp, ec);  // a failed write leaves nothing behind (a kill leaves the .tmp for resume to remove)
    throw;
  }
  fsync_path(parent_dir(path), true);
  maybe_fault("kill-after-publish");
}

namespace {
// a training configuration in canonical form (resolved through the schema, so that keys added by
// a later build compare at their defaults) and without its thread counts (run.threads,
// run.learner_threads): a run's results do not depend on them, so a run may be resumed with
// others (`curio resume DIR --threads T`). Text that is not a training configuration (tests)
// compares as it is.
std::string without_thread_keys(const std::string& raw) {
  std::string text = raw;
  try {
    Config c(train_schema());
    c.load_toml(raw, "checkpoint configuration");
    text = c.to_toml();
  } catch (const Error&) {
  }
  std::string out;
  std::size_t b = 0;
  while (b < text.size()) {
    std::size_t e = text.find('\n', b);
    if (e == std::string::npos) e = text.size();
    const std::string_view line(text.data() + b, e - b);
    if (!line.starts_with("threads = ") && !line.starts_with("learner_threads = ")) {
      out.append(line);
      out.push_back('\n');
    }
    b = e + 1;
  }
  return out;
}
}  // namespace

namespace {

// the read of a checkpoint whose seal verified; `probe`: recompute the probe's actions (false in
// the child of read_in_child_first, which has no worker threads: it reads the probe's datasets,
// and its copy-on-write trainer is thrown away)
std::vector<LogRow> read_sealed_checkpoint(const std::string& path, Trainer& t, const std::string& config_text_in,
                                           bool probe) {
  const h5::File f = h5::File::open_read(path);
  h5::expect_format(f, kFormat, kCheckpointSchemaVersion);
  const TrainerConfig& c = t.config();
  const TaskInfo& ti = t.task_info();
  Agent& agent = t.agent();
  const std::string env = f.read_string_attr("env"), algo = f.read_string_attr("algo");
  if (env != ti.id) throw Error("checkpoint " + path + " is for env " + env + ", the run trains " + ti.id);
  if (algo != agent.algo()) throw Error("checkpoint " + path + " is for algorithm " + algo + ", the run uses " + agent.algo());
  const h5::RootStamp stamp_in = h5::read_root_stamp(f);
  h5::RootStamp stamp = stamp_in;
  stamp.config = without_thread_keys(stamp_in.config);
  const std::string config_text = without_thread_keys(config_text_in);
  if (stamp.config != config_text) {
    // name the first line that differs
    std::size_t i = 0;
    while (i < stamp.config.size() && i < config_text.size() && stamp.config[i] == config_text[i]) ++i;
    const auto line_of = [&](const std::string& s) {
      const auto b = s.rfind('\n', i == 0 ? 0 : i - 1);
      const auto from = b == std::string::npos ? 0 : b + 1;
      return s.substr(from, s.find('\n', from) - from);
    };
    throw Error("checkpoint " + path + " was written with a different configuration: file has '" + line_of(stamp.config) +
                "', the run has '" + line_of(config_text) + "'");
  }

  // the loop (checked by set_loop_state, applied last)
  LoopState ls;
  ls.env_steps = get_i64(f, "state/loop/env_steps");
  ls.episodes = get_i64(f, "state/loop/episodes");
  ls.next_log = get_i64(f, "state/loop/next_log");
  ls.next_eval = get_i64(f, "state/loop/next_eval");
  ls.has_eval = get_i64(f, "state/loop/has_eval") != 0;
  ls.updates_owed = get_f64(f, "state/loop/updates_owed");
  ls.obs = f.read<float>("state/loop/obs", {sz(c.n_env), sz(ti.obs_dim)});
  require_finite<float>(path, "state/loop/obs", ls.obs);
  ls.recent_returns = f.read<double>("state/loop/recent_returns");
  ls.recent_lengths = f.read<double>("state/loop/recent_lengths");
  if (ls.has_eval) {
    ls.last_eval = summarize_returns(f.read<double>("state/loop/last_eval_returns", {sz(c.eval_episodes)}));
  }
  if (t.visitation().enabled()) {
    const int bins = t.visitation().config().bins;
    ls.visitation.counts = f.read<std::int64_t>("state/loop/visitation/counts", {sz(bins), sz(bins)});
    ls.visitation.outside = get_i64(f, "state/loop/visitation/outside");
    ls.visitation.max_x = get_f64(f, "state/loop/visitation/max_x");
    ls.visitation.first_goal_step = get_i64(f, "state/loop/visitation/first_goal_step");
  }
  ls.sampler = get_rng(f, "state/rng/sampler");
  ls.learner = get_rng(f, "state/rng/learner");
  ls.eval = get_rng(f, "state/rng/eval");
  const RngState replay_rng = get_rng(f, "state/rng/replay");
  ls.wall_s = get_f64(f, "meta/wall_s");
  if (ls.env_steps != f.read_int_attr("env_steps"))
    throw Error("file " + path + ": root attribute env_steps disagrees with /state/loop/env_steps");

  // the agent: shapes checked against the run's networks, values finite, second moments >= 0
  const AgentStateRefs st = agent_state(agent);
  std::vector<std::vector<float>> values;
  values.reserve(st.tensors.size());
  for (const AgentTensor& a : st.tensors) {
    const std::string p = "state/agent/" + a.path;
    values.push_back(f.read<float>(p, tensor_shape(a)));
    require_finite<float>(path, p, values.back());
    if (a.path.find("exp_avg_sq") != std::string::npos)
      for (float x : values.back())
        if (x < 0) throw Error("file " + path + ": dataset /" + p + " holds a negative second moment");
  }
  std::vector<std::int64_t> int_values;
  for (const auto& [name, v] : st.counters) {
    int_values.push_back(get_i64(f, "state/agent/" + name));
    if (int_values.back() < 0) throw Error("file " + path + ": /state/agent/" + name + " is negative");
  }
  std::vector<RngState> rng_values;
  for (const auto& [name, r] : st.rngs) rng_values.push_back(get_rng(f, "state/agent/" + name));
  std::vector<std::vector<double>> stat_values;
  for (const auto& [name, d, n] : st.stats) {
    stat_values.push_back(f.read<double>("state/agent/" + name, {sz(n)}));
    require_finite<double>(path, "state/agent/" + name, stat_values.back());
  }

  // everything small is read and checked: now restore, the big arrays straight into place
  read_pool(f, "state/env/train", t.pool(), ti.max_episode_steps);
  read_pool(f, "state/env/eval", t.eval_pool(), ti.max_episode_steps);
  read_replay(f, "state/replay", t.replay(), c.n_env);
  t.replay().rng().set_state(replay_rng);
  for (size_t k = 0; k < st.tensors.size(); ++k) {
    const AgentTensor& a = st.tensors[k];
    nn::copy_from_row_major(values[k].data(), nn::TensorRef<float>{a.data, a.rows, a.cols});
  }
  for (size_t k = 0; k < st.counters.size(); ++k) *st.counters[k].second = int_values[k];
  for (size_t k = 0; k < st.rngs.size(); ++k) *st.rngs[k].second = rng_values[k];
  for (size_t k = 0; k < st.stats.size(); ++k) std::copy(stat_values[k].begin(), stat_values[k].end(), std::get<1>(st.stats[k]));
  t.set_loop_state(ls);

  // the probe: the restored agent must reproduce the stored actions of every policy bit for bit
  const auto pobs = f.read<float>("probe/obs", {kProbeRows, sz(ti.obs_dim)});
  for (const bool explore : {false, true}) {
    const char* name = explore ? "probe/explore_action" : "probe/action";
    if (explore && !f.exists(name)) continue;  // written since schema 1's first builds
    const auto stored = f.read<float>(name, {kProbeRows, sz(ti.act_dim)});
    if (!probe) continue;
    const auto now = probe_action(agent, pobs, ti.act_dim, explore);
    double worst = 0;
    std::size_t differ = 0;
    for (size_t i = 0; i < now.size(); ++i) {
      worst = std::max(worst, static_cast<double>(std::fabs(now[i] - stored[i])));
      differ += std::memcmp(&now[i], &stored[i], sizeof(float)) != 0;
    }
    if (differ != 0)
      throw Error("file " + path + ": the restored agent does not reproduce the stored /" + name + " (" +
                  std::to_string(differ) + " of " + std::to_string(now.size()) + " values differ, max difference " +
                  std::to_string(worst) + ")");
  }
  return read_curves_rows(f);
}

std::string sealed_checkpoint_digest(const std::string& path) {
  const h5::File f = h5::File::open_read(path);
  h5::expect_format(f, kFormat, kCheckpointSchemaVersion);
  Sha256 h;
  digest_group(f, "/state", h);
  return h.hex_digest();
}

// time for the child's read: a minute, plus a second per 20 MB
unsigned child_seconds(const std::string& path) {
  std::error_code ec;
  const auto bytes = fs::file_size(path, ec);
  return 60 + (ec ? 0u : static_cast<unsigned>(bytes / 20'000'000));
}

}  // namespace

// a forged seal is the only way to get a damaged file past verify_seal: the HDF5 reads are done
// once in a child first (h5::read_in_child_first), where libhdf5's crash or hang becomes a
// named error
std::vector<LogRow> read_checkpoint(const std::string& path, Trainer& t, const std::string& config_text) {
  verify_seal(path);
  h5::read_in_child_first(path, [&] { (void)read_sealed_checkpoint(path, t, config_text, /*probe=*/false); },
                          child_seconds(path));
  return read_sealed_checkpoint(path, t, config_text, /*probe=*/true);
}

std::string checkpoint_digest(const std::string& path) {
  verify_seal(path);
  h5::read_in_child_first(path, [&] { (void)sealed_checkpoint_digest(path); }, child_seconds(path));
  return sealed_checkpoint_digest(path);
}

// ---- the run directory's checkpoints --------------------------------------------------------

CheckpointDir::CheckpointDir(std::string run_dir, int keep)
    : dir_((fs::path(run_dir) / "checkpoints").string()), keep_(std::max(1, keep)) {}

std::string storage_problem(const std::string& text) {
  const auto has = [&](const char* s) { return text.find(s) != std::string::npos; };
  if (has("errno = 28") || has("No space left on device")) return "no space left on device";
  if (has("errno = 122") || has("Disk quota exceeded")) return "disk quota exceeded";
  if (has("errno = 27") || has("File too large")) return "file size limit exceeded";
  if (has("errno = 30") || has("Read-only file system")) return "read-only file system";
  if (has("errno = 13") || has("Permission denied")) return "permission denied";
  return "";
}

std::string free_space_note(const std::string& dir) {
  std::error_code ec;
  const auto space = fs::space(dir, ec);
  if (ec) return "";
  char text[64];
  std::snprintf(text, sizeof text, " (%.1f MiB free)", static_cast<double>(space.available) / (1024.0 * 1024.0));
  return text;
}

std::string CheckpointDir::publish(Trainer& t, const std::string& config_text, const std::vector<LogRow>& rows) {
  char name[64];
  std::snprintf(name, sizeof name, "ckpt-%012lld.h5", static_cast<long long>(t.env_steps()));
  const std::string path = (fs::path(dir_) / name).string();
  try {
    fs::create_directories(dir_);
    // a checkpoint of this step may exist already (a resume that retrained to it): kept when its
    // seal verifies, replaced (atomically, by rename) when it is damaged
    bool intact = false;
    if (fs::exists(path)) {
      try {
        verify_seal(path);
        intact = true;
      } catch (const Error&) {
      }
    }
    if (!intact) write_checkpoint(path, t, config_text, rows);
  } catch (const std::exception& e) {
    const std::string problem = storage_problem(e.what());
    if (problem.empty()) throw;
    // one readable line: what, why, how much space, what is still intact, how to continue
    const std::vector<std::string> intact = names();
    std::error_code ec;
    const auto space = fs::space(dir_, ec);
    const auto mib = [](double b) {
      char s[32];
      std::snprintf(s, sizeof s, "%.1f MiB", b / (1024.0 * 1024.0));
      return std::string(s);
    };
    std::string msg = "checkpoint " + path + " could not be written: " + problem;
    if (!ec) {
      msg += " (";
      if (!intact.empty()) msg += "needs about " + mib(static_cast<double>(fs::file_size(fs::path(dir_) / intact.front(), ec))) + ", ";
      msg += mib(static_cast<double>(space.available)) + " free)";
    }
    msg += intact.empty() ? "; the run has no checkpoint yet" : "; the newest intact checkpoint is " + (fs::path(dir_) / intact.front()).string();
    msg += "; once the problem is fixed, `curio resume " + fs::path(dir_).parent_path().string() + "` continues the run";
    throw Error(msg);
  }
  // LATEST names the newest published checkpoint; written last, by rename
  const std::string latest = (fs::path(dir_) / "LATEST").string();
  const std::string tmp = latest + ".tmp." + std::to_string(::getpid());
  {
    std::FILE* out = std::fopen(tmp.c_str(), "w");
    if (!out) throw Error("cannot write " + tmp);
    const bool ok = std::fprintf(out, "%s\n", name) > 0;
    if (std::fclose(out) != 0 || !ok) throw Error("cannot write " + tmp);
  }
  publish_file(tmp, latest);
  // retention: the newest `keep` checkpoints
  const std::vector<std::string> all = names();
  for (size_t i = static_cast<size_t>(keep_); i < all.size(); ++i)
    if (all[i] != name) fs::remove(fs::path(dir_) / all[i]);
  return path;
}

std::vector<std::string> CheckpointDir::candidates() const {
  std::vector<std::string> out;
  if (!fs::exists(dir_)) return out;
  std::string latest;
  if (std::FILE* in = std::fopen((fs::path(dir_) / "LATEST").c_str(), "r")) {
    char buf[256] = {0};
    if (std::fgets(buf, sizeof buf, in)) latest = buf;
    std::fclose(in);
    while (!latest.empty() && (latest.back() == '\n' || latest.back() == '\r')) latest.pop_back();
  }
  const std::vector<std::string> all = names();
  if (!latest.empty() && std::find(all.begin(), all.end(), latest) != all.end())
    out.push_back((fs::path(dir_) / latest).string());
  for (const auto& n : all)
    if (n != latest) out.push_back((fs::path(dir_) / n).string());
  return out;
}

std::vector<std::string> CheckpointDir::names() const {
  std::vector<std::string> all;
  for (const auto& e : fs::directory_iterator(dir_)) {
    const std::string n = e.path().filename().string();
    if (n.starts_with("ckpt-") && n.ends_with(".h5")) all.push_back(n);
  }
  std::sort(all.rbegin(), all.rend());  // names sort by step (12 digits)
  return all;
}

int CheckpointDir::remove_leftovers() const {
  int n = 0;
  if (!fs::exists(dir_)) return 0;
  for (const auto& e : fs::directory_iterator(dir_))
    if (e.path().filename().string().find(".tmp.") != std::string::npos) {
      fs::remove(e.path());
      ++n;
    }
  return n;
}

}  // namespace curio
