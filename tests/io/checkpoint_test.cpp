// Checkpoints in process: save / load / continue gives the uninterrupted run's state, and every
// kind of bad file is rejected with a message naming the file and the problem, without a crash.
#include <doctest/doctest.h>

#include <sys/resource.h>
#include <unistd.h>

#include <csignal>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>
#include <vector>

#include "support/io_support.hpp"
#include "algorithms/trainer.hpp"
#include "engine/error.hpp"
#include "envs/registry.hpp"
#include "io/files/agent_file.hpp"
#include "io/files/checkpoint.hpp"
#include "io/files/replay_file.hpp"
#include "io/files/checksum.hpp"
#include "io/files/hdf5.hpp"

using namespace curio;
using curio::test::contains;
using curio::test::error_of;
namespace fs = std::filesystem;

namespace {

TrainerConfig small(const std::string& env, const std::string& algo) {
  TrainerConfig c;
  c.seed = 11;
  c.total_steps = 600;
  c.n_env = 2;
  c.learning_starts = 100;
  c.eval_interval = 300;
  c.eval_episodes = 2;
  c.log_interval = 100;
  c.buffer_capacity = 400;  // wraps around before the end
  c.agent.algo = algo;
  c.agent.hidden = {16, 16};
  c.agent.batch_size = 16;
  return c;
}

fs::path scratch(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("curio_ckpt_test_" + std::to_string(getpid()));
  fs::create_directories(d);
  return d / name;
}

std::vector<LogRow> run_to(Trainer& t, std::int64_t steps) {
  std::vector<LogRow> rows;
  LogRow r;
  while (t.env_steps() < steps && !t.done()) {
    t.step();
    while (t.pop_row(r)) rows.push_back(r);
  }
  return rows;
}

// a training configuration as TOML (keys not named take their defaults)
const std::string kConfig = "[run]\nseed = 11\n";

// a valid checkpoint of a short SAC run on Hopper, written once
const std::string& good_checkpoint() {
  static const std::string path = [] {
    const std::string p = scratch("good.h5").string();
    Trainer t(small("Hopper-v4", "sac"), make_task("Hopper-v4"));
    const auto rows = run_to(t, 300);
    write_checkpoint(p, t, kConfig, rows);
    return p;
  }();
  return path;
}

// a copy of the good checkpoint, modified through HDF5 and sealed again (so only the content is bad)
std::string tampered(const std::string& name, void (*edit)(h5::File&)) {
  const std::string p = scratch(name).string();
  fs::copy_file(good_checkpoint(), p, fs::copy_options::overwrite_existing);
  {
    h5::File f = h5::File::open_rw(p);
    edit(f);
    f.close();
  }
  seal_file(p);
  return p;
}

std::string load_error(const std::string& path, const std::string& env = "Hopper-v4", const std::string& algo = "sac",
                       const std::string& config = kConfig) {
  Trainer t(small(env, algo), make_task(env));
  return error_of([&] { read_checkpoint(path, t, config); });
}

}  // namespace

TEST_CASE("save, load into a fresh trainer, continue: the same state as the run left alone (every algorithm)") {
  for (const char* algo : {"sac", "td3", "sac-bonus", "oac", "cae-sac", "cae-td3"}) {
    for (const char* env : {"Hopper-v4", "Pendulum-v1", "MountainCarContinuous-v0"}) {
      const std::string algo_name = algo, env_name = env;
      CAPTURE(algo_name);
      CAPTURE(env_name);
      Trainer straight(small(env, algo), make_task(env));
      auto rows_straight = run_to(straight, 600);
      const std::string a = scratch(std::string("straight_") + algo + env + ".h5").string();
      write_checkpoint(a, straight, kConfig, rows_straight);

      Trainer first(small(env, algo), make_task(env));
      auto rows = run_to(first, 300);
      const std::string mid = scratch(std::string("mid_") + algo + env + ".h5").string();
      write_checkpoint(mid, first, kConfig, rows);
      Trainer second(small(env, algo), make_task(env));
      auto restored = read_checkpoint(mid, second, kConfig);
      CHECK(restored.size() == rows.size());
      CHECK(second.env_steps() == 300);
      auto more = run_to(second, 600);
      restored.insert(restored.end(), more.begin(), more.end());
      const std::string b = scratch(std::string("resumed_") + algo + env + ".h5").string();
      write_checkpoint(b, second, kConfig, restored);

      CHECK(checkpoint_digest(a) == checkpoint_digest(b));
      CHECK(checkpoint_digest(a) != checkpoint_digest(mid));
      // the rows' visitation histograms (MountainCar) come back too
      for (size_t i = 0; i < rows.size(); ++i) CHECK(restored[i].visitation == rows[i].visitation);
      REQUIRE(restored.size() == rows_straight.size());
      for (size_t i = 0; i < restored.size(); ++i) {
        CHECK(restored[i].step == rows_straight[i].step);
        for (size_t k = 0; k < restored[i].values.size(); ++k) {
          const auto& [name, v] = restored[i].values[k];
          if (name == "time/wall_s" || name == "time/sps") continue;
          const double w = rows_straight[i].values[k].second;
          CHECK(((std::isnan(v) && std::isnan(w)) || v == w));
        }
      }
    }
  }
}

TEST_CASE("run.async_envs: a drained run's checkpoint loads into a fresh trainer exactly, and the run continues to its budget") {
  TrainerConfig c = small("Hopper-v4", "sac");
  c.n_env = 4;
  c.env_threads = 2;
  c.async_envs = true;
  Trainer first(c, make_task("Hopper-v4"));
  auto rows = run_to(first, 300);
  first.drain();  // what the driver does before every checkpoint
  const std::string mid = scratch("async_mid.h5").string();
  write_checkpoint(mid, first, kConfig, rows);
  Trainer second(c, make_task("Hopper-v4"));
  const auto restored = read_checkpoint(mid, second, kConfig);
  CHECK(restored.size() == rows.size());
  CHECK(second.env_steps() == first.env_steps());
  const std::string again = scratch("async_again.h5").string();
  write_checkpoint(again, second, kConfig, restored);
  CHECK(checkpoint_digest(again) == checkpoint_digest(mid));
  run_to(second, c.total_steps);
  second.drain();
  CHECK(second.env_steps() == c.total_steps);
  CHECK(second.replay().size() == std::min(c.total_steps, c.buffer_capacity));
  // envs in flight cannot be saved: the error names the cause instead of writing a torn state
  Trainer busy(c, make_task("Hopper-v4"));
  busy.step();
  const std::string busy_error = error_of([&] { write_checkpoint(scratch("async_busy.h5").string(), busy, kConfig, {}); });
  CHECK_MESSAGE(contains(busy_error, "2 envs of the asynchronous pool are still being stepped asynchronously"), busy_error);
}

TEST_CASE("the digest covers the future-determining state only, and any change to it") {
  const std::string& good = good_checkpoint();
  const std::string wall = tampered("wall.h5", [](h5::File& f) {
    const double w = 12345.0;
    f.open_dataset("meta/wall_s").write_all<double>({&w, 1});
  });
  CHECK(checkpoint_digest(wall) == checkpoint_digest(good));
  const std::string rng = tampered("rng.h5", [](h5::File& f) {
    auto v = f.read<std::uint64_t>("state/rng/learner");
    v[0] ^= 1;
    f.open_dataset("state/rng/learner").write_all<std::uint64_t>(v);
  });
  CHECK(checkpoint_digest(rng) != checkpoint_digest(good));
}

TEST_CASE("bad checkpoint files are rejected with the file and the problem named") {
  const std::string& good = good_checkpoint();
  CHECK(load_error(good) == "");

  SUBCASE("truncated") {
    const std::string p = scratch("truncated.h5").string();
    fs::copy_file(good, p, fs::copy_options::overwrite_existing);
    fs::resize_file(p, fs::file_size(p) * 6 / 10);
    const std::string e = load_error(p);
    CHECK(e.find(p) != std::string::npos);
    CHECK(e.find("truncated") != std::string::npos);
  }
  SUBCASE("one flipped bit") {
    const std::string p = scratch("flipped.h5").string();
    fs::copy_file(good, p, fs::copy_options::overwrite_existing);
    {
      std::fstream f(p, std::ios::in | std::ios::out | std::ios::binary);
      f.seekg(static_cast<std::streamoff>(fs::file_size(p) / 2));
      char c = 0;
      f.read(&c, 1);
      c = static_cast<char>(c ^ 0x10);
      f.seekp(static_cast<std::streamoff>(fs::file_size(p) / 2));
      f.write(&c, 1);
    }
    const std::string e = load_error(p);
    CHECK(e.find(p) != std::string::npos);
    CHECK(e.find("checksum mismatch") != std::string::npos);
  }
  SUBCASE("a damaged seal") {
    const std::string p = scratch("seal.h5").string();
    fs::copy_file(good, p, fs::copy_options::overwrite_existing);
    {
      std::fstream f(p, std::ios::in | std::ios::out | std::ios::binary);
      f.seekp(3);
      f.write("X", 1);
    }
    CHECK(load_error(p).find("no valid curio seal") != std::string::npos);
  }
  SUBCASE("a newer schema version") {
    const std::string p = tampered("version.h5", [](h5::File& f) { f.write_int_attr("schema_version", 99); });
    const std::string e = load_error(p);
    CHECK(e.find(p) != std::string::npos);
    CHECK(e.find("99") != std::string::npos);
  }
  SUBCASE("another kind of curio file") {
    const std::string p = tampered("kind.h5", [](h5::File& f) { f.write_string_attr("format", "curio.policy"); });
    CHECK(load_error(p).find("curio.policy") != std::string::npos);
  }
  SUBCASE("another env") {
    const std::string e = load_error(good, "Walker2d-v4");
    CHECK(e.find("is for env Hopper-v4") != std::string::npos);
    CHECK(e.find("Walker2d-v4") != std::string::npos);
  }
  SUBCASE("another algorithm") {
    const std::string e = load_error(good, "Hopper-v4", "td3");
    CHECK(e.find("is for algorithm sac") != std::string::npos);
  }
  SUBCASE("another configuration") {
    const std::string e = load_error(good, "Hopper-v4", "sac", "[run]\nseed = 12\n");
    CHECK(e.find("different configuration") != std::string::npos);
    CHECK(e.find("seed = 11") != std::string::npos);
    CHECK(e.find("seed = 12") != std::string::npos);
    // the same configuration written differently, or with other thread counts, is accepted
    CHECK(load_error(good, "Hopper-v4", "sac", "# a comment\n[run]\nseed = 11\nthreads = 2\nlearner_threads = 2\n") == "");
  }
  SUBCASE("NaN weights") {
    const std::string p = tampered("nan.h5", [](h5::File& f) {
      auto ds = f.open_dataset("state/agent/actor/W1");
      std::vector<float> v(ds.element_count(), 0.1f);
      v[7] = std::numeric_limits<float>::quiet_NaN();
      ds.write_all<float>(v);
    });
    const std::string e = load_error(p);
    CHECK(e.find("/state/agent/actor/W1") != std::string::npos);
    CHECK(e.find("non-finite") != std::string::npos);
  }
  SUBCASE("a negative Adam second moment") {
    const std::string p = tampered("adam.h5", [](h5::File& f) {
      auto ds = f.open_dataset("state/agent/qf1_adam/exp_avg_sq/b0");
      std::vector<float> v(ds.element_count(), -1.0f);
      ds.write_all<float>(v);
    });
    CHECK(load_error(p).find("negative second moment") != std::string::npos);
  }
  SUBCASE("a dataset of the wrong shape, dtype or rank, or a missing one") {
    const std::string shape = tampered("shape.h5", [](h5::File& f) {
      f.remove("state/loop/obs");
      std::vector<float> v(2 * 12, 0.f);
      f.write<float>("state/loop/obs", v, {2, 12});
    });
    std::string e = load_error(shape);
    CHECK(e.find("/state/loop/obs has shape 2x12, expected 2x11") != std::string::npos);
    const std::string dtype = tampered("dtype.h5", [](h5::File& f) {
      f.remove("state/agent/actor/W0");
      std::vector<double> v(16 * 11, 0.0);
      f.write<double>("state/agent/actor/W0", v, {16, 11});
    });
    e = load_error(dtype);
    CHECK(e.find("/state/agent/actor/W0") != std::string::npos);
    CHECK(e.find("float64") != std::string::npos);
    const std::string rank = tampered("rank.h5", [](h5::File& f) {
      f.remove("state/agent/actor/b0");
      std::vector<float> v(16, 0.f);
      f.write<float>("state/agent/actor/b0", v, {4, 4});
    });
    CHECK(load_error(rank).find("/state/agent/actor/b0 has shape 4x4, expected 16") != std::string::npos);
    const std::string missing = tampered("missing_ds.h5", [](h5::File& f) { f.remove("state/replay/rewards"); });
    CHECK(load_error(missing).find("/state/replay/rewards is missing") != std::string::npos);
    const std::string cap = tampered("capacity.h5", [](h5::File& f) {
      const std::int64_t c = 999;
      f.open_dataset("state/replay/capacity").write_all<std::int64_t>({&c, 1});
    });
    CHECK(load_error(cap).find("replay capacity 999") != std::string::npos);
  }
  SUBCASE("the replay's source codes: an unknown code is named; a checkpoint without them loads as unknown") {
    const std::string bad = tampered("source.h5", [](h5::File& f) {
      auto v = f.read<std::uint8_t>("state/replay/source");
      v[3] = 7;
      f.open_dataset("state/replay/source").write_all<std::uint8_t>(v);
    });
    CHECK(load_error(bad).find("replay row 3 has source code 7") != std::string::npos);
    const std::string old = tampered("no_source.h5", [](h5::File& f) { f.remove("state/replay/source"); });
    Trainer t(small("Hopper-v4", "sac"), make_task("Hopper-v4"));
    read_checkpoint(old, t, kConfig);
    REQUIRE(t.replay().size() > 0);
    for (std::int64_t r = 0; r < t.replay().size(); ++r)
      CHECK(t.replay().source()[r] == static_cast<std::uint8_t>(ReplaySource::kUnknown));
  }
  SUBCASE("inconsistent counters") {
    const std::string p = tampered("counters.h5", [](h5::File& f) {
      const std::int64_t steps = 301;
      f.open_dataset("state/loop/env_steps").write_all<std::int64_t>({&steps, 1});
    });
    CHECK(load_error(p).find("env_steps") != std::string::npos);
  }
  SUBCASE("not an HDF5 file, an empty file, a missing file") {
    const std::string text = scratch("text.h5").string();
    std::ofstream(text) << "this is not a checkpoint\n";
    CHECK(load_error(text).find("no valid curio seal") != std::string::npos);
    CHECK(probe_file(text) == FileKind::kNotHdf5);
    const std::string empty = scratch("empty.h5").string();
    std::ofstream(empty).close();
    CHECK(load_error(empty).find(empty) != std::string::npos);
    CHECK(load_error(scratch("missing.h5").string()).find("cannot open") != std::string::npos);
  }
  SUBCASE("an unsealed HDF5 file (e.g. curves.h5)") {
    const std::string p = scratch("plain.h5").string();
    { h5::File f = h5::File::create(p); }
    CHECK(probe_file(p) == FileKind::kHdf5);
    CHECK(load_error(p).find("no valid curio seal") != std::string::npos);
  }
}

using curio::test::FileSizeLimit;

// sac-bonus with a 256 x 256 intrinsic model: a checkpoint of about 0.8 MB, past the limits below
TrainerConfig large_checkpoint() {
  TrainerConfig c = small("Hopper-v4", "sac-bonus");
  c.agent.settings.set("intrinsic.hidden", std::vector<std::int64_t>{256, 256});
  return c;
}

TEST_CASE("a write past the file size limit fails cleanly: named, and nothing is left behind") {
  Trainer t(large_checkpoint(), make_task("Hopper-v4"));
  const auto rows = run_to(t, 300);
  const fs::path dir = scratch("limited");
  fs::create_directories(dir / "checkpoints");
  // a file written under a limit either fails with the storage named and leaves no file, or is
  // complete; three limits fail the writers in different places (creation, data, metadata)
  const auto clean = [&](const std::string& error, const fs::path& file) {
    if (error.empty()) return fs::exists(file);
    CHECK_MESSAGE(storage_problem(error) == "file size limit exceeded", error);
    return !fs::exists(file);
  };
  for (rlim_t limit : {rlim_t{4096}, rlim_t{100000}, rlim_t{600000}}) {
    CAPTURE(limit);
    std::string checkpoint_error, policy_error, snapshot_error;
    {
      const FileSizeLimit guard(limit);
      checkpoint_error = error_of([&] { CheckpointDir(dir.string(), 3).publish(t, kConfig, rows); });
      policy_error = error_of([&] { save_agent(t.agent(), (dir / "policy.h5").string(), kConfig, "Hopper-v4"); });
      ReplaySnapshotInfo info;
      info.env_id = "Hopper-v4";
      info.algo = "sac-bonus";
      snapshot_error = error_of([&] { write_replay_snapshot(t.replay(), (dir / "replay.h5").string(), info); });
    }
    // the checkpoint (about 0.8 MB) fails under every limit, with the whole story in one line
    CHECK(contains(checkpoint_error, "could not be written: file size limit exceeded"));
    CHECK(contains(checkpoint_error, "the run has no checkpoint yet"));
    CHECK(contains(checkpoint_error, "`curio resume " + dir.string() + "` continues"));
    CHECK(clean(policy_error, dir / "policy.h5"));
    CHECK(clean(snapshot_error, dir / "replay.h5"));
    for (const auto& e : fs::recursive_directory_iterator(dir))
      CHECK_MESSAGE(e.path().string().find(".tmp") == std::string::npos, e.path().string());
    fs::remove(dir / "policy.h5");
    fs::remove(dir / "replay.h5");
  }
  // without the limit the checkpoint is written; a later failure names it as the intact one
  CheckpointDir(dir.string(), 3).publish(t, kConfig, rows);
  run_to(t, 400);
  std::string err;
  {
    const FileSizeLimit guard(100000);
    err = error_of([&] { CheckpointDir(dir.string(), 3).publish(t, kConfig, rows); });
  }
  CHECK(contains(err, "the newest intact checkpoint is " + (dir / "checkpoints" / "ckpt-000000000300.h5").string()));
  // (past a file size limit HDF5 1.10 cannot write a file's metadata at all, and keeps the handle
  // of such a scratch file; the full-disk test below frees the space and checks the handle count)
  fs::remove_all(dir);
}

TEST_CASE("a full disk (a small tmpfs, where this process may mount one): the same, and HDF5 holds no file open") {
  const fs::path mnt = scratch("tmpfs");
  fs::create_directories(mnt);
  if (std::system(("mount -t tmpfs -o size=400k tmpfs " + mnt.string() + " 2>/dev/null").c_str()) != 0) {
    MESSAGE("mounting a tmpfs is not allowed here; the RLIMIT_FSIZE test above covers the error paths");
    return;
  }
  Trainer t(large_checkpoint(), make_task("Hopper-v4"));
  const auto rows = run_to(t, 300);
  fs::create_directories(mnt / "run" / "checkpoints");
  const long open_before = h5::open_file_count();  // (the file size limit test may leave some)
  const std::string checkpoint_error = error_of([&] { CheckpointDir((mnt / "run").string(), 3).publish(t, kConfig, rows); });
  const std::string policy_error = error_of([&] { save_agent(t.agent(), (mnt / "run" / "policy.h5").string(), kConfig, "Hopper-v4"); });
  CHECK(contains(checkpoint_error, "could not be written: no space left on device"));
  CHECK(storage_problem(policy_error) == "no space left on device");
  CHECK(h5::open_file_count() == open_before);
  for (const auto& e : fs::recursive_directory_iterator(mnt)) CHECK_MESSAGE(!e.is_regular_file(), e.path().string());
  CHECK(std::system(("umount " + mnt.string()).c_str()) == 0);
  fs::remove_all(mnt);
}
