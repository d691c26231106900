#pragma once
// Losses of SAC, TD3 and the CAE explorer, on one shard of a mini-batch of batch_size samples.
// Each takes its inputs as (1 x cols) rows, returns the shard's part of the loss (already divided
// by the whole batch size, so the parts of all shards add up to the loss) and writes or adds its
// gradients. Gradients with respect to a Q value are *written*; those into a policy head's
// accumulators are *added* (several terms meet there).
#include "engine/nn/eigen.hpp"
#include "engine/nn/heads.hpp"

namespace curio::nn {

// twin-critic TD loss, one critic (CleanRL's F.mse_loss, no 1/2):
//   J(psi_i) = (1/B) sum_b (q_i(b) - y(b))^2,   dJ/dq_i = 2 (q_i - y) / B   -> g_q
template <class S>
S mse_td_loss(ConstMatView<S> q, ConstMatView<S> y, S inv_batch, MatView<S> g_q);

// SAC soft target (no gradient): y = r + gamma (1 - d) (min(q1', q2') - alpha log pi(a'|s'))
template <class S>
void sac_target(ConstMatView<S> reward, ConstMatView<S> done, ConstMatView<S> q1_next, ConstMatView<S> q2_next,
                ConstMatView<S> log_prob_next, S gamma, S alpha, MatView<S> y);

// TD3 target (no gradient): y = r + gamma (1 - d) min(q1', q2')
template <class S>
void td3_target(ConstMatView<S> reward, ConstMatView<S> done, ConstMatView<S> q1_next, ConstMatView<S> q2_next,
                S gamma, MatView<S> y);

// CAE explorer critic target (docs/method.md §7, "Losses"; no gradient):
//   y = z + gamma (1 - d) [ min(q1', q2') - alpha log pi_phi(a'|s') - (1/beta) kl' ]
// with kl' either the sample log-ratio log N_phi(u') - log N_theta(u') or the closed-form KL
template <class S>
void explorer_target(ConstMatView<S> intrinsic, ConstMatView<S> done, ConstMatView<S> q1_next,
                     ConstMatView<S> q2_next, ConstMatView<S> log_prob_next, ConstMatView<S> kl_next, S gamma, S alpha,
                     S inv_beta, MatView<S> y);

// SAC actor loss through the critics' minimum, a = the head's reparameterised sample:
//   J(theta) = (1/B) sum_b [ alpha log pi(a|s) - min(q1(s,a), q2(s,a)) ]
//   dJ/d log pi = alpha / B (added to head.g_log_prob); dJ/dq_i = -1/B where q_i is the minimum
//   (q1 on ties), 0 otherwise -> g_q1, g_q2
template <class S>
S sac_actor_loss(ConstMatView<S> q1, ConstMatView<S> q2, TanhGaussianCache<S>& head, S alpha, S inv_batch,
                 MatView<S> g_q1, MatView<S> g_q2);

// temperature loss (CleanRL's form): J(log alpha) = (1/B) sum_b -exp(log alpha) (log pi(a|s) + H),
// H the target entropy (-act_dim by default); dJ/d log alpha = J. Returns J's shard part.
template <class S>
S temperature_loss(ConstMatView<S> log_prob, S log_alpha, S target_entropy, S inv_batch);

// TD3 actor loss: J(theta) = -(1/B) sum_b q1(s, mu(s)),  dJ/dq1 = -1/B -> g_q1
template <class S>
S td3_actor_loss(ConstMatView<S> q1, S inv_batch, MatView<S> g_q1);

// CAE explorer actor loss (docs/method.md §7, "Losses"), a = u squashed, u from pi_phi:
//   J(phi) = (1/B) sum_b [ alpha log pi_phi(a|s) - min(q1, q2)(s,a) + (1/beta) kl(s) ]
//   kl = log N_phi(u) - log N_theta(u) (analytic_kl false) or KL(N_phi || N_theta) (true);
//   theta's head is constant. Adds to phi's head accumulators, writes g_q1, g_q2; kl_out (1 x cols)
//   receives the per-sample kl.
template <class S>
S explorer_actor_loss(ConstMatView<S> q1, ConstMatView<S> q2, TanhGaussianCache<S>& phi, TanhGaussianCache<S>& theta,
                      S alpha, S inv_beta, bool analytic_kl, S inv_batch, MatView<S> g_q1, MatView<S> g_q2,
                      MatView<S> kl_out);

// entropy bonus on its own (coefficient c): J = (c/B) sum_b log pi(a|s); adds c/B to g_log_prob
template <class S>
S entropy_loss(TanhGaussianCache<S>& head, S coef, S inv_batch);

}  // namespace curio::nn
