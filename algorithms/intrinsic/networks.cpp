#include "algorithms/intrinsic/networks.hpp"

namespace curio::nn {

MlpSpec intrinsic_model_spec(const IntrinsicSpec& s) {
  MlpSpec m;
  m.hidden = s.hidden;
  m.out_dim = s.target_dim();
  if (s.kind == IntrinsicKind::kForward) {
    m.in_dim = s.obs_dim + s.act_dim;
  } else {
    m.in_dim = s.obs_dim;
    m.hidden.push_back(s.hidden.empty() ? s.feature_dim : s.hidden.back());  // the predictor's extra layer
  }
  return m;
}

MlpSpec intrinsic_feature_spec(const IntrinsicSpec& s) { return MlpSpec{s.obs_dim, s.feature_hidden, s.feature_dim, false}; }

template <class S>
IntrinsicNets<S>::IntrinsicNets(const IntrinsicSpec& s, std::uint64_t seed) : model(intrinsic_model_spec(s)) {
  Rng r(seed, StreamPurpose::kInit, 20);
  model.init(r);
  if (s.has_features()) {
    features = Mlp<S>(intrinsic_feature_spec(s));
    Rng rf(seed, StreamPurpose::kInit, 21);
    features.init(rf);
  }
}

template <class S>
IntrinsicCache<S>::IntrinsicCache(const IntrinsicSpec& s, int cols)
    : input(Matrix<S>::Zero(intrinsic_model_spec(s).in_dim, cols)),
      model(MlpLayout(intrinsic_model_spec(s)), cols),
      z(Matrix<S>::Zero(1, cols)),
      g(Matrix<S>::Zero(s.target_dim(), cols)) {
  if (s.has_features()) features = MlpCache<S>(MlpLayout(intrinsic_feature_spec(s)), cols);
}

template <class S>
S intrinsic_forward(const IntrinsicSpec& s, const IntrinsicNets<S>& nets, ConstMatView<S> obs, ConstMatView<S> act,
                    ConstMatView<S> next_obs, IntrinsicCache<S>& c) {
  const Index cols = next_obs.cols();
  // the model's input: [s; a] or s'
  if (s.kind == IntrinsicKind::kForward) {
    c.input.topRows(s.obs_dim) = obs;
    c.input.bottomRows(s.act_dim) = act;
  } else {
    c.input = next_obs;
  }
  mlp_forward(nets.model, cview(c.input), c.model);
  // the target: s' or phi(s')
  const Matrix<S>& p = c.model.output();
  if (s.has_features()) mlp_forward(nets.features, next_obs, c.features);
  const S inv_d = S(1) / static_cast<S>(p.rows()), inv_b = S(1) / static_cast<S>(cols);
  double loss = 0;
  for (Index b = 0; b < cols; ++b) {
    S sum = 0;
    for (Index d = 0; d < p.rows(); ++d) {
      const S t = s.has_features() ? c.features.output()(d, b) : next_obs(d, b);
      const S e = p(d, b) - t;
      c.g(d, b) = S(2) * e * inv_d * inv_b;
      sum += e * e;
    }
    c.z(0, b) = sum * inv_d;
    loss += static_cast<double>(c.z(0, b));
  }
  return static_cast<S>(loss * static_cast<double>(inv_b));
}

template <class S>
void intrinsic_backward(const IntrinsicNets<S>& nets, IntrinsicCache<S>& c, S* grad) {
  mlp_backward(nets.model, cview(c.input), c.model, cview(c.g), grad, false);
}

double intrinsic_flops(const IntrinsicSpec& s, int cols) {
  double f = mlp_forward_flops(intrinsic_model_spec(s), cols) + mlp_backward_flops(intrinsic_model_spec(s), cols, true, false);
  if (s.has_features()) f += mlp_forward_flops(intrinsic_feature_spec(s), cols);
  return f;
}

#define CURIO_NN_INTRINSIC(S)                                                                                      \
  template struct IntrinsicNets<S>;                                                                                \
  template struct IntrinsicCache<S>;                                                                               \
  template S intrinsic_forward(const IntrinsicSpec&, const IntrinsicNets<S>&, ConstMatView<S>, ConstMatView<S>,    \
                               ConstMatView<S>, IntrinsicCache<S>&);                                              \
  template void intrinsic_backward(const IntrinsicNets<S>&, IntrinsicCache<S>&, S*);
CURIO_NN_INTRINSIC(float)
CURIO_NN_INTRINSIC(double)
#undef CURIO_NN_INTRINSIC

}  // namespace curio::nn
