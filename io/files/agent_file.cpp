#include "io/files/agent_file.hpp"

#include <fcntl.h>
#include <mujoco/mujoco.h>
#include <unistd.h>

#include <cmath>
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <vector>

#include "engine/error.hpp"
#include "engine/nn/eigen.hpp"
#include "io/files/atomic_file.hpp"
#include "io/files/checksum.hpp"
#include "io/files/hdf5.hpp"

namespace curio {
namespace {

std::string parent_group(const std::string& path) {
  const auto slash = path.rfind('/');
  return slash == std::string::npos ? std::string() : path.substr(0, slash);
}

}  // namespace

void save_agent(Agent& agent, const std::string& path, const std::string& config_text, const std::string& env_id) {
  const std::string tmp = path + ".tmp";
  try {
    h5::FileOptions fo;
    fo.userblock = kSealBytes;  // sealed like checkpoints: verified before libhdf5 reads it
    fo.scratch = true;
    h5::File f = h5::File::create(tmp, fo);
    h5::RootStamp stamp;
    stamp.format = "curio.policy";
    stamp.schema_version = 1;
    stamp.mujoco_version = std::to_string(mj_version());
    stamp.config = config_text;
    h5::stamp_root(f, stamp);
    f.write_string_attr("env", env_id);
    f.write_string_attr("algo", agent.algo());
    // tensors row-major (rows, cols); counters as int64 attributes; streams and statistics as
    // 1-D uint64 / float64 datasets
    std::vector<float> row_major;
    const auto dataset = [&](const std::string& name) {
      const std::string p = "agent/" + name;
      const std::string parent = parent_group(p);
      if (!parent.empty() && !f.exists(parent)) f.create_group(parent);
      return p;
    };
    agent.visit({.tensor =
                     [&](const std::string& name, float* data, std::int64_t rows, std::int64_t cols) {
                       row_major.resize(static_cast<size_t>(rows * cols));
                       nn::copy_to_row_major(nn::TensorRef<float>{data, rows, cols}, row_major.data());
                       f.write<float>(dataset(name), row_major, {static_cast<h5::Size>(rows), static_cast<h5::Size>(cols)});
                     },
                 .counter = [&](const std::string& name, std::int64_t& v) { f.write_int_attr("agent." + name, v); },
                 .rng = [&](const std::string& name, RngState& r) { f.write<std::uint64_t>(dataset(name), r.s, {4}); },
                 .stats =
                     [&](const std::string& name, double* d, std::int64_t n) {
                       f.write<double>(dataset(name), {d, static_cast<size_t>(n)}, {static_cast<h5::Size>(n)});
                     }});
    f.close();
    seal_file(tmp);
    publish_file(tmp, path);
  } catch (...) {
    std::error_code ec;
    std::filesystem::remove(tmp, ec);  // the previous policy.h5 stays as it was
    throw;
  }
}

namespace {

void load_sealed_agent(Agent& agent, const std::string& path, const std::string& env_id) {
  h5::File f = h5::File::open_read(path);
  h5::expect_format(f, "curio.policy", 1);
  const std::string file_env = f.read_string_attr("env");
  const std::string file_algo = f.read_string_attr("algo");
  if (file_env != env_id) throw Error("policy file " + path + " is for env " + file_env + ", expected " + env_id);
  if (file_algo != agent.algo())
    throw Error("policy file " + path + " is for algorithm " + file_algo + ", expected " + agent.algo());
  std::vector<float> v;
  agent.visit({.tensor =
                   [&](const std::string& name, float* data, std::int64_t rows, std::int64_t cols) {
                     v = f.read<float>("agent/" + name, {static_cast<h5::Size>(rows), static_cast<h5::Size>(cols)});
                     for (float x : v)
                       if (!std::isfinite(x)) throw Error("policy file " + path + ": tensor /agent/" + name + " is not finite");
                     nn::copy_from_row_major(v.data(), nn::TensorRef<float>{data, rows, cols});
                   },
               .counter = [&](const std::string& name, std::int64_t& c) { c = f.read_int_attr("agent." + name); },
               .rng =
                   [&](const std::string& name, RngState& r) {
                     const auto w = f.read<std::uint64_t>("agent/" + name, {4});
                     std::copy(w.begin(), w.end(), r.s.begin());
                   },
               .stats =
                   [&](const std::string& name, double* d, std::int64_t n) {
                     const auto x = f.read<double>("agent/" + name, {static_cast<h5::Size>(n)});
                     for (double e : x)
                       if (!std::isfinite(e)) throw Error("policy file " + path + ": statistics /agent/" + name + " are not finite");
                     std::copy(x.begin(), x.end(), d);
                   }});
}

}  // namespace

// the HDF5 reads once in a child first: a damaged file gets past verify_seal only with a forged
// seal, and libhdf5 can crash or hang on it (h5::read_in_child_first)
void load_agent(Agent& agent, const std::string& path, const std::string& env_id) {
  verify_seal(path);
  h5::read_in_child_first(path, [&] { load_sealed_agent(agent, path, env_id); });
  load_sealed_agent(agent, path, env_id);
}

}  // namespace curio
