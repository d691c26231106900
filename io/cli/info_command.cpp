// `curio info FILE.h5 [--digest]`: a readable summary of any curio file (checkpoint, policy,
// curves, replay snapshot), or one line `digest: <sha256>` over the state that determines the
// future of a run. Sealed files are verified before libhdf5 opens them.
#include <CLI/CLI.hpp>

#include <cstdio>
#include <memory>
#include <string>

#include "engine/error.hpp"
#include "io/files/checkpoint.hpp"
#include "io/files/checksum.hpp"
#include "io/cli/commands.hpp"
#include "io/files/hdf5.hpp"

namespace curio {
namespace {

struct InfoOptions {
  std::string file;
  bool digest = false;
};

// datasets and bytes below a group
void tally(const h5::File& f, const std::string& path, std::int64_t& datasets, std::int64_t& bytes) {
  for (const std::string& name : f.list(path)) {
    const std::string child = path == "/" ? "/" + name : path + "/" + name;
    if (f.is_group(child)) {
      tally(f, child, datasets, bytes);
    } else if (f.is_dataset(child)) {
      const h5::Dataset ds = f.open_dataset(child);
      ++datasets;
      const auto dt = ds.datatype().dtype();
      const std::int64_t width = dt ? static_cast<std::int64_t>(h5::dtype_size(*dt)) : 0;
      bytes += static_cast<std::int64_t>(ds.element_count()) * width;
    }
  }
}

std::string shape_of(const h5::File& f, const std::string& path) {
  return f.is_dataset(path) ? h5::shape_text(f.open_dataset(path).shape()) : std::string("-");
}

void print_attr_if(const h5::File& f, const char* name, const char* label) {
  if (!f.has_attr(name)) return;
  try {
    std::printf("%-16s %s\n", label, f.read_string_attr(name).c_str());
  } catch (const Error&) {
    std::printf("%-16s %lld\n", label, static_cast<long long>(f.read_int_attr(name)));
  }
}

void print_info(const InfoOptions& o, FileKind kind);

void run_info(const InfoOptions& o) {
  const FileKind kind = probe_file(o.file);
  if (kind == FileKind::kNotHdf5) throw Error("file " + o.file + ": is not an HDF5 file (no HDF5 signature, no curio seal)");
  if (kind == FileKind::kSealed) verify_seal(o.file);
  if (o.digest) {
    if (kind != FileKind::kSealed) throw Error("file " + o.file + ": --digest needs a curio checkpoint (this file is not sealed)");
    std::printf("digest: %s\n", checkpoint_digest(o.file).c_str());
    return;
  }
  // every file is read once in a child first: a damaged one can crash or hang libhdf5 (unsealed
  // files: curves.h5, a replay snapshot, a foreign file; sealed ones only with a forged seal)
  h5::read_in_child_first(o.file, [&] {
    if (!std::freopen("/dev/null", "w", stdout)) return;
    print_info(o, kind);
  });
  print_info(o, kind);
}

void print_info(const InfoOptions& o, FileKind kind) {
  const h5::File f = h5::File::open_read(o.file);
  if (!f.has_attr("format")) throw Error("file " + o.file + ": is HDF5 but not a curio file (no `format` attribute)");
  const h5::RootStamp st = h5::read_root_stamp(f);
  std::printf("%-16s %s\n", "file", o.file.c_str());
  std::printf("%-16s %s (schema version %lld)\n", "kind", st.format.c_str(), static_cast<long long>(st.schema_version));
  std::printf("%-16s %s\n", "integrity", kind == FileKind::kSealed ? "sealed, SHA-256 verified" : "unsealed (appendable file)");
  std::printf("%-16s curio %s, MuJoCo %s\n", "written by", st.curio_version.c_str(), st.mujoco_version.c_str());
  std::printf("%-16s %s\n", "created", st.created_utc.c_str());
  print_attr_if(f, "env", "env");
  print_attr_if(f, "env_id", "env");
  print_attr_if(f, "algo", "algorithm");
  if (f.has_attr("env_steps")) std::printf("%-16s %lld\n", "env steps", static_cast<long long>(f.read_int_attr("env_steps")));
  if (st.format == "curio.checkpoint") {
    std::printf("%-16s %lld\n", "updates", static_cast<long long>(f.read<std::int64_t>("state/agent/n_updates", {1})[0]));
    std::printf("%-16s %lld\n", "episodes", static_cast<long long>(f.read<std::int64_t>("state/loop/episodes", {1})[0]));
    std::printf("%-16s %lld of %lld transitions\n", "replay",
                static_cast<long long>(f.read<std::int64_t>("state/replay/size", {1})[0]),
                static_cast<long long>(f.read<std::int64_t>("state/replay/capacity", {1})[0]));
    std::printf("%-16s %s (train), %s (eval)\n", "env slots", shape_of(f, "state/env/train/carry").c_str(),
                shape_of(f, "state/env/eval/carry").c_str());
    std::printf("%-16s %s\n", "curve rows", shape_of(f, "curves/global_step").c_str());
  } else if (st.format == "curio.replay") {
    std::printf("%-16s %s\n", "observations", shape_of(f, "observations").c_str());
    std::printf("%-16s %s\n", "actions", shape_of(f, "actions").c_str());
  } else if (st.format == "curio.curves") {
    std::printf("%-16s %s\n", "rows", shape_of(f, "global_step").c_str());
    if (f.has_attr("metrics")) std::printf("%-16s %zu\n", "metrics", f.read_string_list_attr("metrics").size());
  }
  std::int64_t datasets = 0, bytes = 0;
  tally(f, "/", datasets, bytes);
  std::printf("%-16s %lld datasets, %.3f MB of data\n", "size", static_cast<long long>(datasets), bytes / 1e6);
  if (!st.config.empty()) std::printf("config:\n%s", st.config.c_str());
}

}  // namespace

void add_info_command(CLI::App& app) {
  auto o = std::make_shared<InfoOptions>();
  auto* cmd = app.add_subcommand("info", "summary of a curio HDF5 file; --digest prints the SHA-256 of a checkpoint's state");
  cmd->add_option("file", o->file, "checkpoint, policy, curves or replay file")->required();
  cmd->add_flag("--digest", o->digest, "print `digest: <sha256>` over all state that determines the run's future");
  cmd->callback([o] { run_info(*o); });
}

}  // namespace curio
