#pragma once
// Intrinsic-reward models at kernel level, one column per sample, inputs already normalised:
//
//   forward  (Burda et al. 2018, "Large-Scale Study of Curiosity-Driven Learning"; Pathak et al.
//            2017's forward model): predict the next state's features from the state and the action
//              p = f([s; a]),  t = s'  or  t = phi(s')  (phi a fixed random MLP: random features)
//   rnd      (Burda et al. 2018b, "Exploration by Random Network Distillation"), state only:
//              p = f(s'),  t = phi(s')  (phi a fixed random MLP; f has one more hidden layer)
//
//   z_b = (1/D) sum_d (p_db - t_db)^2          the reward of sample b (mean over the D outputs)
//   J   = (1/B) sum_b z_b,  dJ/dp = 2 (p - t) / (D B)
//
// The target t gets no gradient. The model is trained with Adam on J; algorithms/intrinsic/model.cpp
// adds the normalisers, the optimiser and the configuration.
#include <vector>

#include "engine/nn/eigen.hpp"
#include "engine/nn/mlp.hpp"
#include "engine/rng.hpp"

namespace curio::nn {

enum class IntrinsicKind { kForward, kRnd };

struct IntrinsicSpec {
  IntrinsicKind kind = IntrinsicKind::kForward;
  int obs_dim = 0;
  int act_dim = 0;
  std::vector<int> hidden{256, 256};  // hidden widths of the trained model (RND's predictor adds one)
  bool random_features = false;       // forward: predict phi(s') instead of s'
  int feature_dim = 64;               // outputs of phi (RND, random features)
  std::vector<int> feature_hidden{256};  // hidden widths of phi
  int target_dim() const { return kind == IntrinsicKind::kForward && !random_features ? obs_dim : feature_dim; }
  bool has_features() const { return kind == IntrinsicKind::kRnd || random_features; }
};

MlpSpec intrinsic_model_spec(const IntrinsicSpec& s);
MlpSpec intrinsic_feature_spec(const IntrinsicSpec& s);

template <class S>
struct IntrinsicNets {
  IntrinsicNets() = default;
  // model from (seed, kInit, 20), phi from (seed, kInit, 21), PyTorch's default init
  IntrinsicNets(const IntrinsicSpec& s, std::uint64_t seed);
  Mlp<S> model;     // trained
  Mlp<S> features;  // fixed (empty without features)
};

template <class S>
struct IntrinsicCache {
  IntrinsicCache() = default;
  IntrinsicCache(const IntrinsicSpec& s, int cols);
  Matrix<S> input;        // (in x cols) [s; a] (forward) or s' (rnd)
  MlpCache<S> model;
  MlpCache<S> features;
  Matrix<S> z;            // (1 x cols) per-sample error
  Matrix<S> g;            // (target_dim x cols) dJ / dp
};

// z and J (returned) for normalised s, a, s' (dim x cols each; s is unused by rnd); keeps what the
// backward pass needs in the cache
template <class S>
S intrinsic_forward(const IntrinsicSpec& s, const IntrinsicNets<S>& nets, ConstMatView<S> obs, ConstMatView<S> act,
                    ConstMatView<S> next_obs, IntrinsicCache<S>& c);
// the gradient of J with respect to the model's parameters into grad (written), after forward
template <class S>
void intrinsic_backward(const IntrinsicNets<S>& nets, IntrinsicCache<S>& c, S* grad);

double intrinsic_flops(const IntrinsicSpec& s, int cols);

}  // namespace curio::nn
