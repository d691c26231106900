// `curio bench env`: env-pool throughput against raw single-threaded MuJoCo stepping of the same
// model with the same control pattern, measured in the same run.
//   env_steps_per_s      = n_env x pool steps / s
//   physics_steps_per_s  = env_steps_per_s x frame_skip
//   raw_physics_steps_per_s: one mjData, plain loop of mj_step (frame_skip per control), reset
//                        (mj_reset_state + mj_forward, as the pool) every L env steps, L = the mean episode
//                        length the pool had in the same measurement — the physical limit of one
//                        core for the same mix of states and resets (without the resets, a fallen
//                        Humanoid lying in contact with the floor costs far more per step than the
//                        pool's standing ones, and the ratio exceeds 1)
//   ratio                = physics_steps_per_s / (threads x raw_physics_steps_per_s)
//   raw_parallel_physics_steps_per_s: (threads > 1) `threads` such loops at once, one per core,
//                        summed — what that many busy cores of this machine do; on a shared VM
//                        each busy core can run slower than a lone one, which `ratio` charges to
//                        the pool
//   ratio_parallel       = physics_steps_per_s / raw_parallel_physics_steps_per_s (= ratio at 1 thread)
//   build_ms_per_env     = the pool's construction time / envs (wall clock, on the pool's threads)
//   pool_kib_per_env     = resident memory the pool added (construction, reset, 10 steps) / envs
//   raw_mjdata_kib_per_env: the same for min(envs, 256) plain mj_makeData instances stepped 10
//                        controls each (MuJoCo tasks; null for native ones): what the pool's mjData
//                        would hold without SharedModel::make_data's release of zero pages
// With --batch-size B (< envs) each round also runs the asynchronous pool (recv B envs, send
// them their next actions) between the synchronous pool and the baseline, and the line adds its
// rate, its ratio and the percentiles of its per-env step latency (send to end of step).
#include <CLI/CLI.hpp>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <memory>
#include <span>
#include <thread>
#include <string>
#include <vector>

#include "bench/bench.hpp"
#include "engine/env_pool.hpp"
#include "engine/error.hpp"
#include "envs/registry.hpp"

namespace curio {
namespace {

struct EnvBenchOptions {
  std::string env = "Ant-v4";
  int envs = 0;        // 0: 16 per thread
  int threads = 0;     // 0: every count from 1 to the number of cores
  double seconds = 2.0;
  std::uint64_t seed = 0;
  int repeats = 1;
  int rounds = 4;
  int batch_size = 0;  // > 0: the asynchronous pool too, recv() batches of this many
};

// a fixed table of uniform random actions (n_rows x act_dim), cycled by both loops
std::vector<float> action_table(const TaskInfo& ti, int n_rows, std::uint64_t seed) {
  Rng rng(seed, StreamPurpose::kEnvSample, 0);
  std::vector<float> a(static_cast<size_t>(n_rows) * ti.act_dim);
  for (int r = 0; r < n_rows; ++r)
    for (int j = 0; j < ti.act_dim; ++j) a[static_cast<size_t>(r) * ti.act_dim + j] = static_cast<float>(rng.uniform(ti.act_low[j], ti.act_high[j]));
  return a;
}

// one control of a plain mjData: the action row into ctrl, then frame_skip physics steps
void raw_control(const mjModel* m, mjData* d, const float* a, int frame_skip) {
  for (int j = 0; j < m->nu; ++j) d->ctrl[j] = a[j];
  for (int k = 0; k < frame_skip; ++k) mj_step(m, d);
}

// single-threaded baseline: physics steps per second of one plain stepping loop
double raw_physics_rate(const Task& task, const std::vector<float>& table, int n_rows, double seconds, int episode_length) {
  const TaskInfo& ti = task.info();
  const mjModel* m = task.model();
  if (m) {
    MjDataPtr d(mj_makeData(m));
    mj_forward(m, d.get());
    long physics_steps = 0;
    int row = 0, episode_step = 0;
    const double t0 = now_seconds();
    double t = t0;
    while (t - t0 < seconds) {
      for (int rep = 0; rep < 64; ++rep) {
        raw_control(m, d.get(), table.data() + static_cast<size_t>(row) * ti.act_dim, ti.frame_skip);
        physics_steps += ti.frame_skip;
        row = (row + 1) % n_rows;
        if (++episode_step >= episode_length) {
          mj_reset_state(m, d.get());
          mj_forward(m, d.get());
          episode_step = 0;
        }
      }
      t = now_seconds();
    }
    return static_cast<double>(physics_steps) / (t - t0);
  }
  // native task: a plain loop of the task's own step on one slot
  Slot s;
  task.init_slot(s);
  s.act_clamped.assign(static_cast<size_t>(ti.act_dim), 0.0);
  task.reset(s);
  long steps = 0;
  int row = 0, episode_step = 0;
  const double t0 = now_seconds();
  double t = t0;
  while (t - t0 < seconds) {
    for (int rep = 0; rep < 4096; ++rep) {
      const float* a = table.data() + static_cast<size_t>(row) * ti.act_dim;
      for (int j = 0; j < ti.act_dim; ++j) s.act_clamped[j] = std::clamp<double>(a[j], ti.act_low[j], ti.act_high[j]);
      const StepOutcome out = task.step(s, a);
      ++steps;
      row = (row + 1) % n_rows;
      if (out.terminated || ++episode_step >= episode_length) {
        task.reset(s);
        episode_step = 0;
      }
    }
    t = now_seconds();
  }
  return static_cast<double>(steps) / (t - t0);
}

// resident KiB per mjData of n plain mj_makeData instances, each stepped `controls` times with
// the table's actions (-1 for native tasks)
double raw_mjdata_kib_per_env(const Task& task, const std::vector<float>& table, int n_rows, int n, int controls) {
  const mjModel* m = task.model();
  if (!m || n < 1) return -1;
  const double before = resident_kib();
  std::vector<MjDataPtr> data;
  data.reserve(static_cast<size_t>(n));
  for (int i = 0; i < n; ++i) {
    data.emplace_back(mj_makeData(m));
    for (int c = 0; c < controls; ++c)
      raw_control(m, data.back().get(), table.data() + static_cast<size_t>((i + c) % n_rows) * task.info().act_dim,
                  task.info().frame_skip);
  }
  const double after = resident_kib();
  return before < 0 || after < 0 ? -1 : (after - before) / n;
}

// the same loop on `threads` cores at once, one mjData each: the physical limit of that many busy
// cores of this machine (a shared VM's cores can each run slower when all are busy); summed rate
double raw_parallel_rate(const Task& task, const std::vector<float>& table, int n_rows, double seconds, int episode_length,
                         int threads) {
  std::vector<double> rates(static_cast<size_t>(threads), 0.0);
  std::vector<std::thread> team;
  std::atomic<int> arrived{0};
  for (int t = 0; t < threads; ++t)
    team.emplace_back([&, t] {
      // start together, so that the loops overlap for (nearly) all of their measuring time
      arrived.fetch_add(1);
      while (arrived.load() < threads) std::this_thread::yield();
      rates[static_cast<size_t>(t)] = raw_physics_rate(task, table, n_rows, seconds, episode_length);
    });
  for (auto& th : team) th.join();
  double sum = 0;
  for (double r : rates) sum += r;
  return sum;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

// the asynchronous pool measured beside the synchronous one: the same envs, seed and action table
class AsyncBench {
 public:
  AsyncBench(const std::shared_ptr<const Task>& task, int n_env, int threads, const EnvBenchOptions& o,
             const std::vector<float>& table, int rows)
      : pool_(task, EnvPoolOptions{n_env, threads, o.seed, checked_batch(o.batch_size, n_env)}),
        act_dim_(task->info().act_dim),
        batch_(o.batch_size),
        table_(table),
        rows_(rows) {
    pool_.async_reset();
    actions_.resize(static_cast<size_t>(batch_) * act_dim_);
    ids_.resize(static_cast<size_t>(batch_));
    latencies_.reserve(1 << 24);
    for (int i = 0; i < 10 * n_env / batch_; ++i) round();  // warm up
  }

  // env steps per second over `seconds` of rounds
  void measure(double seconds) {
    const long before = steps_;
    const double a0 = now_seconds();
    double a = a0;
    while (a - a0 < seconds) {
      round();
      a = now_seconds();
    }
    rates_.push_back(static_cast<double>(steps_ - before) / (a - a0));
  }

  // the JSON fields of the asynchronous pool (with a trailing comma), against the synchronous
  // pool's env rate and the baselines' physics rates
  std::string json(double env_rate, double raw, double raw_parallel, int threads, int frame_skip) {
    std::sort(latencies_.begin(), latencies_.end());
    const auto pct = [&](double q) {
      return latencies_.empty() ? 0.0 : 1e6 * latencies_[static_cast<size_t>(q * static_cast<double>(latencies_.size() - 1))];
    };
    const double rate = median(rates_);
    char buf[512];
    std::snprintf(buf, sizeof buf,
                  "\"batch_size\":%d,\"async_env_steps_per_s\":%.1f,\"async_ratio\":%.4f,\"async_vs_sync\":%.4f,"
                  "\"async_ratio_parallel\":%.4f,"
                  "\"latency_us_p50\":%.1f,\"latency_us_p90\":%.1f,\"latency_us_p99\":%.1f,\"latency_us_max\":%.1f,",
                  batch_, rate, rate * frame_skip / (threads * raw), rate / env_rate, rate * frame_skip / raw_parallel,
                  pct(0.5), pct(0.9), pct(0.99), pct(1.0));
    return buf;
  }

 private:
  static int checked_batch(int batch_size, int n_env) {
    if (batch_size >= n_env)
      throw Error("bench env: --batch-size " + std::to_string(batch_size) + " must be below --envs (" +
                  std::to_string(n_env) + ")");
    return batch_size;
  }
  // one recv and the send of the returned envs' next actions
  void round() {
    const Batch& b = pool_.recv();
    const auto lat = pool_.recv_latency();
    for (int r = 0; r < batch_; ++r) {
      ids_[r] = b.env_id[r];
      const int row = static_cast<int>((steps_ + r) % rows_);
      std::copy_n(table_.data() + static_cast<size_t>(row) * act_dim_, act_dim_, actions_.data() + static_cast<size_t>(r) * act_dim_);
      if (lat[r] > 0 && latencies_.size() < latencies_.capacity()) latencies_.push_back(lat[r]);
    }
    pool_.send(actions_, ids_);
    steps_ += batch_;
  }

  EnvPool pool_;
  int act_dim_, batch_;
  const std::vector<float>& table_;
  int rows_;
  std::vector<float> actions_;
  std::vector<std::int32_t> ids_;
  std::vector<double> rates_, latencies_;
  long steps_ = 0;
};

// the synchronous pool's memory: resident KiB per env of the pool (against rss_before, taken
// before it was built), and of plain MjData instances; -1 where it cannot be measured
struct PoolMemory {
  double pool_kib, raw_kib;
};

PoolMemory pool_memory(const Task& task, const std::vector<float>& table, int rows, int n_env, double rss_before) {
  const double rss_pool = resident_kib();
  PoolMemory mem{rss_before < 0 || rss_pool < 0 ? -1 : (rss_pool - rss_before) / n_env, 0};
  // at most 256 plain instances (3.2 MB each for the MuJoCo tasks): the per-env figure does
  // not depend on their number, and --envs 4096 would otherwise allocate 13 GB here
  mem.raw_kib = raw_mjdata_kib_per_env(task, table, rows, std::min(n_env, 256), 10);
  return mem;
}

// actions for the pool: row (step, env) = table[(step + env) mod rows], rows + n_env rows, so
// that step s reads the n_env rows from s mod rows on
std::vector<float> batch_action_rows(const std::vector<float>& table, int rows, int n_env, int act_dim) {
  std::vector<float> out(static_cast<size_t>(rows + n_env) * act_dim);
  for (int r = 0; r < rows + n_env; ++r)
    std::copy_n(table.data() + static_cast<size_t>(r % rows) * act_dim, act_dim, out.data() + static_cast<size_t>(r) * act_dim);
  return out;
}

void run_one(const EnvBenchOptions& o, int requested_threads) {
  auto task = make_task(o.env);
  const TaskInfo& ti = task->info();
  const int n_env = o.envs > 0 ? o.envs : 16 * requested_threads;
  // the threads the pool really uses (never more than envs), for the ratios and the baselines
  const int threads = std::max(1, std::min(requested_threads, n_env));
  constexpr int kRows = 1024;
  const auto table = action_table(ti, kRows, o.seed);
  const std::vector<float> batch_actions = batch_action_rows(table, kRows, n_env, ti.act_dim);
  const auto actions_at = [&](long step) {
    return std::span<const float>{batch_actions.data() + static_cast<size_t>(step % kRows) * ti.act_dim,
                                  static_cast<size_t>(n_env) * ti.act_dim};
  };

  for (int rep = 0; rep < o.repeats; ++rep) {
    const double rss_before = resident_kib();
    const double t_build = now_seconds();
    EnvPool pool(task, {.n_env = n_env, .n_threads = threads, .seed = o.seed});
    const double build_ms_per_env = (now_seconds() - t_build) * 1e3 / n_env;
    pool.reset();
    for (int i = 0; i < 10; ++i) pool.step(actions_at(i));  // warm up (first touches, TBB workers)
    const PoolMemory mem = pool_memory(*task, table, kRows, n_env, rss_before);
    std::unique_ptr<AsyncBench> async;
    if (o.batch_size > 0) async = std::make_unique<AsyncBench>(task, n_env, threads, o, table, kRows);
    // pool and baseline alternate in rounds (each a slice of --seconds) and each is reported as
    // its median over the rounds, so slow drifts of a shared machine hit both alike
    std::vector<double> pool_rates, raw_rates, raw_parallel_rates;
    long pool_steps = 0, episodes = 0;
    double pool_time = 0;
    const double slice = o.seconds / o.rounds;
    const auto mean_episode = [&] {
      const long env_steps = pool_steps * n_env;
      return episodes > 0 ? static_cast<int>(std::max<long>(1, env_steps / episodes)) : ti.max_episode_steps;
    };
    for (int round = 0; round < o.rounds; ++round) {
      long steps = 0;
      const double t0 = now_seconds();
      double t = t0;
      while (t - t0 < slice) {
        const Batch& b = pool.step(actions_at(pool_steps));
        for (int i = 0; i < n_env; ++i) episodes += b.done(i);
        ++pool_steps;
        ++steps;
        t = now_seconds();
      }
      pool_time += t - t0;
      pool_rates.push_back(static_cast<double>(steps) * n_env / (t - t0));
      if (async) {
        std::this_thread::sleep_for(std::chrono::milliseconds(200));  // the sync pool's TBB workers stop spinning
        async->measure(slice);
      }
      // the baseline runs episodes of the pool's mean length so far; the pool's TBB workers stop
      // spinning first (a spinning worker on the other core slowed the single-threaded baseline
      // on a 2-core machine by up to 30 %)
      std::this_thread::sleep_for(std::chrono::milliseconds(200));
      raw_rates.push_back(raw_physics_rate(*task, table, kRows, slice, mean_episode()));
      if (threads > 1) raw_parallel_rates.push_back(raw_parallel_rate(*task, table, kRows, slice, mean_episode(), threads));
    }
    const double env_rate = median(pool_rates);
    const double raw = median(raw_rates);
    const double physics_rate = env_rate * ti.frame_skip;
    // against `threads` concurrent plain loops (threads > 1): the pool's own overhead, without
    // the machine's multi-core slowdown that `ratio` includes
    const double raw_parallel = threads > 1 ? median(raw_parallel_rates) : threads * raw;
    const std::string async_json = async ? async->json(env_rate, raw, raw_parallel, threads, ti.frame_skip) : "";
    char raw_kib_json[32] = "null";
    if (mem.raw_kib >= 0) std::snprintf(raw_kib_json, sizeof raw_kib_json, "%.1f", mem.raw_kib);
    std::printf(
        "{\"bench\":\"env\",\"env\":\"%s\",\"envs\":%d,\"threads\":%d,\"seconds\":%.3f,\"rounds\":%d,\"env_steps_per_s\":%.1f,"
        "\"physics_steps_per_s\":%.1f,\"raw_physics_steps_per_s\":%.1f,\"ratio\":%.4f,"
        "\"raw_parallel_physics_steps_per_s\":%.1f,\"ratio_parallel\":%.4f,\"frame_skip\":%d,"
        "\"unstable_steps\":%lld,\"mean_episode_length\":%d,\"build_ms_per_env\":%.4f,\"pool_kib_per_env\":%.1f,\"raw_mjdata_kib_per_env\":%s,%s%s}\n",
        ti.id.c_str(), n_env, threads, pool_time, o.rounds, env_rate, physics_rate, raw, physics_rate / (threads * raw),
        raw_parallel, physics_rate / raw_parallel, ti.frame_skip, static_cast<long long>(pool.unstable_count()),
        mean_episode(), build_ms_per_env, mem.pool_kib, raw_kib_json, async_json.c_str(), bench_context_json().c_str());
    std::fflush(stdout);
  }
}

}  // namespace

void add_env_bench_command(CLI::App& bench) {
  auto o = std::make_shared<EnvBenchOptions>();
  auto* cmd = bench.add_subcommand("env", "env-pool throughput vs raw single-threaded MuJoCo stepping");
  cmd->add_option("--env", o->env, "task id")->capture_default_str();
  cmd->add_option("--envs", o->envs, "number of envs in the pool (default: 16 per thread)")->check(CLI::Range(1, 1 << 20));
  cmd->add_option("--threads", o->threads, "pool threads (default: one line per count from 1 to the cores)")
      ->check(CLI::Range(1, 1024));
  cmd->add_option("--seconds", o->seconds, "measuring time of the pool per line (the baseline gets as much again)")
      ->capture_default_str()
      ->check(CLI::Range(0.01, 3600.0));
  cmd->add_option("--repeats", o->repeats, "repeat each measurement (lines) this many times")->capture_default_str()->check(CLI::Range(1, 1000));
  cmd->add_option("--rounds", o->rounds, "alternating pool/baseline rounds per line (medians reported)")
      ->capture_default_str()
      ->check(CLI::Range(1, 1000));
  cmd->add_option("--seed", o->seed, "seed")->capture_default_str();
  cmd->add_option("--batch-size", o->batch_size,
                  "also measure the asynchronous pool, recv() batches of this many envs (< --envs), in the same rounds")
      ->check(CLI::Range(1, 1 << 20));
  cmd->callback([o] {
    find_task(o->env);  // reject unknown ids before measuring anything
    if (o->threads > 0) {
      run_one(*o, o->threads);
    } else {
      for (int t = 1; t <= hardware_threads(); ++t) run_one(*o, t);
    }
  });
}

}  // namespace curio
