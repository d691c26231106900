// `curio bench update`: full updates of any registered algorithm (its agent, as training builds
// it, drawing its own update noise) on random data, with the baselines
// measured in the same run and the same build:
//   updates_per_s      updates per second (data tables prepared outside the timing)
//   gflops             dense-product FLOPs per update (2 m k n, counted analytically) x updates/s
//   gemm_peak_gflops   one 1024^3 float product (Eigen, 1 thread), the per-core reference
//   mlp_gflops         one critic's forward + backward alone at the same batch, 1 thread
//   peak_ratio         gflops / (threads x gemm_peak_gflops)
//   updates_per_s_replay  the training-like form (with --replay N): every update gathers a fresh
//                      mini-batch from a replay buffer of N random transitions (1M: far beyond
//                      the caches), as training does, instead of cycling 8 cache-resident tables
//   with --baseline B:  baseline_updates_per_s (algorithm B on the same data and threads) and
//                       cost_ratio = baseline_updates_per_s / updates_per_s (how many B updates one
//                       update of --algo costs)
// They are measured in alternating rounds (--rounds, each a slice of --seconds) and each is
// reported as its median over the rounds, so a busy machine slows all of them alike.
#include <CLI/CLI.hpp>

#include <algorithm>
#include <cmath>
#include <memory>
#include <string_view>
#include <cstdio>
#include <functional>
#include <sstream>
#include <string>
#include <vector>

#include "bench/bench.hpp"
#include "algorithms/registry.hpp"
#include "engine/replay.hpp"
#include "io/config/config.hpp"
#include "io/config/train_config.hpp"
#include "engine/nn/mlp.hpp"
#include "engine/nn/threads.hpp"
#include "engine/parallel.hpp"
#include "engine/rng.hpp"

namespace curio {
namespace {

struct UpdateBenchOptions {
  std::string algo = AgentConfig{}.algo;
  int obs_dim = 17;
  int act_dim = 6;
  std::string hidden = "256,256";
  int batch = 256;
  int threads = 0;    // 0: every count from 1 to the number of cores
  int shards = 4;
  bool layer_norm = false;
  double seconds = 2.0;
  int repeats = 1;
  int rounds = 5;
  std::uint64_t seed = 0;
  std::string baseline;  // empty: none
  std::int64_t replay = 0;  // 0: no training-like form
  std::vector<std::string> sets;  // algorithm keys "section.key=value" (as curio train --set)
};

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

std::vector<int> parse_widths(const std::string& s) {
  std::vector<int> w;
  std::stringstream in(s);
  std::string item;
  while (std::getline(in, item, ',')) {
    const int v = std::stoi(item);
    if (v <= 0) throw CLI::ValidationError("--hidden", "widths must be positive, got '" + s + "'");
    w.push_back(v);
  }
  if (w.empty()) throw CLI::ValidationError("--hidden", "expected comma-separated widths, got '" + s + "'");
  return w;
}

// seconds-long loop of f(), returns calls per second
template <class F>
double rate(double seconds, F&& f) {
  for (int i = 0; i < 3; ++i) f();  // warm-up: first touches, OpenMP team
  long calls = 0;
  const double t0 = now_seconds();
  double t = t0;
  while (t - t0 < seconds) {
    f();
    ++calls;
    t = now_seconds();
  }
  return static_cast<double>(calls) / (t - t0);
}

// the per-core reference: a 1024^3 float product in this build
double gemm_peak_gflops(double seconds) {
  const int n = 1024;
  nn::Matrix<float> a = nn::Matrix<float>::Random(n, n), b = nn::Matrix<float>::Random(n, n), c(n, n);
  const double per_s = rate(seconds, [&] { c.noalias() = a * b; });
  return per_s * 2.0 * n * n * n / 1e9;
}

// one critic-shaped MLP forward + backward (parameter gradients) at the batch, 1 thread
double mlp_gflops(const nn::MlpSpec& spec, int batch, double seconds) {
  nn::Mlp<float> net(spec);
  Rng rng(1, StreamPurpose::kInit, 0);
  net.init(rng);
  const nn::Matrix<float> x = nn::Matrix<float>::Random(spec.in_dim, batch);
  const nn::Matrix<float> g = nn::Matrix<float>::Random(spec.out_dim, batch);
  nn::Vector<float> grad = nn::Vector<float>::Zero(net.params().size());
  nn::MlpCache<float> cache(net.layout(), batch);
  const double per_s = rate(seconds, [&] {
    nn::mlp_forward(net, nn::view(x), cache);
    nn::mlp_backward(net, nn::view(x), cache, nn::view(g), grad.data(), false);
  });
  return per_s * (nn::mlp_forward_flops(spec, batch) + nn::mlp_backward_flops(spec, batch, true, false)) / 1e9;
}

// random replay-like data: kTables mini-batches, cycled
constexpr int kTables = 8;
std::vector<MiniBatch> make_tables(int obs_dim, int act_dim, int batch, std::uint64_t seed) {
  Rng rng(seed, StreamPurpose::kLearner, 0);
  std::vector<MiniBatch> tables(kTables);
  for (MiniBatch& b : tables) {
    b.resize(batch, obs_dim, act_dim);
    for (float& x : b.obs) x = static_cast<float>(rng.normal());
    for (float& x : b.action) x = static_cast<float>(rng.uniform(-1, 1));
    for (float& x : b.reward) x = static_cast<float>(rng.uniform(-1, 1));
    for (float& x : b.next_obs) x = static_cast<float>(rng.normal());
    for (float& x : b.done) x = rng.uniform() < 0.02 ? 1.f : 0.f;
  }
  return tables;
}

// the agent configuration of the benchmark: the training schema's defaults and checks for --set,
// then the shapes asked for
AgentConfig bench_agent_config(const UpdateBenchOptions& o, const std::vector<int>& hidden) {
  AgentConfig c;
  if (!o.sets.empty()) {
    // the algorithms' own keys through the training schema's checks (types, ranges, suggestions)
    ConfigSources src;
    src.sets = o.sets;
    src.flags.emplace_back("algo.name", ConfigValue(std::string(o.algo)));
    c = trainer_config(resolve_config(train_schema(), src)).agent;
  }
  c.algo = o.algo;
  c.hidden = hidden;
  c.layer_norm = o.layer_norm;
  c.batch_size = o.batch;
  c.n_shards = o.shards;
  return c;
}

// a task of the benchmark's shapes, actions in [-1, 1]
TaskInfo bench_task(const UpdateBenchOptions& o) {
  TaskInfo task;
  task.id = "bench";
  task.obs_dim = o.obs_dim;
  task.act_dim = o.act_dim;
  task.act_low.assign(static_cast<size_t>(o.act_dim), -1.f);
  task.act_high.assign(static_cast<size_t>(o.act_dim), 1.f);
  return task;
}

// the training-like form (--replay N): a full replay buffer of random rows to gather
// mini-batches from, one per update; null without --replay
std::unique_ptr<ReplayBuffer> filled_replay(const UpdateBenchOptions& o) {
  if (o.replay <= 0) return nullptr;
  auto rb = std::make_unique<ReplayBuffer>(o.replay, o.obs_dim, o.act_dim, o.seed);
  auto f = rb->mutable_fields();
  Rng fill(o.seed, StreamPurpose::kLearner, 3);
  for (float& x : f.obs) x = static_cast<float>(fill.normal());
  for (float& x : f.next_obs) x = static_cast<float>(fill.normal());
  for (float& x : f.action) x = static_cast<float>(fill.uniform(-1, 1));
  for (float& x : f.reward) x = static_cast<float>(fill.uniform(-1, 1));
  rb->set_extent(o.replay, 0);
  return rb;
}

// the optional JSON fields (each with a trailing comma): the replay form, the --set list, the baseline
std::string extra_json(const UpdateBenchOptions& o, double replay_rate, double base_rate, double updates_per_s, bool base) {
  std::string out;
  char buf[160];
  if (o.replay > 0) {
    std::snprintf(buf, sizeof buf, "\"replay\":%lld,\"updates_per_s_replay\":%.2f,", static_cast<long long>(o.replay), replay_rate);
    out += buf;
  }
  if (!o.sets.empty()) {
    out += "\"sets\":[";
    for (size_t i = 0; i < o.sets.size(); ++i) out += (i ? ",\"" : "\"") + o.sets[i] + "\"";
    out += "],";
  }
  if (base) {
    std::snprintf(buf, sizeof buf, "\"baseline\":\"%s\",\"baseline_updates_per_s\":%.2f,\"cost_ratio\":%.4f,",
                  o.baseline.c_str(), base_rate, base_rate / updates_per_s);
    out += buf;
  }
  return out;
}

void run_one(const UpdateBenchOptions& o, const std::vector<int>& hidden, int n_threads) {
  const std::vector<MiniBatch> tab = make_tables(o.obs_dim, o.act_dim, o.batch, o.seed);
  const nn::MlpSpec critic{o.obs_dim + o.act_dim, hidden, 1, o.layer_norm};
  const double slice = o.seconds / o.rounds;
  // the agent as training builds it (registry), on a task of the given shapes with actions in [-1, 1]
  const AlgorithmEntry& entry = find_algorithm(o.algo);
  const AgentConfig c = bench_agent_config(o, hidden);
  const TaskInfo task = bench_task(o);
  const double flops = entry.update_flops(c, task);
  AgentConfig cb = c;
  if (!o.baseline.empty()) cb.algo = o.baseline;
  for (int rep = 0; rep < o.repeats; ++rep) {
    std::vector<double> peaks, mlps, rates, base_rates;
    nn::set_threads(n_threads);
    // an agent ready to update: acting once builds its acting buffers, observe() feeds its
    // observation statistics
    const auto ready = [&](const AgentConfig& cfg) {
      std::unique_ptr<Agent> agent = make_agent(cfg, task, o.seed);
      std::vector<float> acts(static_cast<size_t>(o.batch) * o.act_dim);
      Rng r(o.seed, StreamPurpose::kLearner, 2);
      for (const MiniBatch& b : tab) agent->observe(b.obs, o.batch);
      agent->act(tab[0].obs, o.batch, true, r, acts);
      return agent;
    };
    const std::unique_ptr<Agent> agent = ready(c);
    const std::unique_ptr<Agent> base = o.baseline.empty() ? nullptr : ready(cb);
    Rng rng(o.seed, StreamPurpose::kLearner, 1), base_rng = rng;
    long n_updates = 0, n_base = 0;
    // one update on the next table of data; the update draws its own noise, as in training
    const auto update = [&] { agent->update(tab[static_cast<size_t>(n_updates++ % kTables)], rng); };
    // the training-like form: a fresh mini-batch gathered from a large replay buffer per update
    const std::unique_ptr<ReplayBuffer> rb = filled_replay(o);
    MiniBatch gathered;
    if (rb) gathered.resize(o.batch, o.obs_dim, o.act_dim);
    std::vector<double> replay_rates;
    const auto replay_update = [&] {
      rb->sample(gathered);
      agent->update(gathered, rng);
    };
    const auto base_update = [&] { base->update(tab[static_cast<size_t>(n_base++ % kTables)], base_rng); };
    for (int r = 0; r < o.rounds; ++r) {
      nn::set_threads(1);
      peaks.push_back(gemm_peak_gflops(slice / 4));
      mlps.push_back(mlp_gflops(critic, o.batch, slice / 4));
      nn::set_threads(n_threads);
      // the baseline and the algorithm in alternating order, round by round
      if (base && r % 2 == 0) base_rates.push_back(rate(slice / 2, base_update));
      rates.push_back(rate(slice / 2, update));
      if (base && r % 2 == 1) base_rates.push_back(rate(slice / 2, base_update));
      if (rb) replay_rates.push_back(rate(slice / 2, replay_update));
    }
    double qf1_loss = std::nan("");
    for (const Metric& m : agent->metrics())
      if (std::string_view(m.name) == "qf1_loss") qf1_loss = m.value;
    nn::set_threads(1);
    const double peak = median(peaks), mlp = median(mlps), updates_per_s = median(rates);
    const double gflops = updates_per_s * flops / 1e9;
    std::string widths;
    for (size_t i = 0; i < hidden.size(); ++i) widths += (i ? "," : "") + std::to_string(hidden[i]);
    const std::string baseline_json =
        extra_json(o, rb ? median(replay_rates) : 0.0, base ? median(base_rates) : 0.0, updates_per_s, base != nullptr);
    std::printf(
        "{\"bench\":\"update\",\"algo\":\"%s\",\"obs_dim\":%d,\"act_dim\":%d,\"hidden\":[%s],\"batch\":%d,"
        "\"layer_norm\":%s,\"shards\":%d,\"threads\":%d,\"seconds\":%.3f,\"rounds\":%d,\"updates_per_s\":%.2f,"
        "\"updates_per_s_min\":%.2f,\"updates_per_s_max\":%.2f,\"mflop_per_update\":%.2f,\"gflops\":%.2f,"
        "\"gemm_peak_gflops\":%.2f,\"peak_ratio\":%.4f,\"mlp_gflops\":%.2f,\"mlp_peak_ratio\":%.4f,\"qf1_loss\":%.6g,%s%s}\n",
        o.algo.c_str(), o.obs_dim, o.act_dim, widths.c_str(), o.batch, o.layer_norm ? "true" : "false", resolved_shards(c),
        n_threads, o.seconds, o.rounds, updates_per_s, *std::min_element(rates.begin(), rates.end()),
        *std::max_element(rates.begin(), rates.end()), flops / 1e6, gflops, peak, gflops / (n_threads * peak), mlp,
        mlp / peak, qf1_loss, baseline_json.c_str(), bench_context_json().c_str());
    std::fflush(stdout);
  }
}

}  // namespace

void add_update_bench_command(CLI::App& bench) {
  auto o = std::make_shared<UpdateBenchOptions>();
  auto* cmd = bench.add_subcommand("update", "full SAC / TD3 updates vs the same-run 1024^3 GEMM rate");
  cmd->add_option("--algo", o->algo, algorithm_choices_text())->capture_default_str()->check(CLI::IsMember(algorithm_names()));
  cmd->add_option("--obs-dim", o->obs_dim, "observation size")->capture_default_str()->check(CLI::Range(1, 1 << 16));
  cmd->add_option("--act-dim", o->act_dim, "action size")->capture_default_str()->check(CLI::Range(1, 1 << 12));
  cmd->add_option("--hidden", o->hidden, "hidden widths, comma-separated")->capture_default_str();
  cmd->add_option("--batch", o->batch, "mini-batch size")->capture_default_str()->check(CLI::Range(1, 1 << 16));
  cmd->add_option("--threads", o->threads, "kernel threads (default: one line per count from 1 to the cores)")
      ->check(CLI::Range(1, 1024));
  cmd->add_option("--shards", o->shards, "fixed mini-batch shards")->capture_default_str()->check(CLI::Range(1, 1024));
  cmd->add_flag("--layer-norm", o->layer_norm, "LayerNorm in the hidden layers");
  cmd->add_option("--seconds", o->seconds, "measuring time per line (a quarter each for the two baselines)")
      ->capture_default_str()
      ->check(CLI::Range(0.01, 3600.0));
  cmd->add_option("--repeats", o->repeats, "repeat each measurement (lines) this many times")
      ->capture_default_str()
      ->check(CLI::Range(1, 1000));
  cmd->add_option("--rounds", o->rounds, "alternating measuring rounds per line (medians are reported)")
      ->capture_default_str()
      ->check(CLI::Range(1, 1000));
  cmd->add_option("--seed", o->seed, "seed")->capture_default_str();
  cmd->add_option("--replay", o->replay, "also the training-like form: mini-batches gathered from a buffer of N transitions")
      ->check(CLI::Range(std::int64_t{0}, std::int64_t{1} << 32));
  cmd->add_option("--set", o->sets, "algorithm key for the measured agent: section.key=value (repeatable; "
                                   "e.g. cae.intrinsic=none); the baseline keeps the defaults");
  cmd->add_option("--baseline", o->baseline, "also measure this algorithm in alternating rounds and report cost_ratio")
      ->check(CLI::IsMember(algorithm_names()));
  cmd->callback([o] {
    const std::vector<int> hidden = parse_widths(o->hidden);
    if (o->shards > o->batch) throw CLI::ValidationError("--shards", "more shards than samples in the batch");
    if (o->threads > 0) {
      run_one(*o, hidden, o->threads);
    } else {
      for (int t = 1; t <= hardware_threads(); ++t) run_one(*o, hidden, t);
    }
  });
}

}  // namespace curio
