// The curio executable end to end: exit codes, messages and the rollout CSV format.
#include <doctest/doctest.h>

#include "support/io_support.hpp"

#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace {

using Result = curio::test::CommandResult;

// curio with arguments: exit code and stdout + stderr
Result run(const std::string& args) { return curio::test::run_command(std::string(CURIO_BINARY) + " " + args); }

std::string temp_file(const std::string& name, const std::string& content) {
  const std::string path = "/tmp/curio_cli_test_" + std::to_string(getpid()) + "_" + name;
  std::ofstream(path) << content;
  return path;
}

std::vector<std::string> lines(const std::string& s) {
  std::vector<std::string> out;
  std::istringstream in(s);
  for (std::string l; std::getline(in, l);) out.push_back(l);
  return out;
}

}  // namespace

TEST_CASE("curio envs lists every task with dimensions and limits") {
  const Result r = run("envs");
  CHECK(r.code == 0);
  CHECK(r.out.find("HalfCheetah-v4") != std::string::npos);
  CHECK(r.out.find("Pendulum-v1") != std::string::npos);
  CHECK(r.out.find("[-2, 2]") != std::string::npos);
}

TEST_CASE("curio rollout writes one CSV row per step and stops at the end of the episode") {
  const std::string acts = temp_file("pend.csv", "0.5\n-1\n2\n");
  const Result r = run("rollout --env Pendulum-v1 --actions " + acts + " --reset-noise 0");
  REQUIRE(r.code == 0);
  const auto ls = lines(r.out);
  REQUIRE(ls.size() == 4);
  CHECK(ls[0] == "step,reward,terminated,truncated,obs0,obs1,obs2");
  // upright at rest with torque 0.5: cost 0.001 * 0.25
  CHECK(ls[1].rfind("0,-0.000250000012,0,0,", 0) == 0);

  // MountainCar reaching the goal stops at the terminal step
  std::string pump;
  for (int i = 0; i < 999; ++i) pump += "1\n";
  const std::string acts2 = temp_file("mcc.csv", pump);
  const Result r2 = run("rollout --env MountainCarContinuous-v0 --actions " + acts2 + " --param max_episode_steps=50");
  REQUIRE(r2.code == 0);
  const auto ls2 = lines(r2.out);
  REQUIRE(ls2.size() == 51);  // header + 50 steps, the last one truncated
  CHECK(ls2.back().find(",0,1,") != std::string::npos);
}

TEST_CASE("bad input gets a message naming what was wrong and a non-zero exit") {
  const std::string bad = temp_file("bad.csv", "0.1,0.2,0.3,0.4,0.5,0.6\n0.1,0.2\n");
  Result r = run("rollout --env HalfCheetah-v4 --actions " + bad);
  CHECK(r.code != 0);
  CHECK(r.out.find("row 2 has 2 values, expected 6") != std::string::npos);
  r = run("rollout --env Hoper-v4 --actions " + bad);
  CHECK(r.code != 0);
  CHECK(r.out.find("env 'Hoper-v4' is unknown; known:") != std::string::npos);
  r = run("rollout --env HalfCheetah-v4 --actions /nonexistent.csv");
  CHECK(r.code != 0);
  CHECK(r.out.find("/nonexistent.csv") != std::string::npos);
  r = run("rollout --env HalfCheetah-v4 --actions " + bad + " --param nope=1");
  CHECK(r.code != 0);
  CHECK(r.out.find("unknown parameter 'nope'") != std::string::npos);
  r = run("bench env --env HalfCheetah-v4 --envs 0 --threads 1 --seconds 0.1");
  CHECK(r.code != 0);
  CHECK(r.out.find("--envs") != std::string::npos);
  r = run("bench env --env Nope-v0 --threads 1 --seconds 0.1");
  CHECK(r.code != 0);
  CHECK(r.out.find("env 'Nope-v0' is unknown") != std::string::npos);
}

TEST_CASE("curio bench env prints JSON lines with the same-run baseline") {
  const Result r = run("bench env --env HalfCheetah-v4 --envs 4 --threads 1 --seconds 0.2");
  REQUIRE(r.code == 0);
  for (const char* key : {"\"env_steps_per_s\":", "\"physics_steps_per_s\":", "\"raw_physics_steps_per_s\":",
                          "\"ratio\":", "\"threads\":1", "\"envs\":4", "\"build_flags\":"})
    CHECK(r.out.find(key) != std::string::npos);
}
