// `curio study` end to end: a killed study resumes without re-running its finished runs, and the
// aggregates do not depend on how many runs went at once; study files are checked; one process
// per run directory; an archive of finished runs aggregates as the runs do and a study continued
// from it runs only what is missing.
#include <doctest/doctest.h>

#include "support/io_support.hpp"

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <set>
#include <cmath>
#include <string>
#include <thread>

#include "io/files/curves.hpp"
#include "io/files/hdf5.hpp"
#include "io/files/run_lock.hpp"
#include "io/study/study.hpp"

namespace fs = std::filesystem;
using curio::test::run_command;

namespace {

fs::path fresh_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("curio_study_test_" + std::to_string(getpid()) + "_" + name);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

// a small grid: 2 tasks x 2 algorithms x 2 seeds of tiny runs
void write_study(const fs::path& file, const std::string& name) {
  std::ofstream out(file);
  out << "[study]\nname = \"" << name << "\"\n"
      << "envs = [\"Pendulum-v1\", \"MountainCarContinuous-v0\"]\nalgos = [\"sac\", \"oac\"]\nseeds = 2\nsteps = 800\n"
      << "set = [\"algo.hidden=[16,16]\", \"algo.batch_size=16\", \"train.learning_starts=200\", \"eval.interval=200\","
         " \"eval.episodes=2\", \"env.params=max_episode_steps=100\", \"run.log_interval=100\", \"checkpoint.interval=200\"]\n"
      << "[[variant]]\nname = \"sac-fixed\"\nalgo = \"sac\"\nset = [\"sac.autotune=false\", \"sac.alpha=0.1\"]\n"
      << "[report]\nlast_k = 2\nbootstrap = 500\n";
}

// a study of tiny runs (300 steps, small networks): the tasks, seeds and [report] text given
void write_tiny_study(const fs::path& file, const std::string& name, const std::string& envs, int seeds,
                      const std::string& report) {
  std::ofstream out(file);
  out << "[study]\nname = \"" << name << "\"\nenvs = [" << envs << "]\nalgos = [\"sac\"]\nseeds = " << seeds
      << "\nsteps = 300\n"
      << "set = [\"algo.hidden=[16,16]\", \"algo.batch_size=16\", \"train.learning_starts=100\", \"eval.interval=300\","
         " \"eval.episodes=2\", \"env.params=max_episode_steps=100\", \"checkpoint.interval=300\"]\n"
      << "[report]\n" << report;
}

std::string read_text(const fs::path& p) {
  std::ifstream in(p);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

std::string cmd(const std::string& args) { return std::string(CURIO_BINARY) + " " + args; }

// every aggregate dataset of a study.h5, as text
std::string aggregates(const fs::path& h5) {
  const curio::h5::File f = curio::h5::File::open_read(h5.string());
  std::string out;
  const std::string root = "aggregate/";
  for (const std::string& env : f.list("aggregate"))
    for (const std::string& v : f.list(root + env))
      for (const std::string& k : f.list(root + env + "/" + v)) {
        const std::string p = root + env + "/" + v + "/" + k;
        out += p + ":";
        if (k == "steps" || k == "seeds")
          for (auto x : f.read<std::int64_t>(p)) out.append(" ").append(std::to_string(x));
        else
          for (double x : f.read<double>(p)) out.append(" ").append(std::to_string(x));
        out += "\n";
      }
  return out;
}

// modification times of every finished run's final checkpoint (finished runs are never run
// again). Not policy.h5: a run writes it at every evaluation, so a killed run may have one too.
std::map<std::string, fs::file_time_type> finished(const fs::path& study) {
  std::map<std::string, fs::file_time_type> out;
  if (!fs::exists(study)) return out;
  for (const auto& e : fs::recursive_directory_iterator(study))
    if (e.path().filename() == "ckpt-000000000800.h5") out[e.path().string()] = fs::last_write_time(e.path());
  return out;
}

}  // namespace

TEST_CASE("a killed study resumes without re-running finished runs; 1 job and 2 jobs give the same aggregates") {
  const fs::path a = fresh_dir("jobs1"), b = fresh_dir("jobs2");
  write_study(a / "s.toml", "grid");
  write_study(b / "s.toml", "grid");
  // study a on one job, killed (SIGTERM) part-way, then resumed
  const pid_t pid = fork();
  REQUIRE(pid >= 0);
  if (pid == 0) {
    std::freopen((a / "first.log").c_str(), "w", stdout);
    std::freopen((a / "first.log").c_str(), "a", stderr);
    execl(CURIO_BINARY, CURIO_BINARY, "study", (a / "s.toml").c_str(), "--jobs", "1", "--no-plots", nullptr);
    _exit(127);
  }
  // wait until some runs are finished, then stop the study
  for (int k = 0; k < 600 && finished(a / "grid").size() < 3; ++k) std::this_thread::sleep_for(std::chrono::milliseconds(100));
  kill(pid, SIGTERM);
  int status = 0;
  waitpid(pid, &status, 0);
  CHECK(WIFEXITED(status));
  CHECK(WEXITSTATUS(status) == 128 + SIGTERM);
  const auto before = finished(a / "grid");
  REQUIRE(before.size() >= 3);
  REQUIRE(before.size() < 12);
  const std::string status_text = run_command(cmd("study " + (a / "s.toml").string() + " --status")).out;
  CHECK(curio::test::contains(status_text, "done " + std::to_string(before.size())));
  auto r = run_command(cmd("study " + (a / "s.toml").string() + " --jobs 1 --no-plots"));
  INFO(r.out);
  REQUIRE(r.code == 0);
  CHECK(curio::test::contains(r.out, "12 of 12 runs finished"));
  const auto after = finished(a / "grid");
  CHECK(after.size() == 12);
  for (const auto& [path, when] : before) CHECK_MESSAGE(after.at(path) == when, path << " was run again");
  // study b in one go on two jobs
  r = run_command(cmd("study " + (b / "s.toml").string() + " --jobs 2 --no-plots"));
  REQUIRE(r.code == 0);
  const std::string agg = aggregates(a / "grid" / "study.h5");
  CHECK(agg.find("aggregate/MountainCarContinuous-v0/oac/final_iqm") != std::string::npos);
  CHECK(agg == aggregates(b / "grid" / "study.h5"));
#ifdef CURIO_MPIEXEC
  // and with two MPI worker ranks (rank 0 assigns the runs); CI runs as root
  const fs::path c = fresh_dir("mpi");
  write_study(c / "s.toml", "grid");
  r = run_command(std::string(CURIO_MPIEXEC) + " -np 3 --oversubscribe --allow-run-as-root " + cmd("study " + (c / "s.toml").string() + " --no-plots"));
  INFO(r.out);
  REQUIRE(r.code == 0);
  CHECK(curio::test::contains(r.out, "rank 1 runs"));
  CHECK(curio::test::contains(r.out, "rank 2 runs"));
  CHECK(agg == aggregates(c / "grid" / "study.h5"));
  fs::remove_all(c);
#endif
  // the Markdown names every variant and the solved threshold
  const std::string md = read_text(a / "grid" / "results.md");
  for (const char* s : {"| sac |", "| oac |", "| sac-fixed |", "final ≥ 90.00", "State coverage"}) CHECK_MESSAGE(curio::test::contains(md, s), s);
  fs::remove_all(a);
  fs::remove_all(b);
}

TEST_CASE("normalised scores: 100 (x - random) / (reference - random) against the registry's Tianshou SAC reference") {
  const fs::path dir = fresh_dir("normalised");
  const fs::path file = dir / "n.toml";
  write_tiny_study(file, "n", "\"Hopper-v4\", \"Pendulum-v1\"", 2, "bootstrap = 500\nreference_steps = 100000\n");
  const auto r = run_command(cmd("study " + file.string() + " --no-plots"));
  REQUIRE_MESSAGE(r.code == 0, r.out);
  const curio::h5::File f = curio::h5::File::open_read((dir / "n" / "study.h5").string());
  const curio::h5::Group g = f.open_group("aggregate/Hopper-v4");
  const double rnd = g.read_real_attr("random_return"), ref = g.read_real_attr("reference_return");
  CHECK(ref == 2613.0);
  // uniform actions topple the hopper within a few dozen steps: a small positive return
  CHECK(rnd > 0);
  CHECK(rnd < 200);
  const auto fin = f.read<double>("aggregate/Hopper-v4/sac/final");
  const auto norm = f.read<double>("aggregate/Hopper-v4/sac/final_normalised");
  REQUIRE(fin.size() == 2);
  REQUIRE(norm.size() == 2);
  for (size_t i = 0; i < 2; ++i) CHECK(norm[i] == doctest::Approx(100 * (fin[i] - rnd) / (ref - rnd)).epsilon(1e-12));
  // Pendulum has no published reference: no normalisation
  CHECK_FALSE(f.open_group("aggregate/Pendulum-v1").has_attr("random_return"));
  CHECK_FALSE(f.exists("aggregate/Pendulum-v1/sac/final_normalised"));
  const std::string md = read_text(dir / "n" / "results.md");
  CHECK(curio::test::contains(md, "reference = Tianshou's SAC at 100k (2613.0 ± 991.0"));
  fs::remove_all(dir);
}

TEST_CASE("paths with spaces, quotes, ';', '$()' and a leading '-' are passed to the plot step as they are") {
  const fs::path dir = fresh_dir("paths");
  const fs::path sub = dir / "a b 'q'";
  fs::create_directories(sub);
  const fs::path file = sub / "s.toml";
  write_tiny_study(file, "p", "\"Pendulum-v1\"", 1, "bootstrap = 500\n");
  // the shell of this test quotes the arguments (double quotes; '$' escaped); curio must not hand
  // them to another shell
  const std::string out_name = "-o;touch PWNED;$(touch PWNED2)";
  const auto r = run_command("cd \"" + dir.string() + "\" && " + cmd("study \"" + file.string() + "\" --out=\"" +
                             std::string("-o;touch PWNED;\\$(touch PWNED2)") + "\""));
  INFO(r.out);
  CHECK(r.code == 0);
  CHECK_FALSE(fs::exists(dir / "PWNED"));
  CHECK_FALSE(fs::exists(dir / "PWNED2"));
  CHECK_FALSE(fs::exists(sub / "PWNED"));
  const fs::path out = dir / out_name;
  REQUIRE(fs::exists(out / "study.h5"));
  CHECK_FALSE(curio::test::contains(r.out, "plotting failed"));
  if (run_command("/usr/bin/python3 -c 'import h5py, matplotlib'").code == 0) {
    bool png = false;
    for (const auto& e : fs::directory_iterator(out)) png = png || e.path().extension() == ".png";
    CHECK(png);
  }
  fs::remove_all(dir);
}

TEST_CASE("study files are checked: unknown keys, tasks, algorithms and duplicate variants are named") {
  const fs::path d = fresh_dir("bad");
  const auto error_of_study = [&](const std::string& text) {
    std::ofstream(d / "bad.toml") << text;
    const auto r = run_command(cmd("study " + (d / "bad.toml").string() + " --status"));
    CHECK(r.code != 0);
    return r.out;
  };
  const std::string ok = "[study]\nname = \"x\"\nenvs = [\"Pendulum-v1\"]\nalgos = [\"sac\"]\nseeds = 1\nsteps = 10\n";
  CHECK(curio::test::contains(error_of_study(ok + "stpes = 3\n"), "study.stpes is not a study key"));
  CHECK(curio::test::contains(error_of_study("[study]\nname = \"x\"\nenvs = [\"Pendulum-v9\"]\nalgos = [\"sac\"]\nseeds = 1\nsteps = 10\n"),
                              "env 'Pendulum-v9' is unknown"));
  CHECK(curio::test::contains(error_of_study("[study]\nname = \"x\"\nenvs = [\"Pendulum-v1\"]\nalgos = [\"ppo\"]\nseeds = 1\nsteps = 10\n"),
                              "algorithm 'ppo' is unknown"));
  CHECK(curio::test::contains(error_of_study(ok + "[[variant]]\nname = \"sac\"\nalgo = \"sac\"\n"), "listed twice"));
  CHECK(curio::test::contains(error_of_study(ok + "[report]\nbootstrap = 10\n"), "report.bootstrap must be >= 100"));
  CHECK(curio::test::contains(error_of_study("[study\n"), "bad.toml"));
  // duplicate seeds and tasks, seed counts beyond reason
  const std::string head = "[study]\nname = \"x\"\nenvs = [\"Pendulum-v1\"]\nalgos = [\"sac\"]\nsteps = 10\n";
  CHECK(curio::test::contains(error_of_study(head + "seeds = [0, 0]\n"), "study.seeds lists seed 0 twice"));
  CHECK(curio::test::contains(error_of_study(head + "seeds = 100000000000\n"), "study.seeds a count must lie in [1, 100000]"));
  CHECK(curio::test::contains(
      error_of_study("[study]\nname = \"x\"\nenvs = [\"Pendulum-v1\", \"Pendulum-v1\"]\nalgos = [\"sac\"]\nseeds = 1\nsteps = 10\n"),
      "study.envs lists Pendulum-v1 twice"));
  // report keys that name nothing of the study
  CHECK(curio::test::contains(error_of_study(ok + "[report]\nsteps = [5, 20]\n"), "20 lies outside the study's budget [1, 10]"));
  CHECK(curio::test::contains(error_of_study(ok + "[report.threshold]\n\"Hopper-v4\" = 1.0\n"),
                              "report.threshold.Hopper-v4 names no task of the study"));
  // every variant's configuration is checked with the run's schema before anything is created
  const fs::path out = d / "never";
  const auto must_not_start = [&](const std::string& text, const std::string& message) {
    std::ofstream(d / "bad.toml") << text;
    const auto r = run_command(cmd("study " + (d / "bad.toml").string() + " --out " + out.string() + " --no-plots"));
    CHECK(r.code == 2);
    CHECK_MESSAGE(curio::test::contains(r.out, message), r.out);
    CHECK_FALSE(fs::exists(out));
  };
  must_not_start(ok + "[[variant]]\nname = \"v\"\nalgo = \"sac\"\nset = [\"sac.nope=1\"]\n", "variant 'v' on Pendulum-v1");
  must_not_start(ok + "[[variant]]\nname = \"v\"\nalgo = \"sac\"\nset = [\"sac.nope=1\"]\n", "sac.nope");
  must_not_start(ok + "set = [\"algo.batch_size=0\"]\n", "algo.batch_size");
  must_not_start(ok + "set = [\"env.params=nope=1\"]\n", "unknown parameter 'nope'");
  must_not_start("[study]\nname = \"x\"\nenvs = [\"Pendulum-v1\"]\nalgos = [\"sac\"]\nseeds = 1\nsteps = 9000000000000000000\n",
                 "run.steps");
  must_not_start(ok + "set = [\"train.buffer_size=1000000000000\"]\n", "the run needs about");
  // --report with no finished run: an error, and no directory made
  std::ofstream(d / "bad.toml") << ok;
  const auto rep = run_command(cmd("study " + (d / "bad.toml").string() + " --out " + out.string() + " --report"));
  CHECK(rep.code == 2);
  CHECK(curio::test::contains(rep.out, "there are no runs to report"));
  CHECK_FALSE(fs::exists(out));
  fs::remove_all(d);
}

TEST_CASE("two curio study processes on one study directory: nothing runs twice, neither reports a failure") {
  const fs::path d = fresh_dir("concurrent");
  write_tiny_study(d / "c.toml", "c", "\"Pendulum-v1\"", 4, "bootstrap = 500\n");
  // both start at once and contend for every run
  const std::string c = cmd("study " + (d / "c.toml").string() + " --jobs 1 --no-plots");
  const auto r = run_command("(" + c + " > " + (d / "a.log").string() + " 2>&1; echo $? > " + (d / "a.code").string() +
                             ") & (" + c + " > " + (d / "b.log").string() + " 2>&1; echo $? > " +
                             (d / "b.code").string() + ") & wait");
  REQUIRE(r.code == 0);
  for (const char* who : {"a", "b"}) {
    CAPTURE(who);
    const std::string log = read_text(d / (std::string(who) + ".log"));
    INFO(log);
    CHECK(read_text(d / (std::string(who) + ".code")) == "0\n");
    CHECK_FALSE(curio::test::contains(log, "failed"));
  }
  // every run finished once: one training log start per run
  for (const char* seed : {"0", "1", "2", "3"}) {
    CAPTURE(seed);
    const fs::path run = d / "c" / "Pendulum-v1" / "sac" / (std::string("s") + seed);
    const std::string log = read_text(d / "c" / "logs" / (std::string("Pendulum-v1__sac__s") + seed + ".log"));
    size_t starts = 0;
    for (size_t at = log.find("run: "); at != std::string::npos; at = log.find("run: ", at + 1)) ++starts;
    CHECK(starts == 1);
    CHECK(fs::exists(run / "checkpoints" / "ckpt-000000000300.h5"));
  }
  fs::remove_all(d);
}

TEST_CASE("a run started with another configuration than the study asks for now is named, not mixed in silently") {
  const fs::path d = fresh_dir("stale");
  const fs::path file = d / "stale.toml";
  std::ofstream(file) << "[study]\nname = \"stale\"\nenvs = [\"Pendulum-v1\"]\nalgos = [\"sac\"]\nseeds = 1\nsteps = 300\n"
                      << "set = [\"algo.hidden=[16,16]\", \"algo.batch_size=16\", \"train.learning_starts=100\", "
                         "\"eval.interval=300\", \"eval.episodes=1\", \"env.params=max_episode_steps=100\"]\n";
  const std::string study = cmd("study " + file.string() + " --out " + (d / "out").string() + " --no-plots");
  REQUIRE(run_command(study).code == 0);
  const fs::path config = d / "out" / "Pendulum-v1" / "sac" / "s0" / "config.toml";
  const std::string original = read_text(config);
  const auto rewrite = [&](const std::string& from, const std::string& to) {
    std::string text = original;
    const size_t at = text.find(from);
    REQUIRE(at != std::string::npos);
    text.replace(at, from.size(), to);
    std::ofstream(config) << text;
  };
  // keys its results do not depend on: thread counts, checkpointing, another algorithm's section
  for (const auto& [from, to] : std::map<std::string, std::string>{{"\nthreads = 1\n", "\nthreads = 2\n"},
                                                                   {"\nkeep = 3\n", "\nkeep = 5\n"},
                                                                   {"\npolicy_noise = 0.2\n", "\npolicy_noise = 0.3\n"}}) {
    CAPTURE(from);
    rewrite(from, to);
    const auto r = run_command(study + " --report");
    CHECK(r.code == 0);
    CHECK(!curio::test::contains(run_command(study + " --status").out, "STALE"));
  }
  // one it does depend on (as when a default changes between builds)
  rewrite("\ngamma = 0.99\n", "\ngamma = 0.98\n");
  const std::string named = "algo.gamma = 0.98 in the run, 0.99 now";
  CHECK(curio::test::contains(run_command(study + " --status").out, "STALE: " + named));
  for (const char* mode : {"", " --report"}) {
    const auto r = run_command(study + mode);
    CHECK(r.code != 0);
    CHECK(curio::test::contains(r.out, named));
    CHECK(curio::test::contains(r.out, "--allow-stale"));
  }
  const auto allowed = run_command(study + " --report --allow-stale");
  CHECK(allowed.code == 0);
  CHECK(curio::test::contains(allowed.out, "warning"));
  fs::remove_all(d);
}

TEST_CASE("one process per run directory: a second curio resume on a running run stops at once, naming the holder") {
  const fs::path d = fresh_dir("lock");
  const fs::path run = d / "run";
  const pid_t pid = fork();
  REQUIRE(pid >= 0);
  if (pid == 0) {
    std::freopen((d / "first.log").c_str(), "w", stdout);
    std::freopen((d / "first.log").c_str(), "a", stderr);
    execl(CURIO_BINARY, CURIO_BINARY, "train", "--env", "Pendulum-v1", "--steps", "100000", "--out", run.c_str(), "--set",
          "algo.hidden=[16,16]", nullptr);
    _exit(127);
  }
  for (int k = 0; k < 200 && !fs::exists(run / "config.toml"); ++k) std::this_thread::sleep_for(std::chrono::milliseconds(50));
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  const auto r = run_command(cmd("resume " + run.string()));
  CHECK(r.code != 0);
  CHECK(curio::test::contains(r.out, "is in use by process " + std::to_string(pid)));
  kill(pid, SIGKILL);
  int status = 0;
  waitpid(pid, &status, 0);
  // the lock died with its holder: the run resumes without clean-up
  CHECK(!curio::run_lock_holder(run.string()).has_value());
  const auto again = run_command(cmd("resume " + run.string() + " --threads 1 & sleep 1; kill -TERM $!; wait $!"));
  CHECK(!curio::test::contains(again.out, "is in use"));
  fs::remove_all(d);
}

TEST_CASE("an archive holds a study's finished runs in little space; it aggregates as they do, and a copy of it continues") {
  const fs::path d = fresh_dir("archive");
  // a tiny grid with a visitation grid (MountainCar) in its curves; first with seed 0 only
  const auto write = [&](const fs::path& file, const std::string& seeds, int steps) {
    std::ofstream(file) << "[study]\nname = \"arch\"\nenvs = [\"MountainCarContinuous-v0\"]\nalgos = [\"sac\", \"td3\"]\n"
                        << "seeds = " << seeds << "\nsteps = " << steps << "\n"
                        << "set = [\"algo.hidden=[16,16]\", \"algo.batch_size=16\", \"train.learning_starts=100\", "
                           "\"eval.interval=200\", \"eval.episodes=1\", \"env.params=max_episode_steps=100\", "
                           "\"run.log_interval=100\"]\n[report]\nlast_k = 2\nbootstrap = 500\n";
  };
  write(d / "one.toml", "[0]", 400);
  write(d / "two.toml", "[0, 1]", 400);
  const auto study = [&](const std::string& file, const fs::path& out, const std::string& more = "") {
    return run_command(cmd("study " + (d / file).string() + " --out " + out.string() + " --jobs 2 --no-plots" + more));
  };
  REQUIRE(study("one.toml", d / "first").code == 0);
  auto r = study("one.toml", d / "first", " --archive " + (d / "archive").string());
  INFO(r.out);
  REQUIRE(r.code == 0);
  CHECK(curio::test::contains(r.out, "2 finished run(s) added"));
  // what an archived run holds, and its curves equal the run's
  const fs::path run = d / "first" / "MountainCarContinuous-v0" / "sac" / "s0";
  const fs::path kept = d / "archive" / "MountainCarContinuous-v0" / "sac" / "s0";
  std::set<std::string> names;
  for (const auto& e : fs::directory_iterator(kept)) names.insert(e.path().filename().string());
  CHECK(names == std::set<std::string>{"archived.toml", "config.toml", "curves.h5"});
  CHECK(fs::file_size(kept / "curves.h5") * 4 < fs::file_size(run / "curves.h5"));
  const curio::Curves a = curio::read_curves((run / "curves.h5").string());
  const curio::Curves b = curio::read_curves((kept / "curves.h5").string());
  CHECK(a.global_step == b.global_step);
  CHECK(a.metrics == b.metrics);
  for (const auto& [name, v] : a.series) {
    CAPTURE(name);
    REQUIRE(b.series.count(name) == 1);
    const std::vector<double>& w = b.series.at(name);
    REQUIRE(v.size() == w.size());
    for (size_t i = 0; i < v.size(); ++i) CHECK((v[i] == w[i] || (std::isnan(v[i]) && std::isnan(w[i]))));
  }
  REQUIRE(a.grid.has_value());
  REQUIRE(b.grid.has_value());
  CHECK(a.grid->bins_x == b.grid->bins_x);
  CHECK(a.grid->x_hi == b.grid->x_hi);
  CHECK(a.grid_counts == b.grid_counts);
  CHECK(a.stamp.config == b.stamp.config);
  // archiving again adds nothing; the archive is finished runs to --status and --report
  CHECK(curio::test::contains(study("one.toml", d / "first", " --archive " + (d / "archive").string()).out, "0 finished run(s) added"));
  CHECK(curio::test::contains(study("one.toml", d / "archive", " --status").out, "(archived)"));
  REQUIRE(study("one.toml", d / "archive", " --report").code == 0);
  CHECK(aggregates(d / "archive" / "study.h5") == aggregates(d / "first" / "study.h5"));
  // the two-seed study continued in a copy of the archive runs only seed 1, and aggregates as the
  // same study run from scratch
  fs::copy(d / "archive", d / "work", fs::copy_options::recursive);
  r = study("two.toml", d / "work");
  REQUIRE(r.code == 0);
  CHECK(!fs::exists(d / "work" / "MountainCarContinuous-v0" / "sac" / "s0" / "checkpoints"));
  CHECK(fs::exists(d / "work" / "MountainCarContinuous-v0" / "sac" / "s1" / "checkpoints"));
  REQUIRE(study("two.toml", d / "scratch").code == 0);
  CHECK(aggregates(d / "work" / "study.h5") == aggregates(d / "scratch" / "study.h5"));
  // --archive alone continues on a fresh directory: the archived runs are taken from it, only
  // seed 1 runs, and the new runs join the archive
  fs::copy(d / "archive", d / "archive2", fs::copy_options::recursive);
  r = study("two.toml", d / "fresh2", " --archive " + (d / "archive2").string());
  REQUIRE(r.code == 0);
  CHECK(curio::test::contains(r.out, "2 finished run(s) taken from the archive"));
  CHECK(!fs::exists(d / "fresh2" / "MountainCarContinuous-v0" / "sac" / "s0" / "checkpoints"));
  CHECK(fs::exists(d / "fresh2" / "MountainCarContinuous-v0" / "sac" / "s1" / "checkpoints"));
  CHECK(fs::exists(d / "archive2" / "MountainCarContinuous-v0" / "td3" / "s1" / "archived.toml"));
  CHECK(aggregates(d / "fresh2" / "study.h5") == aggregates(d / "scratch" / "study.h5"));
  // an archive that cannot be written (past a file size limit, as on a full disk) says so in one
  // line and leaves no half-archived run
  r = run_command("trap '' XFSZ; ulimit -f 8; " + cmd("study " + (d / "one.toml").string() + " --out " + (d / "first").string() +
                                                      " --report --no-plots --archive " + (d / "full").string()));
  CHECK(r.code != 0);
  CHECK(curio::test::contains(r.out, "could not be archived to"));
  CHECK(curio::test::contains(r.out, "file size limit exceeded"));
  CHECK(curio::test::contains(r.out, "the run is intact"));
  for (const auto& e : fs::recursive_directory_iterator(d / "full")) {
    CHECK_MESSAGE(e.path().filename() != "archived.toml", e.path().string());
    CHECK_MESSAGE(e.path().string().find(".tmp") == std::string::npos, e.path().string());
  }
  // a study run with --archive archives each run as it finishes
  r = study("two.toml", d / "fresh", " --archive " + (d / "live").string());
  REQUIRE(r.code == 0);
  CHECK(curio::test::contains(r.out, "0 finished run(s) added"));  // none before it started
  int live = 0;
  for (const auto& e : fs::recursive_directory_iterator(d / "live")) live += e.path().filename() == "archived.toml";
  CHECK(live == 4);
  REQUIRE(study("two.toml", d / "live", " --report").code == 0);
  CHECK(aggregates(d / "live" / "study.h5") == aggregates(d / "scratch" / "study.h5"));
  // the study directory is not its own archive
  r = study("one.toml", d / "first", " --report --archive " + (d / "first").string());
  CHECK(r.code != 0);
  CHECK(curio::test::contains(r.out, "is the study directory itself"));
  // an archive of another budget is named, not taken as finished
  write(d / "longer.toml", "[0]", 600);
  r = study("longer.toml", d / "archive", " --status");
  CHECK(r.code != 0);
  CHECK(curio::test::contains(r.out, "finished 400 steps, the study's budget is 600"));
  fs::remove_all(d);
}
