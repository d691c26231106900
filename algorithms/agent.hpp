#pragma once
// The interface every off-policy agent offers the training loop: batched acting, one gradient
// update from a replay mini-batch, metrics under CleanRL/SB3 names, and a visitor over all
// state (for checkpoints and tests). An agent does no I/O and allocates nothing after warm-up.
// Agents are built through the registry (algorithms/registry.hpp), never named elsewhere.
#include <algorithm>
#include <cstdint>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "engine/replay.hpp"
#include "engine/rng.hpp"
#include "engine/settings.hpp"
#include "engine/task.hpp"

namespace curio {

// what every actor-critic agent shares (defaults: CleanRL's choices); an algorithm's own keys
// ("sac.policy_lr", "td3.policy_frequency", "intrinsic.model", ...) are in `settings`, which
// holds every registered algorithm's keys at their declared defaults until set: an AgentConfig
// built in code for TD3 gets TD3's defaults
struct AgentConfig {
  AgentConfig();
  std::string algo = "sac";          // a registered algorithm (registry.hpp)
  std::vector<int> hidden{256, 256};
  bool layer_norm = false;           // LayerNorm in the hidden layers of actors and critics
  int batch_size = 256;
  double gamma = 0.99;
  double tau = 0.005;
  int n_shards = 0;                  // fixed mini-batch shards (results independent of threads);
                                     // 0 = auto, see shards_for_batch
  Settings settings;                 // the algorithms' own keys
};

// the automatic shard count: one shard per 64 samples, 1 to 4. A function of the batch size only,
// so a run stays a function of its configuration, never of the threads. Measured on the 2-core
// build machine: at 256 x 256, batch 256, 4 shards run fastest on 2 threads; at 64 x 64, batch 100
// (Pendulum), 1 shard of 100 columns runs 1.15x faster than 4 of 25 (the GEMM tiles are 8 wide)
inline int shards_for_batch(int batch_size) { return batch_size < 64 ? 1 : batch_size / 64 > 4 ? 4 : batch_size / 64; }
inline int resolved_shards(const AgentConfig& c) { return c.n_shards > 0 ? c.n_shards : shards_for_batch(c.batch_size); }

// one logged value; a bare name is logged as "train/<name>", a name with a '/' as it is
// ("explore/intrinsic_reward")
struct Metric {
  const char* name;
  double value;
};

// the agent's state, typed as a checkpoint stores it: float tensors (column-major rows x cols in
// memory), int64 counters, RNG streams (four uint64 words) and double statistics (running means
// and variances, which must round-trip bit for bit). Each callback may be empty. The references
// handed out stay valid until the agent is next used: a checkpoint collects them all, reads the
// file, checks it, and only then writes through them.
struct StateVisitor {
  std::function<void(const std::string& name, float* data, std::int64_t rows, std::int64_t cols)> tensor;
  std::function<void(const std::string& name, std::int64_t& value)> counter;
  std::function<void(const std::string& name, RngState& state)> rng;
  std::function<void(const std::string& name, double* data, std::int64_t n)> stats;
};

// what the training loop tells an agent when it acts for its envs, and what it hears back
struct ActStep {
  std::span<const std::int64_t> episode_id;  // (n) the episode each env's observation belongs to (per env slot)
  std::span<std::uint8_t> source;            // (n) out: ReplaySource code of the policy that acted in each env
};

class Agent {
 public:
  virtual ~Agent() = default;
  virtual const char* algo() const = 0;
  // actions for n observations (n x obs_dim, row-major) into out (n x act_dim); explore adds the
  // algorithm's exploration (SAC: sample the policy; TD3: Gaussian noise; OAC: the optimistic
  // shift) from rng; without explore, the deterministic target policy
  virtual void act(std::span<const float> obs, int n, bool explore, Rng& rng, std::span<float> out) = 0;
  // the training loop's exploring actions for its n envs (env i in row i): act(explore = true),
  // plus each env's episode (agents that choose a policy per episode) and, back, which policy
  // acted (recorded in the replay buffer). Default: act() and ReplaySource::kPolicy everywhere
  virtual void act_training(std::span<const float> obs, int n, Rng& rng, std::span<float> out, const ActStep& step) {
    act(obs, n, true, rng, out);
    std::fill(step.source.begin(), step.source.begin() + n, static_cast<std::uint8_t>(ReplaySource::kPolicy));
  }
  // the behaviour states of the transitions about to be stored (n x obs_dim), warm-up included:
  // observation statistics of intrinsic models
  virtual void observe(std::span<const float> obs, int n) {
    (void)obs;
    (void)n;
  }
  // one gradient update on a mini-batch; noise for the update is drawn from rng
  virtual void update(const MiniBatch& batch, Rng& rng) = 0;
  // metrics of the last update
  virtual std::span<const Metric> metrics() const = 0;
  // every piece of state that determines the future
  virtual void visit(const StateVisitor& v) = 0;
  virtual std::int64_t updates() const = 0;
};

// build an agent for a task (its dimensions and action bounds) from the configuration: the
// registry's factory for config.algo (unknown names throw, listing the known ones)
std::unique_ptr<Agent> make_agent(const AgentConfig& config, const TaskInfo& task, std::uint64_t seed);

}  // namespace curio
