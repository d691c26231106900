// SAC with an intrinsic-reward bonus: the trivial curiosity baseline (docs/method.md §3; e.g. Burda et
// al. 2018 mix intrinsic and extrinsic rewards the same way). Training is exactly SAC on
//
//   r' = r + lambda z~(s, a, s')
//
// with z~ the normalised intrinsic reward of algorithms/intrinsic/model.hpp, recomputed from the current
// model on every mini-batch. Acting and evaluation are SAC's; the target policy itself sees the
// bonus (unlike CAE, whose target policy learns from r alone).
//
// Implementation details:
//  1. Per update: z~ on the mini-batch (one forward pass of the model), r' into a preallocated
//     row, the SAC update on r', then one Adam step of the model from the same forward pass.
//  2. Keys: sac.* (SAC's), intrinsic.* (the model), bonus.coef (lambda, default 1).
//  3. Metrics under explore/: the raw and normalised reward means, the reward std, the model loss.
#include <memory>

#include "algorithms/intrinsic/model.hpp"
#include "algorithms/registry.hpp"
#include "algorithms/sac/agent.hpp"

namespace curio {
namespace {

std::vector<ConfigKey> sac_bonus_keys() {
  std::vector<ConfigKey> keys = sac_keys();
  for (ConfigKey& k : intrinsic_keys()) keys.push_back(std::move(k));
  keys.push_back(config_real("bonus.coef", 1.0, 0.0, 1e6, "sac-bonus: weight lambda of the normalised intrinsic reward in r + lambda z~"));
  keys.push_back(config_real("bonus.reward_decay", 1.0, 0.0, 1.0,
                             "sac-bonus: weight of z's statistics so far at each mini-batch: 1 = every batch alike, so the bonus "
                             "fades on familiar transitions (Burda et al.); 0.99 = about the last 100 batches (unit scale for ever)"));
  return keys;
}

class SacBonusAgent final : public SacAgent {
 public:
  SacBonusAgent(const AgentConfig& c, const TaskInfo& task, std::uint64_t seed)
      : SacAgent("sac-bonus", c, task, seed),
        coef_(c.settings.get_real("bonus.coef")),
        model_(c.settings, task, c.batch_size, resolved_shards(c), seed, c.settings.get_real("bonus.reward_decay")),
        z_(static_cast<size_t>(c.batch_size)),
        reward_(static_cast<size_t>(c.batch_size)) {
    first_ = metrics_.size();
    for (const char* name : {"explore/intrinsic_reward", "explore/intrinsic_reward_scaled", "explore/intrinsic_std",
                             "explore/intrinsic_loss"})
      metrics_.push_back({name, 0});
  }

  void observe(std::span<const float> obs, int n) override { model_.observe(obs, n); }

  void update(const MiniBatch& b, Rng& rng) override {
    // r' = r + lambda z~ from the current model, then SAC on r', then the model's own step
    model_.rewards(b, z_.data());
    for (int j = 0; j < b.batch_size; ++j) reward_[j] = b.reward[j] + static_cast<float>(coef_) * z_[j];
    sac_step(b, reward_.data(), rng);
    model_.train();
    const double v[] = {model_.raw_mean(), model_.scaled_mean(), model_.reward_std(), model_.loss()};
    for (size_t i = 0; i < 4; ++i) metrics_[first_ + i].value = v[i];
  }

  void visit(const StateVisitor& v) override {
    SacAgent::visit(v);
    model_.visit(v);
  }

 private:
  double coef_;
  IntrinsicModel model_;
  std::vector<float> z_, reward_;  // (batch_size)
  size_t first_ = 0;
};

}  // namespace

const AlgorithmEntry& sac_bonus_algorithm() {
  static const AlgorithmEntry entry{
      "sac-bonus", "SAC on r + lambda z~, z~ a normalised intrinsic reward (forward model or RND)", sac_bonus_keys(),
      [](const AgentConfig& c, const TaskInfo& t, std::uint64_t seed) -> std::unique_ptr<Agent> {
        return std::make_unique<SacBonusAgent>(c, t, seed);
      },
      [](const AgentConfig& c, const TaskInfo& t) {
        return sac_flops(c, t) + IntrinsicModel(c.settings, t, c.batch_size, 1, 0, 1.0).flops();
      }};
  return entry;
}

}  // namespace curio
