#pragma once
// What an agent that learns beside another algorithm's target policy (CAE, algorithms/cae/) may
// ask of that algorithm: the target's exploring distribution at given states, one exploring
// action from it, and the base update, reporting the distribution the update started from.
// SAC and TD3 offer it; CAE holds its base through this interface and nothing else.
#include <span>

#include "algorithms/agent.hpp"
#include "algorithms/sac/update.hpp"
#include "engine/nn/heads.hpp"
#include "engine/nn/mlp.hpp"

namespace curio {

class TargetAgent : public Agent {
 public:
  // the form of the target's exploring distribution, per action dimension i:
  //   kSquashed  a_i = tanh(u_i) scale_i + bias_i, u_i ~ N(mean_i, std_i^2) (SAC; mean, log_std,
  //              std are pre-tanh and depend on the state)
  //   kAction    a_i = clip(mean_i + N(0, std_i^2)) in action space (TD3: mean = mu(s), std fixed)
  enum class Exploring { kSquashed, kAction };
  virtual Exploring exploring() const = 0;
  // kAction: the fixed std per action dimension (act_dim); empty for kSquashed
  virtual std::span<const float> fixed_exploring_std() const { return {}; }
  // kSquashed: the target's actor (obs_dim -> 2 act_dim), which a learner of the same shape may
  // start as a copy of; null otherwise
  virtual const nn::Mlp<float>* squashed_actor() const { return nullptr; }

  // the target's exploring distribution on n observations (n x obs_dim, row-major), kept for
  // sample_exploring() until the agent is next used
  virtual void prepare_exploring(std::span<const float> obs, int n) = 0;
  // one exploring action for column j of the last prepare_exploring() into column j of action
  // (act_dim x n), drawn from rng exactly as act(explore = true) draws it
  virtual void sample_exploring(int j, Rng& rng, nn::MatView<float> action) const = 0;

  // one update, as update(), that also reports the target's exploring distribution (act_dim x
  // batch_size each: mean, log_std, std) at the mini-batch's s (at[0]) and s' (at[1]) as it was
  // when the update began; no gradient flows through them
  virtual void update_reporting(const MiniBatch& b, Rng& rng, nn::TanhGaussianCache<float> (&at)[2]) = 0;
  // the scratch of one update (activations, shard gradients), which a learner of the same shapes
  // updating right after this one may run its own SAC kernel in; null when there is none to share
  virtual nn::SacWorkspace<float>* shared_workspace() { return nullptr; }
};

}  // namespace curio
