#pragma once
// The interface every off-policy agent offers the training loop: batched acting, one gradient
// update from a replay mini-batch, metrics under CleanRL/SB3 names, and a visitor over all
// state (for checkpoints and tests). An agent does no I/O and allocates nothing after warm-up.
#include <cstdint>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "engine/replay.hpp"
#include "engine/rng.hpp"
#include "engine/task.hpp"

namespace curio {

// hyper-parameters shared by the actor-critic agents (defaults: envs.md §4, CleanRL's choices)
struct AgentConfig {
  std::string algo = "sac";          // sac | td3
  std::vector<int> hidden{256, 256};
  int batch_size = 256;
  double gamma = 0.99;
  double tau = 0.005;
  double policy_lr = 3e-4;           // SAC actor (TD3: actor and critics use learning_rate)
  double q_lr = 1e-3;                // SAC critics and temperature
  double learning_rate = 3e-4;       // TD3
  double alpha = 1.0;                // SAC initial / fixed temperature (autotune starts at log alpha = 0)
  bool autotune = true;              // SAC: learn the temperature towards -|A|
  int policy_frequency = 1;          // SAC: 1; TD3: 2 (delayed actor and targets)
  double exploration_noise = 0.1;    // TD3: Gaussian action noise, in units of the action scale
  double policy_noise = 0.2;         // TD3: target policy smoothing
  double noise_clip = 0.5;           // TD3
  int n_shards = 0;                  // fixed mini-batch shards (results independent of threads);
                                     // 0 = auto, see shards_for_batch
};

// the automatic shard count: one shard per 64 samples, 1 to 4. A function of the batch size only,
// so a run stays a function of its configuration, never of the threads. Measured on the 2-core
// build machine: at 256 x 256, batch 256, 4 shards run fastest on 2 threads; at 64 x 64, batch 100
// (Pendulum), 1 shard of 100 columns runs 1.15x faster than 4 of 25 (the GEMM tiles are 8 wide)
inline int shards_for_batch(int batch_size) { return batch_size < 64 ? 1 : batch_size / 64 > 4 ? 4 : batch_size / 64; }
inline int resolved_shards(const AgentConfig& c) { return c.n_shards > 0 ? c.n_shards : shards_for_batch(c.batch_size); }

struct Metric {
  const char* name;
  double value;
};

// called for every state tensor: name, pointer, rows, cols (row-major export is the caller's)
using FloatVisitor = std::function<void(const std::string& name, float* data, std::int64_t rows, std::int64_t cols)>;
using IntVisitor = std::function<void(const std::string& name, std::int64_t& value)>;

class Agent {
 public:
  virtual ~Agent() = default;
  virtual const char* algo() const = 0;
  // actions for n observations (n x obs_dim, row-major) into out (n x act_dim); explore adds the
  // algorithm's exploration (SAC: sample the policy; TD3: Gaussian noise) from rng
  virtual void act(std::span<const float> obs, int n, bool explore, Rng& rng, std::span<float> out) = 0;
  // one gradient update on a mini-batch; noise for the update is drawn from rng
  virtual void update(const MiniBatch& batch, Rng& rng) = 0;
  // metrics of the last update (names as CleanRL logs them under train/)
  virtual std::span<const Metric> metrics() const = 0;
  // every piece of state that determines the future
  virtual void visit(const FloatVisitor& f, const IntVisitor& g) = 0;
  virtual std::int64_t updates() const = 0;
};

// build an agent for a task (its dimensions and action bounds) from the configuration
std::unique_ptr<Agent> make_agent(const AgentConfig& config, const TaskInfo& task, std::uint64_t seed);

}  // namespace curio
