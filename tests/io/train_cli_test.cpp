// `curio train` / `curio eval` end to end: configuration rejections, --print-config, the run
// directory's files, a clean stop on SIGINT, and evaluation of a finished run.
#include <doctest/doctest.h>

#include "support/io_support.hpp"

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <iterator>
#include <cstdlib>
#include <string>
#include <thread>

namespace fs = std::filesystem;

namespace {

using Result = curio::test::CommandResult;

// curio with arguments: exit code and stdout + stderr
Result run(const std::string& args) { return curio::test::run_command(std::string(CURIO_BINARY) + " " + args); }

fs::path fresh_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("curio_train_test_" + std::to_string(getpid()) + "_" + name);
  fs::remove_all(d);
  return d;
}

int count_lines(const fs::path& p) {
  std::ifstream in(p);
  int n = 0;
  for (std::string l; std::getline(in, l);) ++n;
  return n;
}

// a quick configuration: tiny networks, short warm-up
const std::string kQuick =
    " --set algo.hidden=[16,16] --set algo.batch_size=16 --set train.learning_starts=100"
    " --set eval.episodes=2 --set eval.interval=200 --set run.log_interval=100";

}  // namespace

TEST_CASE("bad configuration values are rejected with the key, the value and the allowed range") {
  const fs::path bad = fresh_dir("bad.toml");
  std::ofstream(bad) << "[algo]\nhidden = [256, \n";
  // each algorithm's keys live in its own section; the pre-registry spelling is pointed to them
  const std::pair<std::string, const char*> cases[] = {
      {"--set algo.gamma=1.5", "out of range [0, 1]"},
      {"--set algo.gamma=1.5", "algo.gamma"},
      {"--set algo.batch_sise=3", "did you mean algo.batch_size"},
      {"--set algo.name=ppo", "sac, td3, sac-bonus, oac, cae-sac, cae-td3"},
      {"--set algo.alpha=0.2", "did you mean sac.alpha"},
      {"--set oac.delta=-1", "oac.delta"},
      {"--set intrinsic.model=icm", "forward, rnd"},
      {"--set visitation.mode=on", "no default plane"},
      {"--set visitation.range=1,2,3", "four numbers"},
      {"--set algo.batch_size=big", "expected an integer"},
      {"--env Hoper-v4", "env 'Hoper-v4' is unknown"},
      {"--env Hopper-v4 --set env.params=healthy_reward=nan", "healthy_reward"},
      {"--config " + bad.string(), "malformed TOML"},
  };
  for (const auto& [args, message] : cases) {
    CAPTURE(args);
    const std::string env = args.find("--env") == std::string::npos && args.find("--config") == std::string::npos
                                ? " --env Pendulum-v1"
                                : "";
    const Result r = run("train" + env + " --out /tmp/x " + args);
    CHECK(r.code != 0);
    CHECK_MESSAGE(r.out.find(message) != std::string::npos, r.out);
  }
  fs::remove(bad);
  const Result r = run("train --print-config");
  CHECK(r.code == 0);
  for (const char* section : {"[sac]", "[td3]", "[intrinsic]", "[bonus]", "[oac]", "[cae]", "[visitation]"})
    CHECK_MESSAGE(r.out.find(section) != std::string::npos, section);
  CHECK(r.out.find("policy_frequency = 2") != std::string::npos);  // TD3's own default
}

TEST_CASE("--print-config prints every key with its documentation, and the output reads back") {
  const Result r = run("train --print-config --env Hopper-v4 --steps 1234 --set algo.tau=0.01");
  REQUIRE(r.code == 0);
  CHECK(r.out.find("[algo]") != std::string::npos);
  CHECK(r.out.find("id = \"Hopper-v4\"") != std::string::npos);
  CHECK(r.out.find("steps = 1234") != std::string::npos);
  CHECK(r.out.find("tau = 0.01") != std::string::npos);
  CHECK(r.out.find("# discount factor") != std::string::npos);
  const fs::path cfg = fresh_dir("printed.toml");
  std::ofstream(cfg) << r.out;
  const Result again = run("train --print-config --config " + cfg.string());
  CHECK(again.code == 0);
  CHECK(again.out == r.out);
  fs::remove(cfg);
}

TEST_CASE("docs/config.md is the schema's current reference (curio train --print-config --markdown)") {
  const Result r = run("train --print-config --markdown");
  REQUIRE(r.code == 0);
  // a row for the task, a run key, an algorithm's own key, each with type, range and default
  CHECK(r.out.find("| `env.id` | string | `\"Pendulum-v1\"` |") != std::string::npos);
  CHECK(r.out.find("| `run.seed` | integer in [0, ") != std::string::npos);
  CHECK(r.out.find("| `cae.beta` | real in [") != std::string::npos);
  std::ifstream in(std::string(CURIO_SOURCE_DIR) + "/docs/config.md");
  REQUIRE(in.good());
  const std::string checked_in((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  // regenerate with: build/release/curio train --print-config --markdown > docs/config.md
  CHECK(checked_in == r.out);
}

TEST_CASE("a run writes config, progress, curves and policy; eval reads it back; the dir is not overwritten") {
  const fs::path dir = fresh_dir("run");
  Result r = run("train --env Pendulum-v1 --algo sac --steps 400 --out " + dir.string() + kQuick);
  REQUIRE(r.code == 0);
  CHECK(r.out.find("curves: ") != std::string::npos);
  for (const char* f : {"config.toml", "progress.csv", "curves.h5", "policy.h5"}) CHECK(fs::exists(dir / f));
  CHECK(count_lines(dir / "progress.csv") == 1 + 4);  // header + a row every 100 steps
  std::ifstream header_in(dir / "progress.csv");
  std::string header;
  std::getline(header_in, header);
  for (const char* col : {"time/env_steps", "time/wall_s", "time/sps", "rollout/ep_return_mean", "eval/return_mean",
                          "eval/return_std", "train/qf1_loss", "train/actor_loss", "train/alpha"})
    CHECK(header.find(col) != std::string::npos);
  r = run("eval " + dir.string() + " --episodes 3");
  CHECK(r.code == 0);
  CHECK(r.out.find("\"episodes\":3") != std::string::npos);
  CHECK(r.out.find("\"updates\":301") != std::string::npos);
  r = run("train --env Pendulum-v1 --steps 400 --out " + dir.string() + kQuick);
  CHECK(r.code != 0);
  CHECK(r.out.find("already holds a run") != std::string::npos);
  fs::remove_all(dir);
}

TEST_CASE("SIGINT stops a run cleanly with its files written") {
  const fs::path dir = fresh_dir("sigint");
  const pid_t pid = fork();
  REQUIRE(pid >= 0);
  if (pid == 0) {
    // child: a long run, its output to a log
    const std::string log = dir.string() + ".log";
    std::freopen(log.c_str(), "w", stdout);
    std::freopen("/dev/null", "w", stderr);
    execl(CURIO_BINARY, CURIO_BINARY, "train", "--env", "Pendulum-v1", "--steps", "100000000", "--out", dir.c_str(),
          "--set", "algo.hidden=[16,16]", "--set", "algo.batch_size=16", "--set", "train.learning_starts=100", "--set",
          "run.log_interval=200", "--set", "eval.interval=1000", "--set", "eval.episodes=1", nullptr);
    _exit(127);
  }
  // wait until the run has written rows past its first evaluation (step 1000), then interrupt it
  for (int i = 0; i < 400 && count_lines(dir / "progress.csv") < 8; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  kill(pid, SIGINT);
  int status = 0;
  waitpid(pid, &status, 0);
  CHECK(WIFEXITED(status));
  CHECK(WEXITSTATUS(status) == 128 + SIGINT);  // stopped by a signal, files written
  CHECK(count_lines(dir / "progress.csv") >= 3);
  CHECK(fs::exists(dir / "checkpoints" / "LATEST"));
  CHECK(fs::exists(dir / "policy.h5"));
  CHECK(fs::exists(dir / "curves.h5"));
  const Result r = run("eval " + dir.string() + " --episodes 1");
  CHECK(r.code == 0);
  // the closing line names the step of the last evaluation, not the step of the stop
  std::ifstream in(dir.string() + ".log");
  const std::string text((std::istreambuf_iterator<char>(in)), {});
  const auto at = text.find("last evaluation at step ");
  REQUIRE(at != std::string::npos);
  const long long eval_step = std::atoll(text.c_str() + at + 24);
  CHECK(eval_step >= 1000);
  CHECK(eval_step % 1000 == 0);
  fs::remove_all(dir);
  fs::remove(dir.string() + ".log");
}

TEST_CASE("storage faults end a run with one line and an exit code, never a signal; the run resumes") {
  const fs::path dir = fresh_dir("fsize");
  // a 300 KiB file size limit: curves.h5 outgrows it first
  const std::string train = std::string(CURIO_BINARY) + " train --env Pendulum-v1 --steps 2000 --out " + dir.string() +
                            kQuick + " --set checkpoint.interval=1000 --set algo.hidden=[64,64]";
  Result r = curio::test::run_command("ulimit -f 300; " + train);
  INFO(r.out);
  CHECK(r.code == 2);
  CHECK(r.out.find("could not write " + (dir / "curves.h5").string() + ": file size limit exceeded") != std::string::npos);
  CHECK(r.out.find("the run has no checkpoint yet") != std::string::npos);
  CHECK(r.out.find("curio resume " + dir.string()) != std::string::npos);
  CHECK(r.out.find("errno") == std::string::npos);  // HDF5's dump is not the message
  // with the limit gone, the same run continues (from step 0: it had no checkpoint yet)
  r = run("resume " + dir.string());
  CHECK(r.code == 0);
  CHECK(fs::exists(dir / "checkpoints" / "ckpt-000000002000.h5"));
  fs::remove_all(dir);
}
