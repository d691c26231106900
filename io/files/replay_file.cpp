// Replay snapshots in the D4RL layout (see io/files/replay_file.hpp). The ring buffer is written straight
// from its arrays: its chronological rows are at most two contiguous ranges of ring rows, each
// written in blocks of kBlockRows rows, so the writer copies nothing and needs no extra memory
// however large the buffer is.
#include "io/files/replay_file.hpp"

#include "io/files/atomic_file.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <optional>
#include <span>
#include <string_view>
#include <system_error>

#include "engine/error.hpp"
#include "io/files/hdf5.hpp"

namespace curio {
namespace {

constexpr std::string_view kFormat = "curio.replay";
constexpr std::int64_t kSchemaVersion = 1;
constexpr std::int64_t kBlockRows = 65536;  // rows per H5Dwrite call

// chunked + shuffle + gzip(1) + fletcher32; an empty dataset is written contiguous (HDF5 cannot
// chunk a fixed zero-row extent, and the wrappers leave it contiguous anyway), so say so here
h5::WriteOptions snapshot_options(std::int64_t rows) {
  if (rows == 0) return {};
  h5::WriteOptions options = h5::WriteOptions::compressed(1);
  options.fletcher32 = true;
  return options;
}

// a contiguous range of ring rows
struct Segment {
  std::int64_t ring_first = 0;
  std::int64_t rows = 0;
};

// the ring rows holding chronological rows [0, size), in order: [start, ...) then [0, ...)
std::array<Segment, 2> chronological_segments(const ReplayBuffer& rb) {
  const std::int64_t n = rb.size();
  if (n == 0) return {};
  const std::int64_t start = rb.chronological_row(0);
  const std::int64_t first = std::min(n, rb.capacity() - start);
  const std::array<Segment, 2> segments{Segment{start, first}, Segment{0, n - first}};
  // the ring is unrolled by rotation; check the last row agrees with chronological_row()
  if (rb.chronological_row(n - 1) != (start + n - 1) % rb.capacity())
    throw Error("replay snapshot: the buffer's chronological order is not a rotation of its ring");
  return segments;
}

// create `name` (shape (N,) when width is 0, else (N, width)) and write the chronological rows of
// the ring array `ring` ((capacity x max(width, 1)) elements of `dtype`) into it
template <class T>
void write_field(h5::File& file, std::string_view name, h5::Dtype dtype, std::span<const T> ring, std::size_t width,
                 const std::array<Segment, 2>& segments, std::int64_t n) {
  const auto rows_total = static_cast<h5::Size>(n);
  const h5::Shape shape = width == 0 ? h5::Shape{rows_total} : h5::Shape{rows_total, static_cast<h5::Size>(width)};
  const std::size_t w = std::max<std::size_t>(width, 1);
  h5::Dataset ds = file.create_dataset(name, dtype, shape, snapshot_options(n));
  h5::Size row = 0;
  for (const Segment& s : segments) {
    for (std::int64_t done = 0; done < s.rows;) {
      const std::int64_t rows = std::min(kBlockRows, s.rows - done);
      const std::size_t offset = static_cast<std::size_t>(s.ring_first + done) * w;
      const std::size_t count = static_cast<std::size_t>(rows) * w;
      if (offset + count > ring.size())
        throw Error("file " + file.file() + ": replay snapshot: field " + std::string(name) + " holds " +
                    std::to_string(ring.size()) + " values, fewer than its rows need");
      ds.write_rows_raw(row, count, dtype, ring.data() + offset);
      row += static_cast<h5::Size>(rows);
      done += rows;
    }
  }
  ds.close();
}

// the bool fields are 0/1 bytes; anything else would be stored as an undefined enum value
void check_bool_field(const std::string& path, std::string_view name, std::span<const std::uint8_t> ring,
                      const std::array<Segment, 2>& segments) {
  for (const Segment& s : segments)
    for (std::int64_t r = s.ring_first; r < s.ring_first + s.rows; ++r)
      if (ring[static_cast<std::size_t>(r)] > 1)
        throw Error("file " + path + ": replay snapshot: " + std::string(name) + " of ring row " + std::to_string(r) +
                    " is " + std::to_string(ring[static_cast<std::size_t>(r)]) + ", not 0 or 1");
}

void write_snapshot_file(const ReplayBuffer& rb, const std::string& tmp, const ReplaySnapshotInfo& info) {
  const auto segments = chronological_segments(rb);
  check_bool_field(tmp, "terminals", rb.terminated(), segments);
  check_bool_field(tmp, "timeouts", rb.truncated(), segments);

  h5::FileOptions fo;
  fo.scratch = true;  // removed by the caller when writing fails
  h5::File f = h5::File::create(tmp, fo);
  h5::RootStamp stamp;
  stamp.format = std::string(kFormat);
  stamp.schema_version = kSchemaVersion;
  stamp.mujoco_version = info.mujoco_version;
  stamp.config = info.config_text;
  h5::stamp_root(f, stamp);
  f.write_string_attr("env_id", info.env_id);
  f.write_string_attr("algo", info.algo);
  f.write_string_attr("row_order", "chronological");
  f.write_int_attr("obs_dim", rb.obs_dim());
  f.write_int_attr("act_dim", rb.act_dim());
  f.write_int_attr("n_envs", info.n_env);
  f.write_int_attr("capacity", rb.capacity());
  f.write_int_attr("size", rb.size());
  f.write_int_attr("env_steps", info.env_steps);

  const std::int64_t n = rb.size();
  const auto obs_dim = static_cast<std::size_t>(rb.obs_dim());
  const auto act_dim = static_cast<std::size_t>(rb.act_dim());
  using h5::Dtype;
  write_field<float>(f, "observations", Dtype::kFloat32, rb.obs(), obs_dim, segments, n);
  write_field<float>(f, "actions", Dtype::kFloat32, rb.action(), act_dim, segments, n);
  write_field<float>(f, "rewards", Dtype::kFloat32, rb.reward(), 0, segments, n);
  write_field<std::uint8_t>(f, "terminals", Dtype::kBool, rb.terminated(), 0, segments, n);
  write_field<std::uint8_t>(f, "timeouts", Dtype::kBool, rb.truncated(), 0, segments, n);
  write_field<float>(f, "next_observations", Dtype::kFloat32, rb.next_obs(), obs_dim, segments, n);
  write_field<std::int32_t>(f, "infos/env_index", Dtype::kInt32, rb.env_index(), 0, segments, n);
  write_field<std::int64_t>(f, "infos/episode_id", Dtype::kInt64, rb.episode_id(), 0, segments, n);
  write_field<std::uint8_t>(f, "infos/source", Dtype::kUint8, rb.source(), 0, segments, n);
  {
    h5::Dataset ds = f.open_dataset("infos/source");
    ds.write_string_attr("codes", replay_source_codes());
  }
  f.flush();
  f.close();  // reports close errors, which the destructor would swallow
}

// one dataset of the snapshot: its dtype, and its shape (rows, width) or (rows,) when width is 0
h5::Size check_dataset(const h5::File& f, const std::string& path, std::string_view name, h5::Dtype dtype,
                       std::int64_t width, std::optional<h5::Size> rows, std::string_view width_attr) {
  const h5::Dataset ds = f.open_dataset(name);
  ds.check(dtype);
  const h5::Shape dims = ds.shape();
  const std::size_t rank = width == 0 ? 1 : 2;
  const std::string label = "file " + path + ": replay snapshot: dataset " + ds.path();
  if (dims.size() != rank)
    throw Error(label + " has shape " + h5::shape_text(dims) + ", expected " + std::to_string(rank) + "-D " +
                (rank == 1 ? "(N,)" : "(N, " + std::string(width_attr) + ")"));
  if (rank == 2 && dims[1] != static_cast<h5::Size>(width))
    throw Error(label + " has " + std::to_string(dims[1]) + " columns, but the root attribute " + std::string(width_attr) +
                " is " + std::to_string(width));
  if (rows && dims[0] != *rows)
    throw Error(label + " has " + std::to_string(dims[0]) + " rows, but /observations has " + std::to_string(*rows));
  return dims[0];
}

}  // namespace

void write_replay_snapshot(const ReplayBuffer& rb, const std::string& path, const ReplaySnapshotInfo& info) {
  const std::string tmp = path + ".tmp";
  try {
    write_snapshot_file(rb, tmp, info);
  } catch (...) {
    std::error_code ignored;
    std::filesystem::remove(tmp, ignored);
    throw;
  }
  publish_file(tmp, path);
}

namespace {
ReplaySnapshotSummary read_summary_in_process(const std::string& path);
}

ReplaySnapshotSummary read_replay_snapshot_summary(const std::string& path) {
  h5::read_in_child_first(path, [&] { (void)read_summary_in_process(path); });
  return read_summary_in_process(path);
}

namespace {
ReplaySnapshotSummary read_summary_in_process(const std::string& path) {
  const h5::File f = h5::File::open_read(path);
  h5::expect_format(f, kFormat, kSchemaVersion);
  const std::string label = "file " + path + ": replay snapshot: ";

  ReplaySnapshotSummary summary;
  summary.env_id = f.read_string_attr("env_id");
  const std::string row_order = f.read_string_attr("row_order");
  if (row_order != "chronological")
    throw Error(label + "row_order is '" + row_order + "', expected 'chronological'");
  const std::int64_t obs_dim = f.read_int_attr("obs_dim");
  const std::int64_t act_dim = f.read_int_attr("act_dim");
  const std::int64_t capacity = f.read_int_attr("capacity");
  const std::int64_t size = f.read_int_attr("size");
  summary.env_steps = f.read_int_attr("env_steps");
  (void)f.read_int_attr("n_envs");
  (void)f.read_string_attr("algo");
  constexpr std::int64_t kMaxDim = 1 << 24;
  if (obs_dim < 1 || obs_dim > kMaxDim) throw Error(label + "obs_dim " + std::to_string(obs_dim) + " is out of range");
  if (act_dim < 1 || act_dim > kMaxDim) throw Error(label + "act_dim " + std::to_string(act_dim) + " is out of range");
  if (size < 0 || capacity < 1 || size > capacity)
    throw Error(label + "size " + std::to_string(size) + " and capacity " + std::to_string(capacity) +
                " are inconsistent (need 0 <= size <= capacity, capacity >= 1)");
  if (summary.env_steps < 0) throw Error(label + "env_steps " + std::to_string(summary.env_steps) + " is negative");

  using h5::Dtype;
  const h5::Size n = check_dataset(f, path, "observations", Dtype::kFloat32, obs_dim, std::nullopt, "obs_dim");
  check_dataset(f, path, "actions", Dtype::kFloat32, act_dim, n, "act_dim");
  check_dataset(f, path, "rewards", Dtype::kFloat32, 0, n, "");
  check_dataset(f, path, "terminals", Dtype::kBool, 0, n, "");
  check_dataset(f, path, "timeouts", Dtype::kBool, 0, n, "");
  check_dataset(f, path, "next_observations", Dtype::kFloat32, obs_dim, n, "obs_dim");
  check_dataset(f, path, "infos/env_index", Dtype::kInt32, 0, n, "");
  check_dataset(f, path, "infos/episode_id", Dtype::kInt64, 0, n, "");
  // recorded since CAE (snapshots written before it lack it)
  if (f.exists("infos/source")) check_dataset(f, path, "infos/source", Dtype::kUint8, 0, n, "");
  if (n != static_cast<h5::Size>(size))
    throw Error(label + "the datasets have " + std::to_string(n) + " rows, but the root attribute size is " +
                std::to_string(size));

  summary.obs_dim = static_cast<int>(obs_dim);
  summary.act_dim = static_cast<int>(act_dim);
  summary.size = size;
  return summary;
}
}  // namespace

}  // namespace curio
