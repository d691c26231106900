// `curio bench checkpoint`: the time to write and to load a full checkpoint (sealed HDF5: networks,
// Adam moments, env slots, a replay buffer of N transitions) against writing and reading the same
// number of bytes with plain write() + fsync() and read(), measured in the same run, alternating.
// Loads are measured twice: with the file in the page cache (just written) and cold (its pages
// dropped with posix_fadvise(DONTNEED) after fsync, for the checkpoint and the baseline alike).
// Like with like: the checkpoint loads into a freshly built trainer, whose replay buffer its
// constructor zero-fills (the pages are touched before the load), so the baseline reads into a
// buffer touched the same way outside the timing. (An earlier "new memory" mode read the baseline
// into untouched memory, which charged it the page faults the trainer had already paid, and
// flattered the checkpoint: ratios 0.58 / 0.62 against 1.30-1.48 like with like.)
#include <CLI/CLI.hpp>
#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "algorithms/registry.hpp"
#include "algorithms/trainer.hpp"
#include "bench/bench.hpp"
#include "engine/error.hpp"
#include "envs/registry.hpp"
#include "io/files/checkpoint.hpp"

namespace curio {
namespace {

namespace fs = std::filesystem;

struct CheckpointBenchOptions {
  std::string env = "HalfCheetah-v4";
  std::string algo = AgentConfig{}.algo;
  std::int64_t transitions = 1000000;
  int repeats = 3;
  std::string dir = "curio-bench-checkpoint";
  bool keep = false;  // leave the last checkpoint in --dir (for `curio info` or h5py)
};

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

void drop_cache(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY);
  if (fd < 0) return;
  ::fdatasync(fd);
  ::posix_fadvise(fd, 0, 0, POSIX_FADV_DONTNEED);
  ::close(fd);
}

// the baseline: `bytes` from `src` (cycled) with write() in 1 MiB pieces, then fsync
double plain_write(const std::string& path, const std::vector<char>& src, std::uint64_t bytes) {
  const double t0 = now_seconds();
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  if (fd < 0) throw Error("cannot create " + path);
  std::uint64_t done = 0;
  while (done < bytes) {
    const std::size_t n = static_cast<std::size_t>(std::min<std::uint64_t>(1 << 20, bytes - done));
    const std::size_t off = static_cast<std::size_t>(done % (src.size() - (1 << 20)));
    if (::write(fd, src.data() + off, n) != static_cast<ssize_t>(n)) throw Error("write to " + path + " failed");
    done += n;
  }
  if (::fsync(fd) != 0) throw Error("fsync of " + path + " failed");
  ::close(fd);
  return now_seconds() - t0;
}

// the baseline: read() the file into memory touched beforehand, as the trainer's is
double plain_read(const std::string& path, std::uint64_t bytes) {
  std::unique_ptr<char[]> fresh(new char[bytes]);
  std::fill_n(fresh.get(), bytes, char{0});  // outside the timing
  const std::span<char> dst(fresh.get(), bytes);
  const double t0 = now_seconds();
  const int fd = ::open(path.c_str(), O_RDONLY);
  if (fd < 0) throw Error("cannot open " + path);
  std::size_t done = 0;
  for (;;) {
    const ssize_t n = ::read(fd, dst.data() + done, std::min<std::size_t>(1 << 20, dst.size() - done));
    if (n <= 0) break;
    done += static_cast<std::size_t>(n);
  }
  ::close(fd);
  return now_seconds() - t0;
}

void run(const CheckpointBenchOptions& o) {
  fs::create_directories(o.dir);
  TrainerConfig c;
  c.total_steps = std::max<std::int64_t>(o.transitions, 1);
  c.buffer_capacity = std::max<std::int64_t>(o.transitions, 256);
  c.agent.algo = o.algo;
  auto task = make_task(o.env);
  Trainer t(c, task);
  // a full buffer of random transitions (the contents do not change the cost)
  {
    const TaskInfo& ti = t.task_info();
    Rng r(1, StreamPurpose::kEval, 3);
    std::vector<float> obs(ti.obs_dim), act(ti.act_dim), next(ti.obs_dim);
    for (std::int64_t i = 0; i < o.transitions; ++i) {
      for (auto& x : obs) x = static_cast<float>(r.uniform(-1, 1));
      for (auto& x : act) x = static_cast<float>(r.uniform(-1, 1));
      for (auto& x : next) x = static_cast<float>(r.uniform(-1, 1));
      t.replay().add_one(obs.data(), act.data(), static_cast<float>(r.uniform()), next.data(), i % 1000 == 999, false, 0,
                         i / 1000);
    }
  }
  const std::string ck = (fs::path(o.dir) / "bench-ckpt.h5").string();
  const std::string raw = (fs::path(o.dir) / "bench-raw.bin").string();
  const std::string config = "# bench\n";
  std::vector<double> w_ck, w_raw, l_ck_hot, l_raw_hot, l_ck_cold, l_raw_cold;
  std::uint64_t bytes = 0;
  std::vector<char> src;
  for (int rep = 0; rep < o.repeats; ++rep) {
    fs::remove(ck);
    if (rep % 2 == 1 && bytes > 0) w_raw.push_back(plain_write(raw, src, bytes));
    double t0 = now_seconds();
    write_checkpoint(ck, t, config, {});
    w_ck.push_back(now_seconds() - t0);
    if (bytes == 0) {
      bytes = fs::file_size(ck);
      src.assign(static_cast<std::size_t>(bytes) + (2 << 20), 0);
      Rng r(2, StreamPurpose::kEval, 4);
      for (std::size_t i = 0; i < src.size(); i += 8) src[i] = static_cast<char>(r.next());
    }
    if (rep % 2 == 0) w_raw.push_back(plain_write(raw, src, bytes));
    // loads: hot (just written), then cold; both into touched memory
    for (int mode = 0; mode < 2; ++mode) {
      const bool cold = mode == 1;
      if (cold) {
        drop_cache(ck);
        drop_cache(raw);
      }
      auto fresh = std::make_unique<Trainer>(c, task);  // allocation (and zero-fill) outside the timing
      // the order alternates between repeats (this VM's page cache favours whichever read of a
      // pair comes first or second by up to 15x, so a fixed order would bias the ratio)
      auto ckpt_load = [&] {
        const double s = now_seconds();
        read_checkpoint(ck, *fresh, config);
        (cold ? l_ck_cold : l_ck_hot).push_back(now_seconds() - s);
      };
      auto raw_load = [&] {
        (cold ? l_raw_cold : l_raw_hot).push_back(plain_read(raw, bytes));
      };
      if (rep % 2 == 0) {
        ckpt_load();
        raw_load();
      } else {
        raw_load();
        ckpt_load();
      }
    }
  }
  if (!o.keep) fs::remove(ck);
  fs::remove(raw);
  const double wc = median(w_ck), wr = median(w_raw), lch = median(l_ck_hot), lrh = median(l_raw_hot),
               lcc = median(l_ck_cold), lrc = median(l_raw_cold);
  std::printf(
      "{\"bench\":\"checkpoint\",\"env\":\"%s\",\"algo\":\"%s\",\"transitions\":%lld,\"file_bytes\":%llu,\"repeats\":%d,"
      "\"write_s\":%.4f,\"plain_write_fsync_s\":%.4f,\"write_ratio\":%.3f,"
      "\"load_hot_s\":%.4f,\"plain_read_hot_s\":%.4f,\"load_hot_ratio\":%.3f,"
      "\"load_cold_s\":%.4f,\"plain_read_cold_s\":%.4f,\"load_cold_ratio\":%.3f,%s}\n",
      o.env.c_str(), o.algo.c_str(), static_cast<long long>(o.transitions), static_cast<unsigned long long>(bytes),
      o.repeats, wc, wr, wc / wr, lch, lrh, lch / lrh, lcc, lrc, lcc / lrc, bench_context_json().c_str());
  std::fflush(stdout);
}

}  // namespace

void add_checkpoint_bench_command(CLI::App& bench) {
  auto o = std::make_shared<CheckpointBenchOptions>();
  auto* cmd = bench.add_subcommand("checkpoint", "checkpoint write / load time against plain write+fsync / read of the same bytes");
  cmd->add_option("--env", o->env, "task id")->capture_default_str();
  cmd->add_option("--algo", o->algo, algorithm_choices_text())->capture_default_str()->check(CLI::IsMember(algorithm_names()));
  cmd->add_option("--transitions", o->transitions, "replay transitions in the checkpoint")->capture_default_str()->check(CLI::Range(0, 1 << 30));
  cmd->add_option("--repeats", o->repeats, "measurements, in alternating order (medians reported)")->capture_default_str()->check(CLI::Range(1, 100));
  cmd->add_option("--dir", o->dir, "directory for the files (on the disk to measure)")->capture_default_str();
  cmd->add_flag("--keep", o->keep, "keep the last checkpoint file in --dir");
  cmd->callback([o] {
    find_task(o->env);
    run(*o);
  });
}

}  // namespace curio
