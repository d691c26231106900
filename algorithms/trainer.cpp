#include "algorithms/trainer.hpp"

#include <chrono>
#include <cmath>
#include <limits>
#include <numeric>

#include "engine/error.hpp"
#include "engine/nn/threads.hpp"

namespace curio {
namespace {

double now() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }

// seconds spent in a scope, added to a counter
struct Stopwatch {
  double& into;
  double t0 = now();
  explicit Stopwatch(double& d) : into(d) {}
  ~Stopwatch() { into += now() - t0; }
};

void check_config(const TrainerConfig& c) {
  auto require = [](bool ok, const std::string& what) {
    if (!ok) throw Error("training configuration: " + what);
  };
  require(c.total_steps >= 1, "total_steps must be >= 1");
  require(c.n_env >= 1, "n_env must be >= 1");
  require(c.env_threads >= 1 && c.learner_threads >= 1, "thread counts must be >= 1");
  require(c.learning_starts >= 0, "learning_starts must be >= 0");
  require(c.updates_per_step >= 0, "updates_per_step must be >= 0");
  require(c.buffer_capacity >= c.agent.batch_size, "buffer capacity must hold at least one mini-batch");
  require(c.eval_interval >= 1 && c.eval_episodes >= 1, "eval_interval and eval_episodes must be >= 1");
  require(c.log_interval >= 1, "log_interval must be >= 1");
  require(!c.async_envs || (c.n_env >= 2 && c.n_env % 2 == 0),
          "the asynchronous env pool (run.async_envs) needs an even number of envs >= 2 (env.envs = " +
              std::to_string(c.n_env) + ")");
}

constexpr std::uint64_t kEvalSeedMix = 0x9e3779b97f4a7c15ULL;

}  // namespace

Trainer::Trainer(const TrainerConfig& config, std::shared_ptr<const Task> task)
    : config_((check_config(config), config)),
      task_(std::move(task)),
      pool_(task_, {.n_env = config.n_env,
                    .n_threads = config.env_threads,
                    .seed = config.seed,
                    .batch_size = config.async_envs ? config.n_env / 2 : 0}),
      eval_pool_(task_, {.n_env = config.eval_episodes, .n_threads = config.env_threads, .seed = config.seed ^ kEvalSeedMix}),
      replay_(config.buffer_capacity, task_->info().obs_dim, task_->info().act_dim, config.seed),
      agent_(make_agent(config.agent, task_->info(), config.seed)),
      sampler_rng_(config.seed, StreamPurpose::kEnvSample, 0),
      learner_rng_(config.seed, StreamPurpose::kLearner, 0),
      eval_rng_(config.seed, StreamPurpose::kEval, 0),
      visits_(resolve_visitation(config.visitation, task_->info())) {
  const TaskInfo& ti = task_->info();
  nn::set_threads(config.learner_threads);
  batch_.resize(config.agent.batch_size, ti.obs_dim, ti.act_dim);
  if (config.async_envs) {
    // every env's first observation: the pool has them all ready after async_reset
    obs_.assign(static_cast<size_t>(config.n_env) * ti.obs_dim, 0.f);
    pool_.async_reset();
    held_.reserve(static_cast<size_t>(config.n_env));
    for (int got = 0; got < config.n_env; got += pool_.batch_size()) {
      const Batch& b = pool_.recv();
      for (int r = 0; r < b.n_env; ++r) {
        const auto row = b.obs_row(r);
        std::copy(row.begin(), row.end(), obs_.begin() + static_cast<std::ptrdiff_t>(b.env_id[r]) * ti.obs_dim);
        held_.push_back(b.env_id[r]);
      }
    }
    rows_obs_.assign(static_cast<size_t>(config.n_env) * ti.obs_dim, 0.f);
    rows_actions_.assign(static_cast<size_t>(config.n_env) * ti.act_dim, 0.f);
    rows_source_.assign(static_cast<size_t>(config.n_env), 0);
  } else {
    obs_ = pool_.reset().obs;
  }
  actions_.assign(static_cast<size_t>(config.n_env) * ti.act_dim, 0.f);
  act_episode_.assign(static_cast<size_t>(config.n_env), 0);
  act_source_.assign(static_cast<size_t>(config.n_env), static_cast<std::uint8_t>(ReplaySource::kPolicy));
  eval_actions_.assign(static_cast<size_t>(config.eval_episodes) * ti.act_dim, 0.f);
  next_log_ = config.log_interval;
  next_eval_ = config.eval_interval;
  start_time_ = now();
}

double Trainer::wall_seconds() const { return now() - start_time_; }

void Trainer::step() {
  if (done()) return;
  if (config_.async_envs) return step_async();
  Stopwatch total(timing_.total);
  const TaskInfo& ti = task_->info();
  const int n_env = config_.n_env;

  // actions: uniform random during warm-up, then the exploring policy
  {
    Stopwatch sw(timing_.act);
    if (env_steps_ < config_.learning_starts) {
      random_actions(actions_, act_source_, n_env);
    } else {
      for (int i = 0; i < n_env; ++i) act_episode_[static_cast<size_t>(i)] = pool_.episode_id(i);
      agent_->act_training(obs_, n_env, sampler_rng_, actions_, ActStep{act_episode_, act_source_});
    }
  }

  // simulate. When stepping takes long (MuJoCo tasks) on several of the pool's threads, the
  // kernels' spinning workers are told to sleep first, so that they do not take cores from the
  // env pool; for cheap steps (Pendulum) or a single env (one core busy, the other free) they keep
  // spinning and the next update starts without a wake-up
  const Batch* b;
  const double env_before = timing_.env;
  {
    Stopwatch sw(timing_.env);
    if (last_env_seconds_ > 20e-6 && pool_.threads() > 1 && n_env > 1) nn::park_threads();
    b = &pool_.step(actions_);
  }
  last_env_seconds_ = timing_.env - env_before;

  // store; the next observations (reset rows for finished envs) become the current ones
  {
    Stopwatch sw(timing_.store);
    agent_->observe(obs_, n_env);
    visits_.add(obs_, n_env, ti.obs_dim);
    replay_.add(obs_, actions_, *b, act_source_);
    std::copy(b->obs.begin(), b->obs.end(), obs_.begin());
    for (int i = 0; i < n_env; ++i) {
      if (b->reward[static_cast<size_t>(i)] > 0) visits_.rewarded(env_steps_ + n_env);
      finished_episode(*b, i, env_steps_ + n_env);
    }
  }
  env_steps_ += n_env;
  finish_iteration(n_env);
}

void Trainer::step_async() {
  Stopwatch total(timing_.total);
  const TaskInfo& ti = task_->info();
  // actions for the envs the loop holds, gathered into rows, then sent
  const int k = static_cast<int>(held_.size());
  const std::span<float> acts(rows_actions_.data(), static_cast<size_t>(k) * ti.act_dim);
  {
    Stopwatch sw(timing_.act);
    const bool warm_up = env_steps_ < config_.learning_starts;
    for (int r = 0; r < k; ++r) {
      const auto e = static_cast<size_t>(held_[static_cast<size_t>(r)]);
      std::copy_n(obs_.begin() + static_cast<std::ptrdiff_t>(e) * ti.obs_dim, ti.obs_dim,
                  rows_obs_.begin() + static_cast<std::ptrdiff_t>(r) * ti.obs_dim);
      act_episode_[static_cast<size_t>(r)] = pool_.episode_id(static_cast<int>(e));  // a held env: no worker touches it
    }
    if (warm_up) {
      random_actions(acts, rows_source_, k);
    } else {
      agent_->act_training(std::span<const float>(rows_obs_.data(), static_cast<size_t>(k) * ti.obs_dim), k, sampler_rng_,
                           acts, ActStep{std::span<const std::int64_t>(act_episode_.data(), static_cast<size_t>(k)),
                                         std::span<std::uint8_t>(rows_source_.data(), static_cast<size_t>(k))});
    }
    for (int r = 0; r < k; ++r) {
      const auto e = static_cast<size_t>(held_[static_cast<size_t>(r)]);
      std::copy_n(acts.begin() + static_cast<std::ptrdiff_t>(r) * ti.act_dim, ti.act_dim,
                  actions_.begin() + static_cast<std::ptrdiff_t>(e) * ti.act_dim);
      act_source_[e] = rows_source_[static_cast<size_t>(r)];
    }
  }
  {
    Stopwatch sw(timing_.env);
    pool_.send(acts, held_);
    held_.clear();
  }
  // the first envs to finish (the rest step on in the pool's workers while this half is used)
  const Batch* b;
  {
    Stopwatch sw(timing_.env);
    b = &pool_.recv();
  }
  finish_iteration(absorb(*b));
}

int Trainer::absorb(const Batch& b) {
  Stopwatch sw(timing_.store);
  const TaskInfo& ti = task_->info();
  const int n = static_cast<int>(std::min<std::int64_t>(b.n_env, config_.total_steps - env_steps_));
  // each row's observation before its step, its action and source, in the batch's row order
  for (int r = 0; r < b.n_env; ++r) {
    const auto e = static_cast<size_t>(b.env_id[static_cast<size_t>(r)]);
    std::copy_n(obs_.begin() + static_cast<std::ptrdiff_t>(e) * ti.obs_dim, ti.obs_dim,
                rows_obs_.begin() + static_cast<std::ptrdiff_t>(r) * ti.obs_dim);
    std::copy_n(actions_.begin() + static_cast<std::ptrdiff_t>(e) * ti.act_dim, ti.act_dim,
                rows_actions_.begin() + static_cast<std::ptrdiff_t>(r) * ti.act_dim);
    rows_source_[static_cast<size_t>(r)] = act_source_[e];
  }
  if (n > 0) {
    agent_->observe(std::span<const float>(rows_obs_.data(), static_cast<size_t>(n) * ti.obs_dim), n);
    visits_.add(std::span<const float>(rows_obs_.data(), static_cast<size_t>(n) * ti.obs_dim), n, ti.obs_dim);
    replay_.add(rows_obs_, rows_actions_, b, rows_source_, n);
  }
  for (int r = 0; r < b.n_env; ++r) {
    const auto e = static_cast<size_t>(b.env_id[static_cast<size_t>(r)]);
    const auto row = b.obs_row(r);
    std::copy(row.begin(), row.end(), obs_.begin() + static_cast<std::ptrdiff_t>(e) * ti.obs_dim);
    held_.push_back(static_cast<std::int32_t>(e));
    if (r < n) {
      if (b.reward[static_cast<size_t>(r)] > 0) visits_.rewarded(env_steps_ + n);
      finished_episode(b, r, env_steps_ + n);
    }
  }
  env_steps_ += n;
  return n;
}

void Trainer::random_actions(std::span<float> actions, std::span<std::uint8_t> sources, int n) {
  const TaskInfo& ti = task_->info();
  std::fill_n(sources.begin(), n, static_cast<std::uint8_t>(ReplaySource::kRandom));
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < ti.act_dim; ++j)
      actions[static_cast<size_t>(i) * ti.act_dim + j] = static_cast<float>(sampler_rng_.uniform(ti.act_low[j], ti.act_high[j]));
}

void Trainer::finished_episode(const Batch& b, int row, std::int64_t step) {
  if (!b.done(row) || b.unstable[row]) return;
  if (b.terminated[row]) visits_.terminated(step);
  ++episodes_;
  recent_returns_.push_back(b.episode_return[row]);
  recent_lengths_.push_back(b.episode_length[row]);
  if (recent_returns_.size() > 100) {
    recent_returns_.pop_front();
    recent_lengths_.pop_front();
  }
}

void Trainer::drain() {
  Stopwatch total(timing_.total);
  while (in_flight() > 0) {
    const Batch* b;
    {
      Stopwatch sw(timing_.env);
      b = &pool_.recv();
    }
    if (const int n = absorb(*b); n > 0) finish_iteration(n);  // (past the budget nothing is due)
  }
}

void Trainer::finish_iteration(int stored) {
  // gradient updates due at this point (update-to-data ratio, after the warm-up)
  if (env_steps_ >= config_.learning_starts && replay_.size() >= config_.agent.batch_size) {
    Stopwatch sw(timing_.update);
    updates_owed_ += config_.updates_per_step * stored;
    while (updates_owed_ >= 1.0) {
      replay_.sample(batch_);
      agent_->update(batch_, learner_rng_);
      updates_owed_ -= 1.0;
    }
  }

  // evaluation and log rows
  bool eval_now = false;
  if (env_steps_ >= next_eval_ || done()) {
    Stopwatch sw(timing_.eval);
    last_eval_ = evaluate();
    has_eval_ = true;
    eval_now = true;
    while (next_eval_ <= env_steps_) next_eval_ += config_.eval_interval;
  }
  if (env_steps_ >= next_log_ || eval_now || done()) {
    emit_row(eval_now);
    while (next_log_ <= env_steps_) next_log_ += config_.log_interval;
  }
}

LoopState Trainer::loop_state() const {
  LoopState s;
  s.env_steps = env_steps_;
  s.episodes = episodes_;
  s.next_log = next_log_;
  s.next_eval = next_eval_;
  s.updates_owed = updates_owed_;
  s.sampler = sampler_rng_.state();
  s.learner = learner_rng_.state();
  s.eval = eval_rng_.state();
  s.obs = obs_;
  s.recent_returns.assign(recent_returns_.begin(), recent_returns_.end());
  s.recent_lengths.assign(recent_lengths_.begin(), recent_lengths_.end());
  s.has_eval = has_eval_;
  s.last_eval = last_eval_;
  s.wall_s = wall_seconds();
  s.visitation = visits_.state();
  return s;
}

void Trainer::set_loop_state(const LoopState& s) {
  auto require = [](bool ok, const std::string& what) {
    if (!ok) throw Error("loop state: " + what);
  };
  // (the asynchronous form stores batches of n_env / 2 and clamps the last one at the budget)
  require(s.env_steps >= 0 && s.env_steps <= config_.total_steps && (config_.async_envs || s.env_steps % config_.n_env == 0),
          "env_steps " + std::to_string(s.env_steps) + " is not a multiple of n_env in [0, total_steps = " +
              std::to_string(config_.total_steps) + "]");
  require(in_flight() == 0, "the asynchronous pool has envs in flight (drain() first)");
  require(s.episodes >= 0, "episodes " + std::to_string(s.episodes) + " is negative");
  require(s.next_log > s.env_steps - config_.n_env && s.next_eval > s.env_steps - config_.n_env,
          "next_log / next_eval lie in the past");
  require(std::isfinite(s.updates_owed) && s.updates_owed >= 0 && s.updates_owed < 1.0 + config_.updates_per_step * config_.n_env,
          "updates_owed " + std::to_string(s.updates_owed) + " is out of range");
  require(s.obs.size() == obs_.size(), "obs has " + std::to_string(s.obs.size()) + " values, expected " +
                                           std::to_string(obs_.size()));
  require(s.recent_returns.size() == s.recent_lengths.size() && s.recent_returns.size() <= 100,
          "recent episode lists have unequal or too many entries");
  require(!s.has_eval || s.last_eval.returns.size() == static_cast<size_t>(config_.eval_episodes),
          "last evaluation has " + std::to_string(s.last_eval.returns.size()) + " returns, expected " +
              std::to_string(config_.eval_episodes));
  visits_.set_state(s.visitation);  // checks its own sizes and values first
  env_steps_ = s.env_steps;
  episodes_ = s.episodes;
  next_log_ = s.next_log;
  next_eval_ = s.next_eval;
  updates_owed_ = s.updates_owed;
  sampler_rng_.set_state(s.sampler);
  learner_rng_.set_state(s.learner);
  eval_rng_.set_state(s.eval);
  obs_ = s.obs;
  recent_returns_.assign(s.recent_returns.begin(), s.recent_returns.end());
  recent_lengths_.assign(s.recent_lengths.begin(), s.recent_lengths.end());
  has_eval_ = s.has_eval;
  last_eval_ = s.last_eval;
  rows_.clear();
  start_time_ = now() - s.wall_s;
}

EvalResult Trainer::evaluate() {
  const TaskInfo& ti = task_->info();
  const int n = config_.eval_episodes;
  EvalResult r;
  r.returns.assign(static_cast<size_t>(n), std::numeric_limits<double>::quiet_NaN());
  std::vector<std::uint8_t> finished(static_cast<size_t>(n), 0);
  const Batch& first = eval_pool_.reset();
  std::vector<float> obs(first.obs);
  int remaining = n;
  // every env runs its first episode to the end; later episodes are ignored
  while (remaining > 0) {
    agent_->act(obs, n, /*explore=*/false, eval_rng_, eval_actions_);
    const Batch& b = eval_pool_.step(eval_actions_);
    for (int i = 0; i < n; ++i) {
      if (finished[i] || !b.done(i)) continue;
      finished[i] = 1;
      r.returns[i] = b.episode_return[i];
      --remaining;
    }
    obs.assign(b.obs.begin(), b.obs.end());
  }
  (void)ti;
  return summarize_returns(std::move(r.returns));
}

EvalResult summarize_returns(std::vector<double> returns) {
  EvalResult r;
  r.returns = std::move(returns);
  const double n = static_cast<double>(r.returns.size());
  r.mean = std::accumulate(r.returns.begin(), r.returns.end(), 0.0) / n;
  double var = 0;
  for (double x : r.returns) var += (x - r.mean) * (x - r.mean);
  r.std = std::sqrt(var / n);
  return r;
}

void Trainer::emit_row(bool with_eval) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  LogRow row;
  row.step = env_steps_;
  const double wall = wall_seconds();
  auto mean = [&](const std::deque<double>& d) {
    return d.empty() ? nan : std::accumulate(d.begin(), d.end(), 0.0) / static_cast<double>(d.size());
  };
  row.values = {{"time/env_steps", static_cast<double>(env_steps_)},
                {"time/wall_s", wall},
                {"time/sps", wall > 0 ? static_cast<double>(env_steps_) / wall : nan},
                {"time/updates", static_cast<double>(agent_->updates())},
                {"time/episodes", static_cast<double>(episodes_)},
                {"rollout/ep_return_mean", mean(recent_returns_)},
                {"rollout/ep_len_mean", mean(recent_lengths_)},
                {"rollout/unstable_steps", static_cast<double>(pool_.unstable_count())},
                {"eval/return_mean", with_eval ? last_eval_.mean : nan},
                {"eval/return_std", with_eval ? last_eval_.std : nan}};
  if (visits_.enabled()) {
    row.values.insert(row.values.end(), {{"explore/coverage", visits_.coverage()},
                                         {"explore/entropy", visits_.entropy()},
                                         {"explore/max_position", visits_.max_x()},
                                         {"explore/first_goal_step", visits_.first_goal_step()}});
    row.visitation = visits_.state().counts;
  }
  const bool trained = agent_->updates() > 0;
  for (const Metric& m : agent_->metrics()) {
    const std::string name = m.name;
    row.values.emplace_back(name.find('/') == std::string::npos ? "train/" + name : name, trained ? m.value : nan);
  }
  rows_.push_back(std::move(row));
}

bool Trainer::pop_row(LogRow& row) {
  if (rows_.empty()) return false;
  row = std::move(rows_.front());
  rows_.pop_front();
  return true;
}

}  // namespace curio
