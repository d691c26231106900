// `curio study FILE.toml`: run a study's grid with concurrent curio processes, resumably, then
// aggregate it (io/study/study.hpp). Each run is a child `curio train` (new) or `curio resume`
// (interrupted) with its own thread budget; the run directory's lock keeps two processes, or two
// studies, off one run. SIGINT / SIGTERM are passed to the children, which checkpoint and stop;
// the next invocation resumes them. --shard i/N takes every N-th run (Slurm job arrays).
#include <CLI/CLI.hpp>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "engine/error.hpp"
#include "engine/parallel.hpp"
#include "io/cli/commands.hpp"
#include "io/study/study.hpp"
#include "io/study/mpi.hpp"

namespace curio {
namespace {
namespace fs = std::filesystem;

struct StudyOptions {
  std::string file;
  int jobs = 0;             // 0: cores / threads_per_run
  int threads_per_run = 1;
  bool status = false;
  bool report_only = false;
  std::string shard;        // "i/N"
  std::string out;          // overrides the study file's directory
  bool no_plots = false;
  bool allow_stale = false;  // run / aggregate runs whose configuration differs from the study's now
  std::string archive;       // keep the finished runs here too (compact, no checkpoints), and take missing ones from it
};

volatile std::sig_atomic_t g_study_stop = 0;
void on_study_signal(int sig) { g_study_stop = sig; }

std::string self_exe() {
  std::error_code ec;
  const fs::path p = fs::read_symlink("/proc/self/exe", ec);
  if (ec) throw Error("cannot find the curio executable (/proc/self/exe)");
  return p.string();
}

// the runs of this shard
std::vector<StudyRun> shard_runs(const std::vector<StudyRun>& all, const std::string& shard) {
  if (shard.empty()) return all;
  const auto slash = shard.find('/');
  int i = -1, n = -1;
  try {
    if (slash != std::string::npos) {
      i = std::stoi(shard.substr(0, slash));
      n = std::stoi(shard.substr(slash + 1));
    }
  } catch (const std::exception&) {
  }
  if (n < 1 || i < 0 || i >= n) throw Error("--shard " + shard + ": expected i/N with 0 <= i < N");
  std::vector<StudyRun> out;
  for (size_t k = 0; k < all.size(); ++k)
    if (static_cast<int>(k % static_cast<size_t>(n)) == i) out.push_back(all[k]);
  return out;
}

// start one run as a child process, its output appended to the run's log
pid_t spawn_run(const std::string& exe, const StudyRun& r, RunState state, std::int64_t steps, int threads) {
  std::vector<std::string> args;
  if (state == RunState::kPartial) {
    args = {exe, "resume", r.dir, "--threads", std::to_string(threads)};
  } else {
    args = {exe, "train", "--env", r.env, "--algo", r.algo, "--steps", std::to_string(steps), "--seed",
            std::to_string(r.seed), "--threads", std::to_string(threads), "--out", r.dir};
    for (const auto& s : r.sets) args.insert(args.end(), {"--set", s});
  }
  fs::create_directories(fs::path(r.log).parent_path());
  std::fflush(nullptr);
  const pid_t pid = fork();
  if (pid < 0) throw Error("cannot start a run: fork failed");
  if (pid == 0) {
    if (!std::freopen(r.log.c_str(), "a", stdout) || !std::freopen(r.log.c_str(), "a", stderr)) _exit(125);
    std::signal(SIGINT, SIG_DFL);
    std::signal(SIGTERM, SIG_DFL);
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    execv(exe.c_str(), argv.data());
    _exit(127);
  }
  return pid;
}

std::string duration_text(double s) {
  if (!std::isfinite(s) || s < 0) return "--";
  char b[32];
  if (s >= 3600) std::snprintf(b, sizeof b, "%dh%02dm", static_cast<int>(s / 3600), static_cast<int>(s / 60) % 60);
  else std::snprintf(b, sizeof b, "%dm%02ds", static_cast<int>(s / 60), static_cast<int>(s) % 60);
  return b;
}

void print_status(const StudySpec& s, const std::vector<StudyRun>& runs) {
  int counts[4] = {};
  std::printf("study %s (%s): %zu runs, budget %lld steps\n", s.name.c_str(), s.out.c_str(), runs.size(),
              static_cast<long long>(s.steps));
  for (const auto& r : runs) {
    const RunStatus st = run_status(r, s.steps);
    ++counts[static_cast<int>(st.state)];
    const std::vector<std::string> drift = run_config_drift(r, s.steps);
    std::string note = st.state == RunState::kBusy ? " (pid " + std::to_string(st.holder) + ")" : "";
    if (st.archived) note += " (archived)";
    if (!drift.empty())
      note += " STALE: " + drift.front() + (drift.size() > 1 ? " (+" + std::to_string(drift.size() - 1) + " more)" : "");
    std::printf("  %-28s %-16s s%-4lld %-8s %9lld / %lld%s\n", r.env.c_str(), r.variant.c_str(),
                static_cast<long long>(r.seed), state_name(st.state), static_cast<long long>(st.steps),
                static_cast<long long>(s.steps), note.c_str());
  }
  std::printf("done %d, partial %d, new %d, busy %d\n", counts[2], counts[1], counts[0], counts[3]);
}

// runs every unfinished run of a study, `jobs` at a time, in child processes: starts them, reaps
// them (archiving what finished), forwards a stop signal and prints the live line
class LocalScheduler {
 public:
  LocalScheduler(const StudySpec& s, const std::vector<StudyRun>& runs, int jobs, int threads, const std::string& archive)
      : s_(s), runs_(runs), jobs_(jobs), threads_(threads), archive_(archive), exe_(self_exe()), tty_(isatty(fileno(stderr))) {
    for (size_t k = 0; k < runs.size(); ++k) {
      const RunStatus st = run_status(runs[k], s.steps);
      total_ += s.steps;
      if (st.state == RunState::kBusy) skipped(runs[k], st.holder, false);
      else if (st.state != RunState::kDone) pending_.push_back(k);
    }
  }

  // returns the number of runs that failed
  int run() {
    g_study_stop = 0;
    std::signal(SIGINT, on_study_signal);
    std::signal(SIGTERM, on_study_signal);
    t0_ = Clock::now();
    last_line_ = t0_ - std::chrono::seconds(10);
    while (next_ < pending_.size() || !running_.empty()) {
      start_runs();
      if (g_study_stop && !forwarded_) {
        for (const auto& [pid, k] : running_) kill(pid, SIGTERM);  // they checkpoint and exit
        forwarded_ = true;
        next_ = pending_.size();
      }
      if (reap()) continue;
      live_line();
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    if (tty_) std::fputc('\n', stderr);
    std::signal(SIGINT, SIG_DFL);
    std::signal(SIGTERM, SIG_DFL);
    return failed_;
  }

 private:
  using Clock = std::chrono::steady_clock;

  void skipped(const StudyRun& r, long holder, bool mid_line) const {
    std::fprintf(stderr, "%scurio study: %s is being run by process %ld; skipped\n", mid_line && tty_ ? "\n" : "",
                 r.dir.c_str(), holder);
  }

  // start runs while there are free slots (none once stopping)
  void start_runs() {
    while (!g_study_stop && next_ < pending_.size() && static_cast<int>(running_.size()) < jobs_) {
      const StudyRun& r = runs_[pending_[next_]];
      // another process (a second `curio study` on this directory) may have taken or finished
      // the run since the scan: skip it
      const RunStatus st = run_status(r, s_.steps);
      if (st.state == RunState::kDone) {
        ++finished_;
        ++next_;
        continue;
      }
      if (st.state == RunState::kBusy) {
        skipped(r, st.holder, true);
        ++next_;
        continue;
      }
      const pid_t pid = spawn_run(exe_, r, st.state, s_.steps, threads_);
      running_[pid] = pending_[next_++];
    }
  }

  // reap one finished child, if any: archive it when done, count it when it failed
  bool reap() {
    int status = 0;
    const pid_t pid = waitpid(-1, &status, WNOHANG);
    if (pid <= 0 || !running_.count(pid)) return false;
    const StudyRun& r = runs_[running_[pid]];
    running_.erase(pid);
    const RunStatus now = run_status(r, s_.steps);
    // a child that found the run held by another process (which took it between the check and
    // the start) failed, but the run did not: it is skipped, or done if the other one finished it
    if (now.state == RunState::kDone) {
      ++finished_;
      // a run that cannot be archived (a full disk) is named; the study goes on
      if (!archive_.empty()) try {
          archive_run(s_, r, archive_);
        } catch (const std::exception& e) {
          std::fprintf(stderr, "%scurio study: archiving %s to %s failed: %s\n", tty_ ? "\n" : "", r.dir.c_str(),
                       archive_.c_str(), e.what());
        }
    } else if (now.state == RunState::kBusy && !g_study_stop) {
      skipped(r, now.holder, true);
    } else if (!g_study_stop) {
      ++failed_;
      std::fprintf(stderr, "%scurio study: run %s failed (%s %d); see %s\n", tty_ ? "\n" : "", r.dir.c_str(),
                   WIFSIGNALED(status) ? "signal" : "exit code", WIFSIGNALED(status) ? WTERMSIG(status) : WEXITSTATUS(status),
                   r.log.c_str());
    }
    return true;
  }

  // the live line: runs done / running / left, env steps/s over all runs, ETA
  void live_line() {
    const auto now = Clock::now();
    if (now - last_line_ < std::chrono::seconds(tty_ ? 1 : 30)) return;
    std::int64_t steps = 0;
    for (const auto& r : runs_) steps += std::min(s_.steps, run_status(r, s_.steps).steps);
    const double dt = std::chrono::duration<double>(now - t0_).count();
    if (steps0_ < 0) steps0_ = steps;
    const double rate = dt > 0 ? static_cast<double>(steps - steps0_) / dt : 0;
    const int done = static_cast<int>(runs_.size() - pending_.size()) + finished_;
    std::fprintf(stderr, "%sstudy %s: %d done, %zu running, %zu left | %.0f steps/s | ETA %s%s", tty_ ? "\r" : "",
                 s_.name.c_str(), done, running_.size(), pending_.size() - next_, rate,
                 duration_text(rate > 0 ? static_cast<double>(total_ - steps) / rate : NAN).c_str(), tty_ ? "   " : "\n");
    std::fflush(stderr);
    last_line_ = now;
  }

  const StudySpec& s_;
  const std::vector<StudyRun>& runs_;
  const int jobs_, threads_;
  const std::string& archive_;
  const std::string exe_;
  const bool tty_;
  std::vector<size_t> pending_;     // indices into runs_ of the runs to start, in order
  size_t next_ = 0;                 // the next of pending_ to start
  std::map<pid_t, size_t> running_;  // child pid -> index into runs_
  int failed_ = 0, finished_ = 0;
  bool forwarded_ = false;          // the stop signal was passed on to the children
  std::int64_t total_ = 0, steps0_ = -1;
  Clock::time_point t0_, last_line_;
};

// run every unfinished run of `runs`, `jobs` at a time; returns the number that failed
int run_local(const StudySpec& s, const std::vector<StudyRun>& runs, int jobs, int threads, const std::string& archive) {
  return LocalScheduler(s, runs, jobs, threads, archive).run();
}

// one run to its end in a child process (an MPI worker's unit of work); a stop signal is passed on
bool run_blocking(const StudySpec& s, const StudyRun& r, int threads) {
  const RunStatus st = run_status(r, s.steps);
  if (st.state == RunState::kDone) return true;
  if (st.state == RunState::kBusy) {
    std::fprintf(stderr, "curio study: %s is being run by process %ld; skipped\n", r.dir.c_str(), st.holder);
    return true;
  }
  const pid_t pid = spawn_run(self_exe(), r, st.state, s.steps, threads);
  bool forwarded = false;
  int status = 0;
  while (waitpid(pid, &status, WNOHANG) == 0) {
    if (g_study_stop && !forwarded) {
      kill(pid, SIGTERM);
      forwarded = true;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  return WIFEXITED(status) && WEXITSTATUS(status) == 0 && run_status(r, s.steps).state == RunState::kDone;
}

int run_mpi(const StudySpec& s, const std::vector<StudyRun>& runs, int threads) {
  g_study_stop = 0;
  std::signal(SIGINT, on_study_signal);
  std::signal(SIGTERM, on_study_signal);
  // rank 0 hands out the unfinished runs; each worker runs them one at a time
  std::vector<int> todo;
  if (study_mpi_rank() == 0)
    for (size_t k = 0; k < runs.size(); ++k)
      if (run_status(runs[k], s.steps).state != RunState::kDone) todo.push_back(static_cast<int>(k));
  const int failed = study_mpi_schedule(runs, todo, [&](const StudyRun& r) {
    return !g_study_stop && run_blocking(s, r, threads);
  });
  std::signal(SIGINT, SIG_DFL);
  std::signal(SIGTERM, SIG_DFL);
  return failed;
}

// run argv[0] with the arguments argv[1..] and its stdout sent to /dev/null, without a shell (no
// word splitting, no metacharacters: a path with spaces, quotes, ';' or '$()' is one argument);
// returns its exit status, 128 + the signal that ended it, or 127 when it could not start
int run_quietly(const std::vector<std::string>& argv) {
  std::fflush(nullptr);
  const pid_t pid = fork();
  if (pid < 0) return 127;
  if (pid == 0) {
    if (!std::freopen("/dev/null", "w", stdout)) _exit(125);
    std::vector<char*> args;
    for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
    args.push_back(nullptr);
    execv(args[0], args.data());
    _exit(127);
  }
  int status = 0;
  while (waitpid(pid, &status, 0) < 0)
    if (errno != EINTR) return 127;
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

void run_plots(const StudySpec& s) {
  const fs::path script = fs::path(CURIO_SOURCE_DIR) / "scripts" / "plot_study.py";
  if (!fs::exists(script) || !fs::exists("/usr/bin/python3")) {
    std::printf("  plots: run /usr/bin/python3 scripts/plot_study.py %s/study.h5 (not found here)\n", s.out.c_str());
    return;
  }
  // absolute paths: none starts with '-', so none reads as an option
  const fs::path out = fs::absolute(s.out);
  const int code = run_quietly({"/usr/bin/python3", script.string(), "--runs=" + out.string(), "--",
                                (out / "study.h5").string()});
  if (code != 0)
    std::fprintf(stderr, "curio study: plotting failed (exit %d): /usr/bin/python3 %s %s/study.h5\n", code,
                 script.c_str(), out.c_str());
  else
    std::printf("  plots: %s/*.png\n", s.out.c_str());
}

// runs started with another configuration than the study asks for now are not mixed in silently:
// an error naming each and its keys, or (allow) a warning
void check_drift(const StudySpec& s, const std::vector<StudyRun>& runs, bool allow, const char* doing) {
  std::string text;
  int n = 0;
  for (const auto& r : runs) {
    const std::vector<std::string> drift = run_config_drift(r, s.steps);
    if (drift.empty()) continue;
    ++n;
    text += "\n  " + r.dir + ":";
    for (const auto& d : drift) text += "\n    " + d;
  }
  if (n == 0) return;
  const std::string what = std::to_string(n) + " run(s) of study " + s.name + " were started with another configuration than the study " +
                           "asks for now (a default changed between builds, or the study file was edited)" + text;
  if (!allow)
    throw Error(what + "\nnot " + doing + " them: move those run directories away to rerun them, or pass --allow-stale to " +
                doing + " them as they are");
  std::fprintf(stderr, "curio study: warning: %s\n", what.c_str());
}

void run_study(const StudyOptions& o) {
  StudySpec s = load_study(o.file);
  if (!o.out.empty()) s.out = fs::path(o.out).lexically_normal().string();
  const std::vector<StudyRun> all = study_runs(s);
  const std::vector<StudyRun> runs = shard_runs(all, o.shard);
  if (o.status) {
    if (study_mpi_rank() == 0) print_status(s, runs);
    return;
  }
  if (!o.report_only) check_run_configs(s, /*memory=*/true);  // before anything is created
  if (o.report_only && o.archive.empty() && !fs::exists(s.out))
    throw Error("study " + s.name + ": " + s.out + " does not exist: there are no runs to report");
  fs::create_directories(s.out);
  if (!o.archive.empty()) {
    std::error_code ec;
    if (fs::equivalent(o.archive, s.out, ec))
      throw Error("--archive " + o.archive + " is the study directory itself; name another directory");
  }
  // the archive's finished runs that this directory lacks (a fresh machine) come in first
  if (!o.archive.empty() && study_mpi_rank() == 0) {
    if (const int n = import_archive(s, o.archive); n > 0)
      std::printf("study %s: %d finished run(s) taken from the archive %s\n", s.name.c_str(), n, o.archive.c_str());
  }
  if (!o.report_only) check_drift(s, runs, o.allow_stale, "continuing");
  // the archive first takes what finished before, then (run_local) each run as it finishes
  const auto archive = [&](bool quiet_if_none) {
    if (o.archive.empty() || study_mpi_rank() != 0) return;
    check_drift(s, all, o.allow_stale, "archiving");
    const int added = archive_study(s, o.archive);
    if (added > 0 || !quiet_if_none)
      std::printf("study %s: %d finished run(s) added to the archive %s\n", s.name.c_str(), added, o.archive.c_str());
  };
  archive(false);
  int failed = 0;
  if (!o.report_only && study_mpi_active()) {
    failed = run_mpi(s, runs, o.threads_per_run);
    if (study_mpi_rank() != 0) return;  // rank 0 writes the report
  } else if (!o.report_only) {
    const int jobs = o.jobs > 0 ? o.jobs : std::max(1, hardware_threads() / o.threads_per_run);
    failed = run_local(s, runs, jobs, o.threads_per_run, o.archive);
    if (g_study_stop) {
      std::fprintf(stderr, "curio study: stopped by signal; the runs checkpointed; run the same command to continue\n");
      std::exit(128 + g_study_stop);
    }
  }
  if (!o.report_only) archive(true);  // the runs MPI ranks finished
  // the report covers every finished run of the whole study (all shards)
  int done = 0;
  for (const auto& r : all) done += run_status(r, s.steps).state == RunState::kDone;
  if (done > 0) {
    check_drift(s, all, o.allow_stale, "aggregating");
    write_study_report(s);
    std::printf("study %s: %d of %zu runs finished\n  report: %s/results.md\n  data: %s/study.h5\n", s.name.c_str(), done,
                all.size(), s.out.c_str(), s.out.c_str());
    if (!o.no_plots) run_plots(s);
  } else if (o.report_only) {
    throw Error("study " + s.name + ": no run in " + s.out + " has finished; nothing to report");
  }
  if (failed > 0) throw Error(std::to_string(failed) + " run(s) failed; their logs are named above");
}

}  // namespace

void add_study_command(CLI::App& app) {
  auto o = std::make_shared<StudyOptions>();
  auto* cmd = app.add_subcommand("study", "run a multi-seed study (a TOML grid of tasks x algorithms x seeds), resumably, and aggregate it");
  cmd->add_option("file", o->file, "study file (see studies/*.toml)")->required();
  cmd->add_option("--jobs", o->jobs, "concurrent runs (default: cores / threads-per-run)")->check(CLI::Range(1, 4096));
  cmd->add_option("--threads-per-run", o->threads_per_run, "threads of each run (env pool and kernels)")
      ->capture_default_str()
      ->check(CLI::Range(1, 1024));
  cmd->add_flag("--status", o->status, "print the state of every run and exit");
  cmd->add_flag("--report", o->report_only, "only aggregate the finished runs (no runs started)");
  cmd->add_option("--shard", o->shard, "i/N: run only every N-th run, starting at i (schedulers without MPI)");
  cmd->add_flag("--no-plots", o->no_plots, "skip scripts/plot_study.py");
  cmd->add_flag("--allow-stale", o->allow_stale,
                "continue and aggregate runs whose config.toml differs from what the study would start them with now "
                "(by default an error naming each run and key; --status marks them STALE)");
  cmd->add_option("--archive", o->archive,
                 "keep the finished runs in this directory too (config.toml and a compact curves.h5, no checkpoints): runs "
                 "archived there and missing from --out are taken from it first, then every finished run is added, each as "
                 "it finishes (with --report: only those finished); --report --out DIR aggregates an archive itself");
  cmd->add_option("--out", o->out, "study directory (default: the study file's directory / its name)");
  cmd->callback([o] { run_study(*o); });
}

}  // namespace curio
