#pragma once
// The training loop as a state object: step() does one iteration (act in every env, step the
// pool, store the transitions, run the updates that are due, evaluate and emit log rows when
// due). It does no I/O: the driver (io/) writes the rows it hands out, handles signals and
// checkpoints, so the whole loop state can be saved and restored between two step() calls.
//
// With async_envs the training pool is EnvPool's asynchronous form with batch n_env / 2: an
// iteration sends the envs it holds (their actions from the policy), then takes the n_env / 2
// that finish first, stores their transitions and runs the updates they make due, while the other
// half steps in the pool's workers (env stepping overlaps acting and learning). Which envs finish
// first depends on timing, so such a run is not reproducible, across runs or thread counts; the
// synchronous default is. drain() takes every env still in flight (their transitions stored, and
// what they make due done) so that the loop can be checkpointed: the driver drains before every
// checkpoint; a resumed run continues from the drained state (not bit-for-bit, as said). The
// budget is exact: transitions past total_steps are not stored.
#include <cstdint>
#include <deque>
#include <memory>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "algorithms/agent.hpp"
#include "algorithms/visitation.hpp"
#include "engine/env_pool.hpp"
#include "engine/replay.hpp"

namespace curio {

struct TrainerConfig {
  std::uint64_t seed = 0;
  std::int64_t total_steps = 100000;    // env steps (transitions over all envs)
  int n_env = 1;                        // envs in the training pool
  int env_threads = 1;                  // TBB arena of the pools
  int learner_threads = 1;              // OpenMP threads of the kernels
  std::int64_t learning_starts = 5000;  // uniform random actions (and no updates) before this step
  double updates_per_step = 1.0;        // update-to-data ratio: gradient updates per env step
  std::int64_t buffer_capacity = 1000000;
  std::int64_t eval_interval = 5000;    // env steps between evaluations (and one at the end)
  int eval_episodes = 10;               // deterministic-policy episodes per evaluation
  std::int64_t log_interval = 1000;     // env steps between log rows
  bool async_envs = false;              // the asynchronous pool (module comment; needs an even n_env >= 2)
  AgentConfig agent;
  VisitationRequest visitation;         // state-visitation histogram (visitation.hpp)
};

// one row of learning-curve values, SB3-style names ("time/env_steps", "eval/return_mean", ...)
struct LogRow {
  std::int64_t step = 0;
  std::vector<std::pair<std::string, double>> values;
  std::vector<std::int64_t> visitation;  // (bins x bins) cumulative counts at this row; empty when off
};

struct EvalResult {
  double mean = 0, std = 0;
  std::vector<double> returns;
};

// the mean and (population) standard deviation of evaluation returns
EvalResult summarize_returns(std::vector<double> returns);

// wall-time split of the loop (seconds)
struct LoopTiming {
  double env = 0;     // EnvPool::step
  double act = 0;     // policy inference and random actions
  double update = 0;  // replay sampling and gradient updates
  double eval = 0;    // evaluation episodes
  double store = 0;   // replay insertion
  double total = 0;   // everything inside step()
};

// the loop's own state between two step() calls: with the agent's state (Agent::visit), the
// replay buffer and both pools' slots it is everything that determines the rest of a run
// (checkpoints save and restore it; io/files/checkpoint.cpp)
struct LoopState {
  std::int64_t env_steps = 0, episodes = 0, next_log = 0, next_eval = 0;
  double updates_owed = 0;
  RngState sampler, learner, eval;
  std::vector<float> obs;                             // (n_env x obs_dim) current observations
  std::vector<double> recent_returns, recent_lengths;  // last <= 100 finished training episodes
  bool has_eval = false;
  EvalResult last_eval;
  double wall_s = 0;  // wall-clock seconds so far (reporting only; never affects the run)
  VisitationState visitation;
};

class Trainer {
 public:
  // the task is built by the caller (io/ knows the registry; algorithms depend on engine only)
  Trainer(const TrainerConfig& config, std::shared_ptr<const Task> task);

  // one iteration over all envs; no-op once done()
  void step();
  // the asynchronous form: take every env in flight (module comment); a no-op when none is (and
  // always for the synchronous form). After it the pools can be saved.
  void drain();
  // envs sent and not yet taken back (asynchronous form; the loop holds all the others)
  int in_flight() const { return config_.async_envs ? config_.n_env - static_cast<int>(held_.size()) : 0; }
  bool done() const { return env_steps_ >= config_.total_steps; }

  // evaluate the deterministic policy over eval_episodes episodes (one per env of the eval pool)
  EvalResult evaluate();

  // log rows produced so far and not yet taken
  bool pop_row(LogRow& row);

  const TrainerConfig& config() const { return config_; }
  const TaskInfo& task_info() const { return pool_.info(); }
  std::int64_t env_steps() const { return env_steps_; }
  std::int64_t episodes() const { return episodes_; }
  std::int64_t updates() const { return agent_->updates(); }
  const LoopTiming& timing() const { return timing_; }
  const EvalResult& last_eval() const { return last_eval_; }
  bool has_eval() const { return has_eval_; }
  Agent& agent() { return *agent_; }
  EnvPool& pool() { return pool_; }
  EnvPool& eval_pool() { return eval_pool_; }
  // the loop state (see LoopState); set_loop_state checks sizes and invariants against the
  // configuration, throwing curio::Error naming what is wrong. The pools, replay and agent are
  // restored through their own accessors.
  LoopState loop_state() const;
  void set_loop_state(const LoopState& s);
  ReplayBuffer& replay() { return replay_; }
  const Visitation& visitation() const { return visits_; }

 private:
  void emit_row(bool with_eval);
  void step_async();
  // the asynchronous form: store the transitions of a recv()'s rows (up to the budget) and take
  // their envs back; returns the number stored
  int absorb(const Batch& b);
  // the updates that the last `stored` env steps made due, then evaluation and log rows
  void finish_iteration(int stored);
  // uniform random warm-up actions for n rows (sampler stream, row by row), sources kRandom
  void random_actions(std::span<float> actions, std::span<std::uint8_t> sources, int n);
  // row `row` of a pool batch, if it ended an episode: the episode counters and recent returns;
  // step: the env step its termination is logged at (visitation)
  void finished_episode(const Batch& b, int row, std::int64_t step);
  double wall_seconds() const;

  TrainerConfig config_;
  std::shared_ptr<const Task> task_;
  EnvPool pool_;
  EnvPool eval_pool_;
  ReplayBuffer replay_;
  std::unique_ptr<Agent> agent_;
  MiniBatch batch_;
  Rng sampler_rng_;  // random warm-up actions and exploration noise
  Rng learner_rng_;  // noise of the updates
  Rng eval_rng_;     // (unused noise of deterministic acting; kept for symmetry of act())
  std::vector<float> obs_;          // (n_env x obs_dim) observations the next actions are taken in
  std::vector<float> actions_;      // (n_env x act_dim)
  std::vector<std::int64_t> act_episode_;  // (n_env) the episode of each obs_ row
  std::vector<std::uint8_t> act_source_;   // (n_env) ReplaySource of each action
  std::vector<float> eval_actions_;  // (eval_episodes x act_dim)
  std::int64_t env_steps_ = 0;
  std::int64_t episodes_ = 0;
  double updates_owed_ = 0;         // fractional updates carried between iterations
  std::int64_t next_log_ = 0, next_eval_ = 0;
  std::deque<double> recent_returns_, recent_lengths_;  // last 100 finished training episodes
  EvalResult last_eval_;
  bool has_eval_ = false;
  Visitation visits_;
  std::deque<LogRow> rows_;
  LoopTiming timing_;
  double start_time_ = 0;
  double last_env_seconds_ = 0;  // duration of the last pool step (timing only, never results)
  // the asynchronous form: envs held by the loop (received, not sent; the rest are in flight),
  // and row-gathered copies of what the held envs' rows need (acting; storing a recv())
  std::vector<std::int32_t> held_;
  std::vector<float> rows_obs_, rows_actions_;
  std::vector<std::uint8_t> rows_source_;
};

}  // namespace curio
