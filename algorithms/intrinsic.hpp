#pragma once
// Intrinsic rewards for the exploration algorithms (sac-bonus now, CAE next): a forward-dynamics
// or RND model (engine/nn/intrinsic.hpp) with its observation normaliser, reward normaliser and
// Adam optimiser, configured by the intrinsic.* keys.
//
//   s~ = clip((s - mean) / sqrt(var + 1e-8), -c, c)    running statistics of the behaviour states
//   z  = (1/D) ||p - t||^2 per transition               recomputed on every sampled mini-batch
//   z~ = min(z / (std(z) + 1e-8), clip)                 running std of the per-transition z
//
// Implementation details:
//  1. The observation statistics come from every behaviour state added to the replay buffer,
//     the warm-up's random actions included (Burda et al. estimate theirs from random-agent steps).
//  2. Rewards are recomputed from the current model on each mini-batch at update time, never
//     stored (a stale early novelty would be replayed for ever; docs/method.md §2).
//  3. The reward's running std is over the per-transition z of recent mini-batches, older ones
//     down-weighted by intrinsic.reward_decay per batch (docs/method.md §2; RND divides by the std of
//     intrinsic returns). Measured on MountainCarContinuous: with all batches weighted alike the
//     std stays at the scale of the first, untrained batches (0.06) while z falls to 1e-5 within
//     2000 updates, and the bonus vanishes (mean z~ 1.4e-4); with 0.999, 0.035 and 2.5e-4 still.
//     The default 0.99 weighs about the last 100 batches. The mean is not subtracted: z~ >= 0.
//  4. One Adam step per agent update (one per env step at the default update-to-data ratio), on
//     the same mini-batch and the forward pass that produced its rewards.
//  5. Everything, the normalisers' double statistics included, is in the agent's state: a
//     checkpoint round trip is bit-exact. No allocation after construction.
//  6. The mini-batch is cut into the agent's fixed shards; each shard's forward and backward pass
//     is one unit on the kernels' threads, shard gradients are summed in shard order before
//     Adam: bit-identical for any thread count.
#include <array>
#include <span>
#include <vector>

#include "algorithms/agent.hpp"
#include "engine/nn/intrinsic.hpp"
#include "engine/nn/normalizer.hpp"
#include "engine/nn/optim.hpp"

namespace curio {

std::vector<ConfigKey> intrinsic_keys();

class IntrinsicModel {
 public:
  IntrinsicModel(const Settings& s, const TaskInfo& task, int batch_size, int n_shards, std::uint64_t seed);

  // behaviour states (n x obs_dim, row-major) into the observation statistics
  void observe(std::span<const float> obs, int n);
  // z~ of each transition of the mini-batch into out (batch_size); keeps the pass for train()
  void rewards(const MiniBatch& b, float* out);
  // one Adam step on the last rewards() batch's prediction loss
  void train();
  void visit(const StateVisitor& v);
  double flops() const { return nn::intrinsic_flops(spec_, batch_size_); }

  // of the last rewards() / train(): the loss, the mean raw and normalised reward, the reward std
  double loss() const { return loss_; }
  double raw_mean() const { return raw_mean_; }
  double scaled_mean() const { return scaled_mean_; }
  double reward_std() const { return std::sqrt(reward_rms_.var(0)); }

 private:
  void normalise(const float* rows, int dim, nn::Matrix<float>& out) const;

  nn::IntrinsicSpec spec_;
  int batch_size_;
  bool obs_norm_;
  double obs_clip_;
  bool reward_norm_;
  double reward_clip_;
  double reward_decay_;
  nn::AdamConfig adam_cfg_;
  nn::IntrinsicNets<float> nets_;
  nn::AdamState<float> adam_;
  nn::RunningMeanStd obs_rms_, reward_rms_;
  struct Shard {
    int col0 = 0, cols = 0;
    nn::IntrinsicCache<float> cache;
    nn::Vector<float> grad;  // (n_params)
    double loss = 0;
  };
  std::vector<Shard> shards_;
  nn::Matrix<float> obs_, act_, next_obs_;  // (dim x batch_size) normalised inputs
  nn::Matrix<float> z_;                     // (1 x batch_size) per-transition error
  nn::Vector<float> grad_;                  // (n_params) summed over shards
  std::vector<float> shift_, scale_;  // (obs_dim) of the current statistics
  double loss_ = 0, raw_mean_ = 0, scaled_mean_ = 0;
};

}  // namespace curio
