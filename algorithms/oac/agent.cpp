// Optimistic Actor-Critic (Ciosek, Vuong, Loftin, Hofmann 2019: "Better Exploration with
// Optimistic Actor-Critic", NeurIPS; the authors' code, microsoft/oac-explore).
//
//   training  exactly SAC: Q_LB = mean - beta_LB |Q1 - Q2| / 2 with beta_LB = 1 is min(Q1, Q2)
//   explore   a = tanh(u) scale + bias,  u ~ N(mu_E, Sigma_T),
//             mu_E = mu_T + sqrt(2 delta) Sigma_T g / ||g||_Sigma_T,  g = d Q_UB / d u at u = mu_T,
//             Q_UB = (Q1 + Q2) / 2 + beta_UB |Q1 - Q2| / 2          (algorithms/oac/explore.hpp)
//   evaluate  tanh(mu_T) scale + bias, as SAC
//
// Implementation details:
//  1. The shift is computed in closed form at every env step, batched over all envs of the pool:
//     one actor forward, both critics' forward and input-gradient backward passes on n columns.
//  2. Defaults from the authors' code for all domains: beta_UB = 4.66, delta = 23.53 (keys
//     oac.beta_ub, oac.delta). The SAC base keeps curio's SAC defaults (sac.*), so that OAC and
//     SAC differ in exploration only; the authors' SAC used 10k random steps (train.learning_starts).
//  3. The noise is one N(0, I) draw per action dimension per env, as SAC's sample.
#include <memory>

#include "algorithms/registry.hpp"
#include "algorithms/sac/agent.hpp"
#include "algorithms/oac/explore.hpp"

namespace curio {
namespace {

std::vector<ConfigKey> oac_keys() {
  std::vector<ConfigKey> keys = sac_keys();
  keys.push_back(config_real("oac.beta_ub", 4.66, 0.0, 1e6, "OAC: weight beta_UB of the critics' disagreement in the upper bound Q_UB"));
  keys.push_back(config_real("oac.delta", 23.53, 0.0, 1e6, "OAC: KL budget delta of the optimistic shift, KL(N_E || N_T) = delta"));
  return keys;
}

class OacAgent final : public SacAgent {
 public:
  OacAgent(const AgentConfig& c, const TaskInfo& task, std::uint64_t seed)
      : SacAgent("oac", c, task, seed), beta_ub_(c.settings.get_real("oac.beta_ub")), delta_(c.settings.get_real("oac.delta")) {}

  void act(std::span<const float> obs, int n, bool explore, Rng& rng, std::span<float> out) override {
    if (!explore) return SacAgent::act(obs, n, false, rng, out);
    ActCache& a = act_forward(obs, n);
    nn::OacCache<float>& c = oac_caches_.get(
        n, [&](int cols) { return nn::OacCache<float>(p_.obs_dim, p_.act_dim, state_.qf1.layout(), cols); });
    const nn::ConstMatView<float> raw(a.mlp.output().data(), 2 * p_.act_dim, n, Eigen::OuterStride<>(2 * p_.act_dim));
    nn::oac_explore_mean(squash_, raw, col_view(obs.data(), p_.obs_dim, n), state_.qf1, state_.qf2, beta_ub_, delta_, c);
    // a = tanh(mu_E + std_T eps) scale + bias
    nn::MatView<float> action = col_view(out.data(), p_.act_dim, n);
    for (int j = 0; j < n; ++j) sample_tanh_column(squash_, c.mean_e, c.head.std, j, rng, action);
  }

 private:
  double beta_ub_, delta_;
  ActCaches<nn::OacCache<float>> oac_caches_;
};

}  // namespace

const AlgorithmEntry& oac_algorithm() {
  static const AlgorithmEntry entry{
      "oac", "Optimistic Actor-Critic: SAC training, exploration shifted along the critics' upper bound (KL = delta)",
      oac_keys(),
      [](const AgentConfig& c, const TaskInfo& t, std::uint64_t seed) -> std::unique_ptr<Agent> {
        return std::make_unique<OacAgent>(c, t, seed);
      },
      sac_flops};
  return entry;
}

}  // namespace curio
