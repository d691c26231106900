// Checkpoints (checkpoint.hpp): write, read and check, digest, and the run directory's checkpoints;
// the parts they assemble are in checkpoint_parts.cpp.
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
#include "io/files/checkpoint_parts.hpp"
#include "io/files/checksum.hpp"
#include "io/config/config.hpp"
#include "io/files/hdf5.hpp"
#include "io/config/train_config.hpp"

namespace curio {

using namespace ckpt;

namespace {

namespace fs = std::filesystem;

constexpr const char* kFormat = "curio.checkpoint";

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

// the loop's counters, observations, recent episodes, last evaluation, visitation and streams
// (the replay's sampling stream included)
void write_loop(h5::File& f, Trainer& t, const LoopState& ls) {
  const TaskInfo& ti = t.task_info();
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
}

// the agent: networks (out, in) row-major, Adam moments per tensor, counters, streams, statistics
void write_agent(h5::File& f, Agent& agent) {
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

    const LoopState ls = t.loop_state();
    write_loop(f, t, ls);

    // the pools and the replay
    write_pool(f, "state/env/train", t.pool());
    write_pool(f, "state/env/eval", t.eval_pool());
    write_replay(f, "state/replay", t.replay());
    maybe_fault("kill-in-checkpoint");

    write_agent(f, agent);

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

// the stored configuration must be the run's, up to the keys that do not affect results
void check_config(const std::string& path, const std::string& stored, const std::string& run) {
  const std::string a = without_thread_keys(stored), b = without_thread_keys(run);
  if (a == b) return;
  // name the first line that differs
  std::size_t i = 0;
  while (i < a.size() && i < b.size() && a[i] == b[i]) ++i;
  const auto line_of = [&](const std::string& s) {
    const auto nl = s.rfind('\n', i == 0 ? 0 : i - 1);
    const auto from = nl == std::string::npos ? 0 : nl + 1;
    return s.substr(from, s.find('\n', from) - from);
  };
  throw Error("checkpoint " + path + " was written with a different configuration: file has '" + line_of(a) +
              "', the run has '" + line_of(b) + "'");
}

// the loop (checked by set_loop_state when it is applied, last)
LoopState read_loop(const h5::File& f, const std::string& path, const Trainer& t) {
  const TrainerConfig& c = t.config();
  LoopState ls;
  ls.env_steps = get_i64(f, "state/loop/env_steps");
  ls.episodes = get_i64(f, "state/loop/episodes");
  ls.next_log = get_i64(f, "state/loop/next_log");
  ls.next_eval = get_i64(f, "state/loop/next_eval");
  ls.has_eval = get_i64(f, "state/loop/has_eval") != 0;
  ls.updates_owed = get_f64(f, "state/loop/updates_owed");
  ls.obs = f.read<float>("state/loop/obs", {sz(c.n_env), sz(t.task_info().obs_dim)});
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
  ls.wall_s = get_f64(f, "meta/wall_s");
  if (ls.env_steps != f.read_int_attr("env_steps"))
    throw Error("file " + path + ": root attribute env_steps disagrees with /state/loop/env_steps");
  return ls;
}

// the agent's state as read and checked (shapes against the run's networks, values finite,
// second moments >= 0, counters >= 0), applied only once everything else is
struct AgentValues {
  AgentStateRefs refs;
  std::vector<std::vector<float>> tensors;
  std::vector<std::int64_t> counters;
  std::vector<RngState> rngs;
  std::vector<std::vector<double>> stats;

  void apply() const {
    for (size_t k = 0; k < refs.tensors.size(); ++k) {
      const AgentTensor& a = refs.tensors[k];
      nn::copy_from_row_major(tensors[k].data(), nn::TensorRef<float>{a.data, a.rows, a.cols});
    }
    for (size_t k = 0; k < refs.counters.size(); ++k) *refs.counters[k].second = counters[k];
    for (size_t k = 0; k < refs.rngs.size(); ++k) *refs.rngs[k].second = rngs[k];
    for (size_t k = 0; k < refs.stats.size(); ++k) std::copy(stats[k].begin(), stats[k].end(), std::get<1>(refs.stats[k]));
  }
};

AgentValues read_agent(const h5::File& f, const std::string& path, Agent& agent) {
  AgentValues v{agent_state(agent), {}, {}, {}, {}};
  v.tensors.reserve(v.refs.tensors.size());
  for (const AgentTensor& a : v.refs.tensors) {
    const std::string p = "state/agent/" + a.path;
    v.tensors.push_back(f.read<float>(p, tensor_shape(a)));
    require_finite<float>(path, p, v.tensors.back());
    if (a.path.find("exp_avg_sq") != std::string::npos)
      for (float x : v.tensors.back())
        if (x < 0) throw Error("file " + path + ": dataset /" + p + " holds a negative second moment");
  }
  for (const auto& [name, ref] : v.refs.counters) {
    v.counters.push_back(get_i64(f, "state/agent/" + name));
    if (v.counters.back() < 0) throw Error("file " + path + ": /state/agent/" + name + " is negative");
  }
  for (const auto& [name, ref] : v.refs.rngs) v.rngs.push_back(get_rng(f, "state/agent/" + name));
  for (const auto& [name, d, n] : v.refs.stats) {
    v.stats.push_back(f.read<double>("state/agent/" + name, {sz(n)}));
    require_finite<double>(path, "state/agent/" + name, v.stats.back());
  }
  return v;
}

// the restored agent must reproduce the stored actions of every policy bit for bit; `run`: false
// reads the probe's datasets only (the child of read_in_child_first has no worker threads)
void check_probe(const h5::File& f, const std::string& path, Agent& agent, const TaskInfo& ti, bool run) {
  const auto pobs = f.read<float>("probe/obs", {kProbeRows, sz(ti.obs_dim)});
  for (const bool explore : {false, true}) {
    const char* name = explore ? "probe/explore_action" : "probe/action";
    if (explore && !f.exists(name)) continue;  // written since schema 1's first builds
    const auto stored = f.read<float>(name, {kProbeRows, sz(ti.act_dim)});
    if (!run) continue;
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
}

// the read of a checkpoint whose seal verified; `probe`: recompute the probe's actions (false in
// the child of read_in_child_first, which has no worker threads: it reads the probe's datasets,
// and its copy-on-write trainer is thrown away)
std::vector<LogRow> read_sealed_checkpoint(const std::string& path, Trainer& t, const std::string& config_text, bool probe) {
  const h5::File f = h5::File::open_read(path);
  h5::expect_format(f, kFormat, kCheckpointSchemaVersion);
  const TaskInfo& ti = t.task_info();
  Agent& agent = t.agent();
  const std::string env = f.read_string_attr("env"), algo = f.read_string_attr("algo");
  if (env != ti.id) throw Error("checkpoint " + path + " is for env " + env + ", the run trains " + ti.id);
  if (algo != agent.algo()) throw Error("checkpoint " + path + " is for algorithm " + algo + ", the run uses " + agent.algo());
  check_config(path, h5::read_root_stamp(f).config, config_text);

  const LoopState ls = read_loop(f, path, t);
  const RngState replay_rng = get_rng(f, "state/rng/replay");
  const AgentValues agent_values = read_agent(f, path, agent);

  // everything small is read and checked: now restore, the big arrays straight into place
  read_pool(f, "state/env/train", t.pool(), ti.max_episode_steps);
  read_pool(f, "state/env/eval", t.eval_pool(), ti.max_episode_steps);
  read_replay(f, "state/replay", t.replay(), t.config().n_env);
  t.replay().rng().set_state(replay_rng);
  agent_values.apply();
  t.set_loop_state(ls);

  check_probe(f, path, agent, ti, probe);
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
