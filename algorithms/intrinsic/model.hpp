#pragma once
// Intrinsic rewards for the exploration algorithms (sac-bonus now, CAE next): a forward-dynamics
// or RND model (algorithms/intrinsic/networks.hpp) with its observation normaliser, reward normaliser and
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
//  3. The reward's running std is over the per-transition z of the mini-batches so far, older ones
//     down-weighted by a decay per batch (docs/method.md §2; RND divides by the std of intrinsic
//     returns). With all batches weighted alike (decay 1, Burda's and RND's cumulative filters)
//     the std stays at the scale of the first, untrained batches while z falls on familiar
//     transitions (MountainCarContinuous: 0.06 against 1e-5 within 2000 updates), so z~ fades
//     except where the model is still wrong; with 0.99 the std follows the recent batches and z~
//     stays at unit scale. sac-bonus adds z~ to the evaluated policy's own reward and wants it to
//     fade (bonus.reward_decay = 1); CAE's explorer is a policy of its own whose leash 1/beta is
//     meant against a z~ of unit scale (cae.reward_decay = 0.99). The mean is not subtracted: z~ >= 0.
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
#include "algorithms/intrinsic/networks.hpp"
#include "engine/nn/normalizer.hpp"
#include "engine/nn/optim.hpp"

namespace curio {

std::vector<ConfigKey> intrinsic_keys();

class IntrinsicModel {
 public:
  // reward_decay: the weight of the reward statistics so far at each mini-batch (1 = every batch
  // alike, the z~ of familiar transitions fades as the model learns; 0.99 = about the last 100
  // batches, z~ stays at unit scale); each algorithm declares its own key (comment 3)
  IntrinsicModel(const Settings& s, const TaskInfo& task, int batch_size, int n_shards, std::uint64_t seed,
                 double reward_decay);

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
