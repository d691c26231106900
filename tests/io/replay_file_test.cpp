// io/replay_file: replay snapshots in the D4RL layout. A wrapped ring is unrolled oldest -> newest
// bit for bit, booleans are h5py's enum, the root attributes are right, an empty buffer writes
// empty datasets, and the summary reader rejects files with a wrong dataset length, dtype or format.
#include <doctest/doctest.h>

#include <unistd.h>

#include <algorithm>
#include <bit>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "support/io_support.hpp"
#include "engine/error.hpp"
#include "engine/replay.hpp"
#include "io/files/hdf5.hpp"
#include "io/files/replay_file.hpp"

using namespace curio;
using curio::test::contains;
using curio::test::error_of;

using curio::test::TempDir;

namespace {

// the k-th transition added to a buffer (distinct, exact float values, including -0 and a
// subnormal so that only a bitwise copy compares equal)
struct Transition {
  std::vector<float> obs, action, next_obs;
  float reward;
  bool terminated, truncated;
  std::int32_t env_index;
  std::int64_t episode_id;
  ReplaySource source;
};

Transition transition(std::int64_t k, int obs_dim, int act_dim) {
  Transition t;
  const float base = static_cast<float>(k);
  for (int j = 0; j < obs_dim; ++j) {
    t.obs.push_back(base + 0.125f * static_cast<float>(j));
    t.next_obs.push_back(-(base + 0.125f * static_cast<float>(j)) - 0.0625f);
  }
  for (int j = 0; j < act_dim; ++j) t.action.push_back(base * 0.5f - static_cast<float>(j) - 0.25f);
  t.reward = k % 9 == 4 ? -0.0f : k % 9 == 5 ? std::bit_cast<float>(std::uint32_t{0x00000123}) : 0.001f * base;
  t.terminated = k % 7 == 3;
  t.truncated = !t.terminated && k % 11 == 5;
  t.env_index = static_cast<std::int32_t>(k % 4);
  t.episode_id = (std::int64_t{1} << 40) + k / 6;
  t.source = k < 5 ? ReplaySource::kRandom : k % 3 == 0 ? ReplaySource::kExplorer : ReplaySource::kPolicy;
  return t;
}

void add_transitions(ReplayBuffer& rb, std::int64_t count) {
  for (std::int64_t k = 0; k < count; ++k) {
    const Transition t = transition(k, rb.obs_dim(), rb.act_dim());
    rb.add_one(t.obs.data(), t.action.data(), t.reward, t.next_obs.data(), t.terminated, t.truncated, t.env_index,
               t.episode_id, t.source);
  }
}

std::vector<std::uint32_t> bits(const std::vector<float>& values) {
  std::vector<std::uint32_t> out;
  out.reserve(values.size());
  for (float v : values) out.push_back(std::bit_cast<std::uint32_t>(v));
  return out;
}

ReplaySnapshotInfo test_info() {
  ReplaySnapshotInfo info;
  info.env_id = "Pendulum-v1";
  info.algo = "sac";
  info.env_steps = 12345;
  info.n_env = 4;
  info.config_text = "[algo]\nname = \"sac\"\n";
  info.mujoco_version = "222";
  return info;
}

// what a snapshot of `count` transitions added to a buffer of this capacity must hold, row by row
struct Expected {
  std::vector<float> obs, action, reward, next_obs;
  std::vector<std::uint8_t> terminals, timeouts;
  std::vector<std::int32_t> env_index;
  std::vector<std::int64_t> episode_id;
  std::vector<std::uint8_t> source;
};

Expected expected_rows(std::int64_t count, std::int64_t capacity, int obs_dim, int act_dim) {
  Expected e;
  const std::int64_t size = std::min(count, capacity);
  for (std::int64_t k = count - size; k < count; ++k) {
    const Transition t = transition(k, obs_dim, act_dim);
    e.obs.insert(e.obs.end(), t.obs.begin(), t.obs.end());
    e.action.insert(e.action.end(), t.action.begin(), t.action.end());
    e.next_obs.insert(e.next_obs.end(), t.next_obs.begin(), t.next_obs.end());
    e.reward.push_back(t.reward);
    e.terminals.push_back(t.terminated ? 1 : 0);
    e.timeouts.push_back(t.truncated ? 1 : 0);
    e.env_index.push_back(t.env_index);
    e.episode_id.push_back(t.episode_id);
    e.source.push_back(static_cast<std::uint8_t>(t.source));
  }
  return e;
}

// read every dataset back with the wrappers and compare with what was added
void check_snapshot(const std::string& path, std::int64_t count, std::int64_t capacity, int obs_dim, int act_dim) {
  const auto size = static_cast<h5::Size>(std::min(count, capacity));
  const auto od = static_cast<h5::Size>(obs_dim);
  const auto ad = static_cast<h5::Size>(act_dim);
  const Expected e = expected_rows(count, capacity, obs_dim, act_dim);
  const h5::File f = h5::File::open_read(path);
  CHECK(bits(f.read<float>("observations", {size, od})) == bits(e.obs));
  CHECK(bits(f.read<float>("actions", {size, ad})) == bits(e.action));
  CHECK(bits(f.read<float>("rewards", {size})) == bits(e.reward));
  CHECK(bits(f.read<float>("next_observations", {size, od})) == bits(e.next_obs));
  CHECK(f.open_dataset("terminals").dtype() == h5::Dtype::kBool);
  CHECK(f.open_dataset("timeouts").dtype() == h5::Dtype::kBool);
  CHECK(f.read_bool("terminals", {size}) == e.terminals);
  CHECK(f.read_bool("timeouts", {size}) == e.timeouts);
  CHECK(f.read<std::int32_t>("infos/env_index", {size}) == e.env_index);
  CHECK(f.read<std::int64_t>("infos/episode_id", {size}) == e.episode_id);
  CHECK(f.read<std::uint8_t>("infos/source", {size}) == e.source);
  CHECK(f.open_dataset("infos/source").read_string_attr("codes") == replay_source_codes());
  CHECK(f.is_group("infos"));
  CHECK(f.list() == std::vector<std::string>{"actions", "infos", "next_observations", "observations", "rewards",
                                             "terminals", "timeouts"});
  CHECK(f.list("infos") == std::vector<std::string>{"env_index", "episode_id", "source"});
  CHECK(f.read_int_attr("size") == static_cast<std::int64_t>(size));
  CHECK(f.read_int_attr("capacity") == capacity);
}

}  // namespace

TEST_CASE("replay snapshot: a wrapped ring is written oldest to newest, bit for bit, with its attributes") {
  const TempDir tmp;
  const std::string path = tmp.file("replay-12345.h5");
  ReplayBuffer rb(50, 3, 2, 7);
  add_transitions(rb, 70);
  REQUIRE(rb.size() == 50);
  REQUIRE(rb.cursor() == 20);
  write_replay_snapshot(rb, path, test_info());
  CHECK_FALSE(std::filesystem::exists(path + ".tmp"));
  check_snapshot(path, 70, 50, 3, 2);

  const h5::File f = h5::File::open_read(path);
  // row 0 is the 21st transition added (k = 20), the last row the 70th (k = 69)
  const std::vector<float> obs = f.read<float>("observations", {50, 3});
  CHECK(obs[0] == 20.0f);
  CHECK(obs[1] == 20.125f);
  CHECK(obs[49 * 3] == 69.0f);
  CHECK(f.read<std::int64_t>("infos/episode_id")[0] == (std::int64_t{1} << 40) + 20 / 6);
  // the ring held k = 50.. at rows 0..19; the file must not have them first
  CHECK(f.read<float>("rewards")[0] == transition(20, 3, 2).reward);

  const h5::RootStamp stamp = h5::read_root_stamp(f);
  CHECK(stamp.format == "curio.replay");
  CHECK(stamp.schema_version == 1);
  CHECK(stamp.mujoco_version == "222");
  CHECK(stamp.config == "[algo]\nname = \"sac\"\n");
  CHECK(stamp.curio_version == h5::curio_version());
  CHECK(f.read_string_attr("env_id") == "Pendulum-v1");
  CHECK(f.read_string_attr("algo") == "sac");
  CHECK(f.read_string_attr("row_order") == "chronological");
  CHECK(f.read_int_attr("obs_dim") == 3);
  CHECK(f.read_int_attr("act_dim") == 2);
  CHECK(f.read_int_attr("n_envs") == 4);
  CHECK(f.read_int_attr("capacity") == 50);
  CHECK(f.read_int_attr("size") == 50);
  CHECK(f.read_int_attr("env_steps") == 12345);

  const ReplaySnapshotSummary summary = read_replay_snapshot_summary(path);
  CHECK(summary.env_id == "Pendulum-v1");
  CHECK(summary.obs_dim == 3);
  CHECK(summary.act_dim == 2);
  CHECK(summary.size == 50);
  CHECK(summary.env_steps == 12345);
}

TEST_CASE("replay snapshot: partly filled, exactly full and twice-wrapped rings") {
  const TempDir tmp;
  for (const std::int64_t count : {1, 30, 49, 50, 51, 99, 100, 120}) {
    CAPTURE(count);
    ReplayBuffer rb(50, 3, 2, 1);
    add_transitions(rb, count);
    const std::string path = tmp.file("replay-" + std::to_string(count) + ".h5");
    write_replay_snapshot(rb, path, test_info());
    check_snapshot(path, count, 50, 3, 2);
    CHECK(read_replay_snapshot_summary(path).size == std::min<std::int64_t>(count, 50));
  }
}

TEST_CASE("replay snapshot: rows beyond one write block (65536) and a wrap inside the file") {
  const TempDir tmp;
  const std::string path = tmp.file("big.h5");
  ReplayBuffer rb(140000, 2, 1, 3);
  add_transitions(rb, 200000);  // cursor 60000: ring rows 60000..139999 (80000 > one block), then 0..59999
  REQUIRE(rb.cursor() == 60000);
  write_replay_snapshot(rb, path, test_info());
  check_snapshot(path, 200000, 140000, 2, 1);
  // compression and shuffle make it well smaller than the raw arrays
  CHECK(std::filesystem::file_size(path) < 140000 * ReplayBuffer::raw_bytes_per_transition(2, 1));
}

TEST_CASE("replay snapshot: an empty buffer writes empty datasets of the right shapes and dtypes") {
  const TempDir tmp;
  const std::string path = tmp.file("empty.h5");
  const ReplayBuffer rb(50, 3, 2, 0);
  write_replay_snapshot(rb, path, test_info());
  const h5::File f = h5::File::open_read(path);
  CHECK(f.read<float>("observations", {0, 3}).empty());
  CHECK(f.read<float>("actions", {0, 2}).empty());
  CHECK(f.read<float>("rewards", {0}).empty());
  CHECK(f.read<float>("next_observations", {0, 3}).empty());
  CHECK(f.read_bool("terminals", {0}).empty());
  CHECK(f.read_bool("timeouts", {0}).empty());
  CHECK(f.read<std::int32_t>("infos/env_index", {0}).empty());
  CHECK(f.read<std::int64_t>("infos/episode_id", {0}).empty());
  CHECK(f.read_int_attr("size") == 0);
  CHECK(f.read_int_attr("capacity") == 50);
  const ReplaySnapshotSummary summary = read_replay_snapshot_summary(path);
  CHECK(summary.size == 0);
  CHECK(summary.obs_dim == 3);
  CHECK(summary.act_dim == 2);
}

TEST_CASE("replay snapshot: a new snapshot replaces the old file; a failed write leaves nothing behind") {
  const TempDir tmp;
  const std::string path = tmp.file("replay.h5");
  ReplayBuffer rb(50, 3, 2, 0);
  add_transitions(rb, 10);
  write_replay_snapshot(rb, path, test_info());
  add_transitions(rb, 70);  // k restarts at 0: the last 50 rows are k = 20..69 of this second run
  write_replay_snapshot(rb, path, test_info());
  CHECK_FALSE(std::filesystem::exists(path + ".tmp"));
  CHECK(read_replay_snapshot_summary(path).size == 50);
  const h5::File f = h5::File::open_read(path);
  CHECK(f.read<float>("observations", {50, 3})[0] == 20.0f);

  const std::string nowhere = tmp.file("no/such/dir/replay.h5");
  const std::string message = error_of([&] { write_replay_snapshot(rb, nowhere, test_info()); });
  CHECK(contains(message, nowhere + ".tmp"));
  CHECK_FALSE(std::filesystem::exists(nowhere + ".tmp"));
}

namespace {

// a hand-made snapshot: N rows everywhere except where an override says otherwise
struct HandMade {
  h5::Size n = 4;
  h5::Size rewards_rows = 4;
  h5::Size obs_cols = 3;
  bool terminals_as_uint8 = false;
  std::string format = "curio.replay";
  std::int64_t size_attr = 4;
};

void write_hand_made(const std::string& path, const HandMade& m) {
  h5::File f = h5::File::create(path);
  h5::RootStamp stamp;
  stamp.format = m.format;
  stamp.mujoco_version = "222";
  h5::stamp_root(f, stamp);
  f.write_string_attr("env_id", "Pendulum-v1");
  f.write_string_attr("algo", "sac");
  f.write_string_attr("row_order", "chronological");
  f.write_int_attr("obs_dim", 3);
  f.write_int_attr("act_dim", 2);
  f.write_int_attr("n_envs", 1);
  f.write_int_attr("capacity", 10);
  f.write_int_attr("size", m.size_attr);
  f.write_int_attr("env_steps", 4);
  f.write<float>("observations", std::vector<float>(m.n * 3), {m.n, 3});
  f.write<float>("actions", std::vector<float>(m.n * 2), {m.n, 2});
  f.write<float>("rewards", std::vector<float>(m.rewards_rows), {m.rewards_rows});
  if (m.terminals_as_uint8)
    f.write<std::uint8_t>("terminals", std::vector<std::uint8_t>(m.n), {m.n});
  else
    f.write_bool("terminals", std::vector<std::uint8_t>(m.n), {m.n});
  f.write_bool("timeouts", std::vector<std::uint8_t>(m.n), {m.n});
  f.write<float>("next_observations", std::vector<float>(m.n * m.obs_cols), {m.n, m.obs_cols});
  f.write<std::int32_t>("infos/env_index", std::vector<std::int32_t>(m.n), {m.n});
  f.write<std::int64_t>("infos/episode_id", std::vector<std::int64_t>(m.n), {m.n});
}

}  // namespace

TEST_CASE("replay snapshot: the summary reader rejects wrong lengths, widths, dtypes and formats, naming the file") {
  const TempDir tmp;
  {
    const std::string path = tmp.file("good.h5");
    write_hand_made(path, {});
    CHECK(read_replay_snapshot_summary(path).size == 4);
  }
  // each hand-made flaw, with the message that must name it
  const auto rejects = [&](const std::string& name, HandMade m, const std::string& expected) {
    CAPTURE(name);
    const std::string path = tmp.file(name);
    write_hand_made(path, m);
    const std::string message = error_of([&] { (void)read_replay_snapshot_summary(path); });
    CHECK(contains(message, "file " + path));
    CHECK(contains(message, expected));
  };
  HandMade m;
  m.rewards_rows = 3;
  rejects("short-rewards.h5", m, "/rewards has 3 rows, but /observations has 4");
  m = {};
  m.obs_cols = 4;
  rejects("wide-next.h5", m, "/next_observations has 4 columns, but the root attribute obs_dim is 3");
  m = {};
  m.terminals_as_uint8 = true;
  rejects("uint8-terminals.h5", m, "/terminals has dtype uint8, expected bool");
  m = {};
  m.size_attr = 5;
  rejects("size-attr.h5", m, "the datasets have 4 rows, but the root attribute size is 5");
  m = {};
  m.format = "curio.policy";
  rejects("policy.h5", m, "format is 'curio.policy', expected 'curio.replay'");
  {
    const std::string missing = tmp.file("missing.h5");
    CHECK(error_of([&] { (void)read_replay_snapshot_summary(missing); }) == "file " + missing + ": does not exist");
  }
}
