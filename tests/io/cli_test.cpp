// The curio executable end to end: exit codes, messages and the rollout CSV format.
#include <doctest/doctest.h>

#include "support/io_support.hpp"

#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iterator>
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

// the numbers of one CSV row from column `from` on
std::vector<double> cells(const std::string& line, size_t from) {
  std::vector<double> v;
  std::istringstream in(line);
  size_t k = 0;
  for (std::string c; std::getline(in, c, ','); ++k)
    if (k >= from) v.push_back(std::stod(c));
  return v;
}

std::string joined(const std::vector<double>& v, size_t from, size_t n) {
  std::string s;
  char cell[40];
  for (size_t i = from; i < from + n; ++i) {
    std::snprintf(cell, sizeof(cell), "%s%.9g", i > from ? "," : "", v[i]);
    s += cell;
  }
  return s;
}

TEST_CASE("curio rollout --qpos/--qvel: a state read from one rollout's observation continues it") {
  // tasks whose observation holds the whole qpos and qvel (HalfCheetah with rootx kept)
  struct Case {
    const char* env;
    std::string extra;
    size_t nq, nv;
  };
  const Case cases[] = {{"BallInCupCatch-v1", "", 4, 4},
                        {"HalfCheetah-v4", " --param exclude_current_positions_from_observation=0", 9, 9}};
  for (const Case& c : cases) {
    CAPTURE(c.env);
    const size_t act_dim = std::string(c.env) == "HalfCheetah-v4" ? 6 : 2;
    std::string acts_text;
    for (int t = 0; t < 20; ++t) {
      for (size_t j = 0; j < act_dim; ++j) {
        if (j) acts_text += ',';
        acts_text += std::to_string(0.8 * std::sin(0.7 * t + 1.3 * static_cast<double>(j)));
      }
      acts_text += "\n";
    }
    std::string tail_text;
    {
      std::istringstream in(acts_text);
      int t = 0;
      for (std::string l; std::getline(in, l); ++t)
        if (t >= 10) tail_text += l + "\n";
    }
    const std::string all = temp_file("rt_all.csv", acts_text), tail = temp_file("rt_tail.csv", tail_text);
    const Result a = run("rollout --env " + std::string(c.env) + " --actions " + all + " --seed 4" + c.extra);
    REQUIRE(a.code == 0);
    const auto la = lines(a.out);
    REQUIRE(la.size() == 21);
    const auto state = cells(la[10], 4);  // the observation after step 9: qpos then qvel
    const Result b = run("rollout --env " + std::string(c.env) + " --actions " + tail + " --seed 99 --qpos " +
                         joined(state, 0, c.nq) + " --qvel " + joined(state, c.nq, c.nv) + c.extra);
    REQUIRE(b.code == 0);
    const auto lb = lines(b.out);
    REQUIRE(lb.size() == 11);
    // the printed state is rounded to float; 10 steps later it still agrees closely
    for (int t = 0; t < 10; ++t) {
      CAPTURE(t);
      const auto ra = cells(la[static_cast<size_t>(11 + t)], 4), rb = cells(lb[static_cast<size_t>(1 + t)], 4);
      REQUIRE(ra.size() == rb.size());
      for (size_t i = 0; i < ra.size(); ++i) CHECK(rb[i] == doctest::Approx(ra[i]).epsilon(1e-3).scale(1e-3));
    }
  }
  // wrong lengths, non-finite values and tasks without MuJoCo state are named errors
  const std::string z = temp_file("rt_zero.csv", "0\n0\n");
  Result r = run("rollout --env PendulumSwingup-v1 --actions " + z + " --qpos 0.1,0.2");
  CHECK(r.code == 2);
  CHECK(r.out.find("--qpos has 2 values; PendulumSwingup-v1 has qpos of size 1") != std::string::npos);
  r = run("rollout --env PendulumSwingup-v1 --actions " + z + " --qvel nan");
  CHECK(r.code == 2);
  CHECK(r.out.find("--qvel: value 0 is not finite") != std::string::npos);
  r = run("rollout --env Pendulum-v1 --actions " + z + " --qpos 0.1");
  CHECK(r.code == 2);
  CHECK(r.out.find("Pendulum-v1 is not a MuJoCo task") != std::string::npos);
  // the pendulum released from 0.3 rad at rest falls away from upright: reward 0, angle grows
  r = run("rollout --env PendulumSwingup-v1 --actions " + z + " --qpos 0.3 --qvel 0");
  REQUIRE(r.code == 0);
  const auto lp = lines(r.out);
  REQUIRE(lp.size() == 3);
  const auto o = cells(lp[1], 4);
  CHECK(std::atan2(o[1], o[0]) > 0.3);
  CHECK(o[2] > 0.0);
  CHECK(cells(lp[1], 1)[0] == 0.0);
}

TEST_CASE("a run that cannot fit in memory is refused before anything is created, naming the estimate") {
  const std::string dir = "/tmp/curio_cli_test_" + std::to_string(getpid()) + "_huge";
  for (const char* set : {"train.buffer_size=1000000000000", "algo.hidden=[65536,65536]"}) {
    CAPTURE(set);
    const Result r = run("train --env Pendulum-v1 --steps 100 --out " + dir + " --set " + set);
    CHECK(r.code == 2);
    CHECK(r.out.find("the run needs about") != std::string::npos);
    CHECK(r.out.find("GiB of memory") != std::string::npos);
    CHECK(r.out.find("internal error") == std::string::npos);
    CHECK(access(dir.c_str(), F_OK) != 0);  // no run directory
  }
}

TEST_CASE("--out that is a file or a directory of the user's, and curio info on a FIFO: named errors, nothing overwritten") {
  const std::string base = "/tmp/curio_cli_test_" + std::to_string(getpid());
  const std::string file = temp_file("plain.txt", "mine\n");
  Result r = run("train --env Pendulum-v1 --steps 100 --out " + file);
  CHECK(r.code == 2);
  CHECK(r.out.find("is not a directory") != std::string::npos);
  const std::string dir = base + "_mine";
  std::system(("mkdir -p " + dir).c_str());
  std::ofstream(dir + "/config.toml") << "# the user's own file\n";
  r = run("train --env Pendulum-v1 --steps 100 --out " + dir);
  CHECK(r.code == 2);
  CHECK(r.out.find("holds a config.toml that is not this run's") != std::string::npos);
  std::ifstream in(dir + "/config.toml");
  std::string kept((std::istreambuf_iterator<char>(in)), {});
  CHECK(kept == "# the user's own file\n");
  const std::string fifo = base + "_fifo";
  REQUIRE(mkfifo(fifo.c_str(), 0600) == 0);
  r = curio::test::run_command("timeout 20 " + std::string(CURIO_BINARY) + " info " + fifo);
  CHECK(r.code == 2);
  CHECK(r.out.find("is not a regular file") != std::string::npos);
  std::system(("rm -rf " + dir + " " + fifo + " " + file).c_str());
}

TEST_CASE("curio info on unsealed files that crash or hang libhdf5: a named error (the read runs in a child first)") {
  const std::string dir = std::string(CURIO_SOURCE_DIR) + "/tests/fuzz/corpus/";
  for (const char* f : {"curves/crash-7b8442c09e6d3d3ef8db740ca1dd7f168d8bea6a",
                        "replay_snapshot/timeout-6e79ee4dd6ad1dd014f66547503d3be2fd8169b5"}) {
    CAPTURE(f);
    const Result r = curio::test::run_command("CURIO_HDF5_CHILD_SECONDS=2 " + std::string(CURIO_BINARY) + " info " + dir + f);
    CHECK(r.code == 2);
    CHECK(r.out.find("damaged: libhdf5") != std::string::npos);
  }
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
