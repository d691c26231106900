// `curio bench train`: end-to-end training speed (env stepping + acting + replay + updates) of the
// real training loop, with the time split and, measured in the same run on the same state, the
// two parts alone as baselines:
//   env_steps_per_s        env steps per second after the warm-up (learning phase)
//   training_time_s        wall time of the whole run (warm-up included, evaluation excluded)
//   split_*                fractions of the learning phase's wall time: env, act, update, store, other
//   loop_overhead          everything that is neither env stepping nor updating, as a fraction
//   update_only_per_s      the same agent's updates alone on the same replay buffer
//   env_only_steps_per_s   the same pool stepped alone with the same kind of actions
// --async: the training pool is the asynchronous one (run.async_envs; --envs even): env stepping
// overlaps acting and learning, and the env-only baseline is the same pool's send/recv loop
#include <CLI/CLI.hpp>

#include <cstdio>
#include <sstream>
#include <string>
#include <vector>

#include "algorithms/registry.hpp"
#include "algorithms/trainer.hpp"
#include "bench/bench.hpp"
#include "engine/error.hpp"
#include "envs/registry.hpp"

namespace curio {
namespace {

struct TrainBenchOptions {
  std::string env = "Ant-v4";
  std::string algo = AgentConfig{}.algo;
  std::string hidden = "256,256";
  int batch = 256;
  int shards = 0;              // fixed mini-batch shards of the kernels (0 = auto, as in training)
  std::int64_t steps = 3000;   // measured learning steps after the warm-up
  std::int64_t warmup = 1000;  // random-action steps (learning_starts)
  int envs = 1;
  int threads = 1;             // env pool and learner threads
  double updates_per_step = 1.0;
  std::uint64_t seed = 0;
  int repeats = 1;
  bool async = false;  // run.async_envs
};

std::vector<int> parse_widths(const std::string& s) {
  std::vector<int> out;
  std::stringstream in(s);
  for (std::string item; std::getline(in, item, ',');) {
    try {
      out.push_back(std::stoi(item));
    } catch (...) {
      throw Error("--hidden '" + s + "': expected comma-separated widths, e.g. 256,256");
    }
    if (out.back() < 1) throw Error("--hidden '" + s + "': widths must be >= 1");
  }
  if (out.empty()) throw Error("--hidden must list at least one width");
  return out;
}

// the trainer of the benchmark: warm-up, then the learning steps, one evaluation at the end
TrainerConfig bench_trainer_config(const TrainBenchOptions& o) {
  TrainerConfig c;
  c.seed = o.seed;
  c.n_env = o.envs;
  c.env_threads = o.threads;
  c.learner_threads = o.threads;
  c.learning_starts = o.warmup;
  c.total_steps = o.warmup + o.steps;
  c.updates_per_step = o.updates_per_step;
  c.buffer_capacity = std::max<std::int64_t>(c.total_steps, o.batch);
  c.eval_interval = c.total_steps + 1;  // only the final evaluation, excluded from the timing
  c.eval_episodes = 1;
  c.log_interval = c.total_steps;
  c.agent.algo = o.algo;
  c.agent.hidden = parse_widths(o.hidden);
  c.agent.batch_size = o.batch;
  c.agent.n_shards = o.shards;
  c.async_envs = o.async;
  return c;
}

// env steps per second of the training pool alone on random actions (n_env_base batches' worth),
// from the trainer's state after training
double env_only_rate(Trainer& t, const TrainBenchOptions& o, Rng& rng, int n_env_base) {
  std::vector<float> acts(static_cast<size_t>(o.envs) * t.task_info().act_dim, 0.f);
  const auto random_actions = [&] {
    for (size_t k = 0; k < acts.size(); ++k) {
      const int j = static_cast<int>(k % t.task_info().act_dim);
      acts[k] = static_cast<float>(rng.uniform(t.task_info().act_low[j], t.task_info().act_high[j]));
    }
  };
  double env_only = 0;
  if (o.async) {
    // every env sent once, then each recv()'s envs sent straight back: n_env_base batches' worth
    EnvPool& pool = t.pool();
    const int bs = pool.batch_size();
    std::vector<std::int32_t> ids(static_cast<size_t>(o.envs));
    for (int e = 0; e < o.envs; ++e) ids[static_cast<size_t>(e)] = e;
    random_actions();
    const double t0 = now_seconds();
    pool.send(acts, ids);
    const int recvs = n_env_base * o.envs / bs;
    for (int i = 0; i < recvs; ++i) {
      const Batch& b = pool.recv();
      random_actions();
      pool.send(std::span<const float>(acts.data(), static_cast<size_t>(bs) * t.task_info().act_dim), b.env_id);
    }
    env_only = static_cast<double>(recvs) * bs / (now_seconds() - t0);
    for (int got = 0; got < o.envs; got += bs) pool.recv();  // (the pool idle again)
  } else {
    const double t0 = now_seconds();
    for (int i = 0; i < n_env_base; ++i) {
      random_actions();
      t.pool().step(acts);
    }
    env_only = static_cast<double>(n_env_base) * o.envs / (now_seconds() - t0);
  }
  return env_only;
}

void run_once(const TrainBenchOptions& o) {
  const TrainerConfig c = bench_trainer_config(o);
  Trainer t(c, make_task(o.env));

  // warm-up, then the learning phase measured on its own
  while (t.env_steps() < o.warmup && !t.done()) t.step();
  const LoopTiming w = t.timing();
  const std::int64_t steps0 = t.env_steps(), updates0 = t.updates();
  while (!t.done()) t.step();
  t.drain();
  LoopTiming l = t.timing();
  const double eval = l.eval - w.eval;
  const double total = (l.total - w.total) - eval;
  const double env = l.env - w.env, act = l.act - w.act, update = l.update - w.update, store = l.store - w.store;
  const double other = total - env - act - update - store;
  const double learn_steps = static_cast<double>(t.env_steps() - steps0);
  const double learn_updates = static_cast<double>(t.updates() - updates0);

  // baselines on the same state: updates alone, env stepping alone
  MiniBatch mb;
  mb.resize(o.batch, t.task_info().obs_dim, t.task_info().act_dim);
  Rng rng(o.seed, StreamPurpose::kLearner, 77);
  const int n_base = static_cast<int>(std::min<std::int64_t>(500, std::max<std::int64_t>(50, o.steps / 4)));
  const double t0 = now_seconds();
  for (int i = 0; i < n_base; ++i) {
    t.replay().sample(mb);
    t.agent().update(mb, rng);
  }
  const double update_only = n_base / (now_seconds() - t0);
  const double env_only = env_only_rate(t, o, rng, n_base * 4);

  std::printf(
      "{\"bench\":\"train\",\"env\":\"%s\",\"algo\":\"%s\",\"hidden\":\"%s\",\"batch\":%d,\"shards\":%d,\"envs\":%d,\"async\":%s,\"threads\":%d,"
      "\"warmup_steps\":%lld,\"learning_steps\":%.0f,\"updates\":%.0f,\"env_steps_per_s\":%.1f,\"updates_per_s\":%.1f,"
      "\"training_time_s\":%.3f,\"learning_time_s\":%.3f,\"split_env\":%.4f,\"split_act\":%.4f,\"split_update\":%.4f,"
      "\"split_store\":%.4f,\"split_other\":%.4f,\"loop_overhead\":%.4f,\"update_only_per_s\":%.1f,"
      "\"env_only_steps_per_s\":%.1f,\"final_eval_return\":%.2f,%s}\n",
      o.env.c_str(), o.algo.c_str(), o.hidden.c_str(), o.batch, resolved_shards(c.agent), o.envs, o.async ? "true" : "false", o.threads, static_cast<long long>(o.warmup),
      learn_steps, learn_updates, learn_steps / total, learn_updates / total, l.total - l.eval, total, env / total,
      act / total, update / total, store / total, other / total, (total - env - update) / total, update_only, env_only,
      t.last_eval().mean, bench_context_json().c_str());
  std::fflush(stdout);
}

}  // namespace

void add_train_bench_command(CLI::App& bench) {
  auto o = std::make_shared<TrainBenchOptions>();
  auto* cmd = bench.add_subcommand("train", "end-to-end training speed of the real loop, with its time split");
  cmd->add_option("--env", o->env, "task id")->capture_default_str();
  cmd->add_option("--algo", o->algo, algorithm_choices_text())->capture_default_str()->check(CLI::IsMember(algorithm_names()));
  cmd->add_option("--hidden", o->hidden, "hidden widths")->capture_default_str();
  cmd->add_option("--batch", o->batch, "mini-batch size")->capture_default_str()->check(CLI::Range(1, 1 << 20));
  cmd->add_option("--shards", o->shards, "fixed mini-batch shards (results depend on it, not on threads)")->capture_default_str()->check(CLI::Range(0, 1024));
  cmd->add_option("--steps", o->steps, "measured learning steps after the warm-up")->capture_default_str()->check(CLI::Range(1, 1 << 30));
  cmd->add_option("--warmup", o->warmup, "random-action steps before learning")->capture_default_str()->check(CLI::Range(0, 1 << 30));
  cmd->add_option("--envs", o->envs, "envs in the pool")->capture_default_str()->check(CLI::Range(1, 4096));
  cmd->add_option("--threads", o->threads, "threads (pool and learner)")->capture_default_str()->check(CLI::Range(1, 1024));
  cmd->add_option("--updates-per-step", o->updates_per_step, "update-to-data ratio")->capture_default_str()->check(CLI::Range(0.0, 1000.0));
  cmd->add_flag("--async", o->async, "the asynchronous training pool (run.async_envs; --envs even, batch envs / 2)");
  cmd->add_option("--repeats", o->repeats, "runs (lines)")->capture_default_str()->check(CLI::Range(1, 1000));
  cmd->add_option("--seed", o->seed, "seed")->capture_default_str();
  cmd->callback([o] {
    find_task(o->env);
    if (o->shards > o->batch) throw CLI::ValidationError("--shards", "more shards than samples in the batch");
    for (int r = 0; r < o->repeats; ++r) run_once(*o);
  });
}

}  // namespace curio
