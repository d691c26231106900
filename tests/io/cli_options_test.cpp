// Every option of every command given malformed values: the answer is always a named error (exit
// 2, or CLI11's own usage error) or a correct run — never "internal error" (exit 3), a signal, or
// a hang. Each command gets arguments that make a valid value finish at once (tiny budgets, a
// missing run directory), so only the option under test varies.
#include <doctest/doctest.h>

#include "support/io_support.hpp"

#include <sys/stat.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

namespace fs = std::filesystem;

namespace {

struct Command {
  std::string name;                  // "train", "bench env"
  std::string base;                  // arguments that keep a valid run short
  std::vector<std::string> options;  // value-taking options ("" for the positional argument)
};

std::string quoted(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

}  // namespace

TEST_CASE("every command's options with malformed values: a named error or a run, never an internal error") {
  const fs::path d = fs::temp_directory_path() / ("curio_cli_options_test_" + std::to_string(getpid()));
  fs::remove_all(d);
  fs::create_directories(d / "empty-dir");
  const std::string acts = (d / "a.csv").string(), study = (d / "s.toml").string();
  std::ofstream(acts) << "0.1\n-0.2\n";
  std::ofstream(study) << "[study]\nname = \"s\"\nenvs = [\"Pendulum-v1\"]\nalgos = [\"sac\"]\nseeds = 1\nsteps = 10\n";
  const std::string fifo = (d / "fifo").string();
  REQUIRE(mkfifo(fifo.c_str(), 0600) == 0);
  const std::string missing = (d / "missing").string();
  const std::vector<Command> commands = {
      {"rollout", "--env PendulumSwingup-v1 --actions " + acts,
       {"--env", "--actions", "--seed", "--reset-noise", "--param", "--qpos", "--qvel"}},
      {"train", "--env Pendulum-v1 --steps 30 --set eval.episodes=1 --out " + (d / "run").string(),
       {"--config", "--env", "--algo", "--steps", "--seed", "--envs", "--threads", "--out", "--set"}},
      {"resume", missing, {"", "--threads"}},
      {"export-replay", missing, {"", "--out"}},
      {"eval", missing, {"", "--episodes", "--seed"}},
      {"info", "", {""}},
      {"study", study + " --status", {"", "--jobs", "--threads-per-run", "--shard", "--archive", "--out"}},
      {"bench env", "--env Pendulum-v1 --seconds 0.01 --rounds 1 --threads 1 --envs 2",
       {"--env", "--envs", "--threads", "--seconds", "--repeats", "--rounds", "--seed", "--batch-size"}},
      {"bench update", "--seconds 0.01 --rounds 1 --hidden 8,8 --batch 8 --threads 1 --replay 64",
       {"--algo", "--obs-dim", "--act-dim", "--hidden", "--batch", "--threads", "--shards", "--seconds", "--repeats",
        "--rounds", "--seed", "--replay", "--set", "--baseline"}},
      {"bench train", "--env Pendulum-v1 --steps 20 --warmup 10 --hidden 8,8 --batch 8 --envs 1 --threads 1 --repeats 1",
       {"--env", "--algo", "--hidden", "--batch", "--shards", "--steps", "--warmup", "--envs", "--threads",
        "--updates-per-step", "--repeats", "--seed"}},
      {"bench checkpoint", "--env Pendulum-v1 --transitions 100 --repeats 1 --dir " + (d / "bench-ckpt").string(),
       {"--env", "--algo", "--transitions", "--repeats", "--dir"}},
  };
  const std::vector<std::string> values = {"",   "abc", "-1",  "0",    "nan",  "inf",   "1e400", "99999999999999999999",
                                           "1,2,3", "a=b", "[1,", (d / "empty-dir").string(), fifo, missing};
  int runs = 0;
  for (const Command& c : commands)
    for (const std::string& opt : c.options)
      for (const std::string& v : values) {
        // a positional argument is the value itself; an option is --name=value (so that values
        // starting with '-' are values)
        const std::string arg = opt.empty() ? quoted(v) : quoted(opt + "=" + v);
        const std::string cmd = "timeout 60 " + std::string(CURIO_BINARY) + " " + c.name + " " + c.base + " " + arg;
        CAPTURE(cmd);
        const auto r = curio::test::run_command(cmd);
        INFO(r.out);
        CHECK((r.code == 0 || r.code == 2));  // done or a named error: never 3 (internal), 124 (a
                                               // hang: timeout), CLI11's own codes or a signal
        CHECK(r.out.find("internal error") == std::string::npos);
        ++runs;
        fs::remove_all(d / "run");
      }
  MESSAGE(runs << " invocations");
  fs::remove_all(d);
}
