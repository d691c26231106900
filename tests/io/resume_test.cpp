// Crash safety end to end: a run killed with SIGKILL at random moments (during updates, inside a
// checkpoint write, between publishing a checkpoint and updating LATEST) and resumed with
// `curio resume` ends in exactly the state of the same run left alone: equal state digests,
// equal progress.csv rows (wall-clock columns aside) and equal curves.
// CURIO_KILL_TRIALS sets the number of trials (default 5; the closing figures used 10).
#include <doctest/doctest.h>

#include "support/io_support.hpp"

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace fs = std::filesystem;

namespace {

const std::vector<std::string> kRunArgs = {
    "--env", "Hopper-v4", "--envs", "2", "--steps", "3000", "--seed", "4",
    "--set", "algo.hidden=[32,32]", "--set", "algo.batch_size=32", "--set", "train.learning_starts=400",
    "--set", "checkpoint.interval=300", "--set", "eval.interval=1000", "--set", "eval.episodes=2",
    "--set", "run.log_interval=200", "--set", "train.buffer_size=5000"};

// curio train with kRunArgs into out, then extra arguments (they override kRunArgs)
std::vector<std::string> train_args(const fs::path& out, std::initializer_list<std::string> extra = {}) {
  std::vector<std::string> a = {"train"};
  a.insert(a.end(), kRunArgs.begin(), kRunArgs.end());
  a.insert(a.end(), {"--out", out.string()});
  a.insert(a.end(), extra);
  return a;
}

fs::path fresh_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("curio_resume_test_" + std::to_string(getpid()) + "_" + name);
  fs::remove_all(d);
  return d;
}

// start curio with args (stdout/stderr to a log file) and an optional CURIO_FAULT
pid_t spawn(const std::vector<std::string>& args, const fs::path& log, const std::string& fault = "") {
  const pid_t pid = fork();
  REQUIRE(pid >= 0);
  if (pid == 0) {
    std::freopen(log.c_str(), "a", stdout);
    std::freopen(log.c_str(), "a", stderr);
    if (!fault.empty()) setenv("CURIO_FAULT", fault.c_str(), 1);
    std::vector<char*> argv{const_cast<char*>(CURIO_BINARY)};
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    execv(CURIO_BINARY, argv.data());
    _exit(127);
  }
  return pid;
}

// wait for a child; kill it first after `kill_after` seconds when it is still running.
// Returns the exit code, or -signal when it died of a signal.
int finish(pid_t pid, double kill_after = -1) {
  int status = 0;
  if (kill_after >= 0) {
    const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(kill_after);
    while (std::chrono::steady_clock::now() < until) {
      if (waitpid(pid, &status, WNOHANG) == pid) return WIFEXITED(status) ? WEXITSTATUS(status) : -WTERMSIG(status);
      std::this_thread::sleep_for(std::chrono::microseconds(500));
    }
    kill(pid, SIGKILL);
  }
  waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -WTERMSIG(status);
}

std::string read_text(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// stdout + stderr of a shell command
std::string capture(const std::string& cmd) { return curio::test::run_command(cmd).out; }

std::string digest(const fs::path& run) {
  return capture(std::string(CURIO_BINARY) + " info --digest " + (run / "checkpoints" / "ckpt-000000003000.h5").string());
}

// progress.csv without the wall-clock columns (time/wall_s, time/sps: the 2nd and 3rd)
std::string progress_rows(const fs::path& run) {
  std::istringstream in(read_text(run / "progress.csv"));
  std::string out;
  for (std::string line; std::getline(in, line);) {
    std::vector<std::string> cells;
    std::stringstream ls(line);
    for (std::string c; std::getline(ls, c, ',');) cells.push_back(c);
    for (size_t i = 0; i < cells.size(); ++i)
      if (i != 1 && i != 2) out += cells[i] + ",";
    out += "\n";
  }
  return out;
}

}  // namespace

TEST_CASE("SIGKILL at random moments, then curio resume: the final state is bit-identical to an uninterrupted run") {
  const fs::path ref = fresh_dir("ref");
  const std::vector<std::string> args = train_args(ref);
  const auto t0 = std::chrono::steady_clock::now();
  REQUIRE(finish(spawn(args, ref.string() + ".log")) == 0);
  const double ref_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const std::string ref_digest = digest(ref);
  REQUIRE(ref_digest.starts_with("digest: "));
  const std::string ref_rows = progress_rows(ref);

  const char* env_trials = std::getenv("CURIO_KILL_TRIALS");
  const int trials = env_trials ? std::atoi(env_trials) : 5;
  std::mt19937_64 gen(20261214);
  int identical = 0;
  for (int t = 0; t < trials; ++t) {
    const fs::path dir = fresh_dir("trial" + std::to_string(t));
    const std::vector<std::string> a = train_args(dir);
    const fs::path log = dir.string() + ".log";
    // the first trials kill inside a checkpoint write and between rename and LATEST; the rest
    // at a uniformly random moment of the run
    std::string fault;
    double kill_after = -1;
    if (t % 3 == 0) fault = "kill-in-checkpoint:" + std::to_string(1 + (t / 3) % 9);
    else if (t % 3 == 1) fault = "kill-after-publish:" + std::to_string(1 + (t / 3) % 9);
    else kill_after = std::uniform_real_distribution<double>(0.0, ref_seconds)(gen);
    const int first = finish(spawn(a, log, fault), kill_after);
    INFO("trial " << t << ": fault '" << fault << "', kill after " << kill_after << " s, first exit " << first);
    // what the killed run left is readable: curves.h5 up to its last flush
    if (fs::exists(dir / "curves.h5"))
      CHECK(capture(std::string(CURIO_BINARY) + " info " + (dir / "curves.h5").string()).find("curio.curves") !=
            std::string::npos);
    // resume until the run completes; one more random kill during the first resume
    int code = finish(spawn({"resume", dir.string()}, log),
                      std::uniform_real_distribution<double>(0.0, ref_seconds)(gen));
    for (int k = 0; k < 5 && code != 0; ++k) code = finish(spawn({"resume", dir.string()}, log));
    INFO(read_text(log));
    REQUIRE(code == 0);
    const std::string d = digest(dir);
    CHECK(d == ref_digest);
    CHECK(progress_rows(dir) == ref_rows);
    const auto rows_line = [](const fs::path& run) {
      const std::string info = capture(std::string(CURIO_BINARY) + " info " + (run / "curves.h5").string());
      const auto at = info.find("\nrows");
      return at == std::string::npos ? std::string("?") : info.substr(at, info.find('\n', at + 1) - at);
    };
    CHECK(rows_line(dir) == rows_line(ref));
    // no temporary files survive a completed resume
    for (const auto& e : fs::directory_iterator(dir / "checkpoints"))
      CHECK(e.path().filename().string().find(".tmp") == std::string::npos);
    if (d == ref_digest && progress_rows(dir) == ref_rows) ++identical;
    fs::remove_all(dir);
    fs::remove(log);
  }
  MESSAGE("bit-identical after kill + resume: " << identical << " of " << trials << " trials");
  CHECK(identical == trials);
  fs::remove_all(ref);
  fs::remove(ref.string() + ".log");
}

TEST_CASE("resume skips a damaged latest checkpoint and continues from the one before") {
  const fs::path dir = fresh_dir("fallback");
  const std::vector<std::string> a = train_args(dir, {"--set", "run.steps=1200"});
  REQUIRE(finish(spawn(a, dir.string() + ".log")) == 0);
  const fs::path last = dir / "checkpoints" / "ckpt-000000001200.h5";
  REQUIRE(fs::exists(last));
  const std::string info_digest = std::string(CURIO_BINARY) + " info --digest " + last.string();
  const std::string intact = capture(info_digest);
  REQUIRE(intact.starts_with("digest: "));
  // damage the newest checkpoint, then resume: the run is complete at 1200 steps, but resume must
  // first get past the damaged file (reported) to the checkpoint at 900, and retraining to 1200
  // must replace the damaged file, not keep it (LATEST names it)
  {
    std::fstream f(last, std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(static_cast<std::streamoff>(fs::file_size(last) - 100));
    f.write("garbage", 7);
  }
  REQUIRE_FALSE(capture(info_digest).starts_with("digest: "));
  const std::string out = capture(std::string(CURIO_BINARY) + " resume " + dir.string());
  CHECK(out.find("skipping " + last.string()) != std::string::npos);
  CHECK(out.find("checksum mismatch") != std::string::npos);
  CHECK(out.find("continuing " + dir.string() + " from step 900") != std::string::npos);
  CHECK(std::count(out.begin(), out.end(), '\n') > 2);
  CHECK(capture(info_digest) == intact);
  // the same for a checkpoint truncated to 0 bytes
  fs::resize_file(last, 0);
  const std::string out2 = capture(std::string(CURIO_BINARY) + " resume " + dir.string());
  CHECK(out2.find("continuing " + dir.string() + " from step 900") != std::string::npos);
  CHECK(capture(info_digest) == intact);
  CHECK(read_text(dir / "checkpoints" / "LATEST") == "ckpt-000000001200.h5\n");
  fs::remove_all(dir);
  fs::remove(dir.string() + ".log");
}

TEST_CASE("curio info: a readable summary, the digest, and clean rejection of bad files") {
  const fs::path dir = fresh_dir("info");
  const std::vector<std::string> a = train_args(dir, {"--set", "run.steps=600", "--set", "replay.snapshot=true"});
  REQUIRE(finish(spawn(a, dir.string() + ".log")) == 0);
  const std::string ck = (dir / "checkpoints" / "ckpt-000000000600.h5").string();
  const std::string bin = std::string(CURIO_BINARY);
  std::string out = capture(bin + " info " + ck);
  for (const char* s : {"curio.checkpoint (schema version 1)", "sealed, SHA-256 verified", "Hopper-v4", "sac",
                        "env steps        600", "600 of 5000 transitions", "config:"})
    CHECK(out.find(s) != std::string::npos);
  out = capture(bin + " info --digest " + ck);
  CHECK(out.size() == std::string("digest: ").size() + 64 + 1);
  CHECK(capture(bin + " info " + (dir / "curves.h5").string()).find("curio.curves") != std::string::npos);
  CHECK(capture(bin + " info " + (dir / "policy.h5").string()).find("curio.policy") != std::string::npos);
  CHECK(capture(bin + " info " + (dir / "replay-600.h5").string()).find("curio.replay") != std::string::npos);

  // bad files: a message naming the file and the problem, exit code 2, never a signal
  const fs::path bad = dir / "bad.h5";
  auto rc = [&](const std::string& args) {
    const int status = std::system((bin + " " + args + " > /dev/null 2>&1").c_str());
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  };
  fs::copy_file(ck, bad);
  fs::resize_file(bad, fs::file_size(bad) / 2);
  CHECK(capture(bin + " info " + bad.string()).find("(truncated)") != std::string::npos);
  CHECK(rc("info " + bad.string()) == 2);
  std::ofstream(bad, std::ios::trunc) << "random text";
  CHECK(capture(bin + " info " + bad.string()).find("is not an HDF5 file") != std::string::npos);
  CHECK(rc("info --digest " + bad.string()) == 2);
  CHECK(capture(bin + " info --digest " + (dir / "curves.h5").string()).find("not sealed") != std::string::npos);

  // export-replay writes the same rows from the newest checkpoint
  out = capture(bin + " export-replay " + dir.string() + " --out " + (dir / "exported.h5").string());
  CHECK(out.find("600 transitions, step 600") != std::string::npos);

  // the files read in Python the way D4RL and plotting users read them
  if (fs::exists("/usr/bin/python3")) {
    const std::string py = "/usr/bin/python3 " + std::string(CURIO_SOURCE_DIR) + "/scripts/";
    out = capture(py + "check_replay.py " + (dir / "replay-600.h5").string());
    CHECK(out.find("\"n\": 600") != std::string::npos);
    const std::string exported = capture(py + "check_replay.py " + (dir / "exported.h5").string());
    CHECK(exported.find("\"n\": 600") != std::string::npos);
    const fs::path png = dir / "curves.png";
    capture(py + "plot_curves.py " + dir.string() + " --out " + png.string());
    CHECK(fs::exists(png));
    CHECK(fs::file_size(png) > 1000);
  }
  fs::remove_all(dir);
  fs::remove(dir.string() + ".log");
}

TEST_CASE("a run killed on 1 thread and resumed with --threads 2 ends in the 1-thread run's state") {
  const fs::path ref = fresh_dir("threads_ref"), dir = fresh_dir("threads_resumed");
  const std::vector<std::string> a = train_args(ref), b = train_args(dir);
  REQUIRE(finish(spawn(a, ref.string() + ".log")) == 0);
  CHECK(finish(spawn(b, dir.string() + ".log", "kill-after-publish:3")) == -SIGKILL);
  REQUIRE(finish(spawn({"resume", dir.string(), "--threads", "2"}, dir.string() + ".log")) == 0);
  CHECK(digest(dir) == digest(ref));
  CHECK(progress_rows(dir) == progress_rows(ref));
  // the checkpoint written by the resumed process records the threads it ran with
  CHECK(capture(std::string(CURIO_BINARY) + " info " + (dir / "checkpoints" / "ckpt-000000003000.h5").string())
            .find("learner_threads = 2") != std::string::npos);
  for (const auto& p : {ref, dir}) {
    fs::remove_all(p);
    fs::remove(p.string() + ".log");
  }
}

TEST_CASE("wall-clock checkpoints (checkpoint.minutes) resume to the same state as step-based ones") {
  const fs::path ref = fresh_dir("minutes_ref"), dir = fresh_dir("minutes_resumed");
  const std::vector<std::string> a = train_args(ref);
  const std::vector<std::string> b = train_args(
      dir, {"--set", "checkpoint.interval=0", "--set", "checkpoint.minutes=0.0005", "--set", "checkpoint.keep=1000"});
  REQUIRE(finish(spawn(a, ref.string() + ".log")) == 0);
  CHECK(finish(spawn(b, dir.string() + ".log", "kill-after-publish:2")) == -SIGKILL);
  // the two time-based checkpoints are at steps no interval would pick
  int n = 0;
  for (const auto& e : fs::directory_iterator(dir / "checkpoints")) n += e.path().extension() == ".h5";
  CHECK(n == 2);
  REQUIRE(finish(spawn({"resume", dir.string()}, dir.string() + ".log")) == 0);
  CHECK(digest(dir) == digest(ref));
  CHECK(progress_rows(dir) == progress_rows(ref));
  for (const auto& p : {ref, dir}) {
    fs::remove_all(p);
    fs::remove(p.string() + ".log");
  }
}

// the exploration algorithms carry more state (intrinsic models, their Adam moments, double
// normaliser statistics, the visitation histogram); MountainCar keeps a visitation histogram
TEST_CASE("sac-bonus, oac, cae-sac and cae-td3: killed and resumed on 2 threads, and run on 2 threads, end in the 1-thread run's state") {
  const std::vector<std::vector<std::string>> variants = {
      {"--algo", "sac-bonus"},
      {"--algo", "sac-bonus", "--set", "intrinsic.model=rnd", "--set", "intrinsic.hidden=[16]"},
      {"--algo", "sac-bonus", "--set", "intrinsic.features=random", "--set", "intrinsic.feature_dim=8"},
      {"--algo", "oac"},
      {"--algo", "cae-sac", "--set", "cae.eta=0.5"},
      {"--algo", "cae-sac", "--set", "cae.mixing=episode", "--set", "cae.kl=sample"},
      {"--algo", "cae-td3", "--set", "cae.intrinsic=model", "--set", "cae.mixing=episode"},
  };
  for (const auto& variant : variants) {
    std::vector<std::string> base = {"train", "--env", "MountainCarContinuous-v0", "--envs", "2", "--steps", "3000",
                                     "--seed", "5", "--set", "algo.hidden=[32,32]", "--set", "algo.batch_size=32",
                                     "--set", "train.learning_starts=400", "--set", "checkpoint.interval=400",
                                     "--set", "eval.interval=1500", "--set", "eval.episodes=1",
                                     "--set", "env.params=max_episode_steps=300", "--set", "run.log_interval=200"};
    base.insert(base.end(), variant.begin(), variant.end());
    std::string name;
    for (const auto& v : variant) name += v + " ";
    INFO(name);
    const fs::path ref = fresh_dir("explore_ref"), killed = fresh_dir("explore_killed"), two = fresh_dir("explore_two");
    const auto with_out = [&](const fs::path& out, std::vector<std::string> extra) {
      std::vector<std::string> a = base;
      a.insert(a.end(), {"--out", out.string()});
      a.insert(a.end(), extra.begin(), extra.end());
      return a;
    };
    REQUIRE(finish(spawn(with_out(ref, {"--threads", "1"}), ref.string() + ".log")) == 0);
    CHECK(finish(spawn(with_out(killed, {"--threads", "1"}), killed.string() + ".log", "kill-after-publish:2")) == -SIGKILL);
    REQUIRE(finish(spawn({"resume", killed.string(), "--threads", "2"}, killed.string() + ".log")) == 0);
    REQUIRE(finish(spawn(with_out(two, {"--threads", "2"}), two.string() + ".log")) == 0);
    const std::string d = digest(ref);
    REQUIRE(d.starts_with("digest: "));
    CHECK(digest(killed) == d);
    CHECK(digest(two) == d);
    CHECK(progress_rows(killed) == progress_rows(ref));
    CHECK(progress_rows(two) == progress_rows(ref));
    // the exploration metrics are logged, and the visitation histogram is in the curves
    CHECK(read_text(ref / "progress.csv").find("explore/coverage") != std::string::npos);
    CHECK(capture(std::string(CURIO_BINARY) + " info " + (ref / "curves.h5").string()).find("curio.curves") != std::string::npos);
    for (const auto& p : {ref, killed, two}) {
      fs::remove_all(p);
      fs::remove(p.string() + ".log");
    }
  }
}
