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
#include "io/files/checkpoint_state.hpp"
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

    // everything under /state, from the one declaration (checkpoint_state.hpp)
    CheckpointState state(t, tmp);
    state.capture();
    write_state(f, state);
    maybe_fault("kill-in-checkpoint");

    // probe, curves, wall time
    const auto pobs = probe_obs(ti.obs_dim);
    f.write<float>("probe/obs", pobs, {kProbeRows, sz(ti.obs_dim)});
    f.write<float>("probe/action", probe_action(agent, pobs, ti.act_dim, false), {kProbeRows, sz(ti.act_dim)});
    f.write<float>("probe/explore_action", probe_action(agent, pobs, ti.act_dim, true), {kProbeRows, sz(ti.act_dim)});
    write_curves(f, rows);
    put_f64(f, "meta/wall_s", state.wall_seconds());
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

  // everything under /state, from the one declaration (checkpoint_state.hpp): read and checked
  // into the staging, then applied (set_loop_state checks the loop's invariants)
  if (get_i64(f, "state/loop/env_steps") != f.read_int_attr("env_steps"))
    throw Error("file " + path + ": root attribute env_steps disagrees with /state/loop/env_steps");
  CheckpointState state(t, path);
  state.set_wall_seconds(get_f64(f, "meta/wall_s"));
  read_state(f, state);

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
