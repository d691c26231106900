#pragma once
// Multi-layer perceptron on a mini-batch: Dense -> [LayerNorm] -> ReLU for each hidden layer, then
// a linear output layer. Parameters live in one flat vector (each block padded to 16 scalars), so
// Adam, Polyak averaging, copies, norms and the reduction of shard gradients are single loops;
// gradients use the same layout.
//
//   forward   z_l = W_l x_l + b_l            W_l (out_l x in_l), x_l (in_l x cols)
//             h_l = relu(z_l)  or  relu(gamma_l * (z_l - mean) / sqrt(var + 1e-5) + beta_l)
//   backward  dW_l = dz_l x_l^T,  db_l = sum_cols dz_l,  dx_l = W_l^T dz_l
#include <functional>
#include <string>
#include <vector>

#include "engine/nn/eigen.hpp"
#include "engine/rng.hpp"

namespace curio::nn {

struct MlpSpec {
  int in_dim = 0;            // input features
  std::vector<int> hidden;   // widths of the hidden (ReLU) layers, input to output
  int out_dim = 0;           // width of the linear output layer
  bool layer_norm = false;   // LayerNorm (with gain and bias) after each hidden dense, before ReLU
};

// where each layer's blocks live in the flat parameter vector
struct DenseLayout {
  int in = 0, out = 0;
  bool norm = false;
  Index w = 0, b = 0, gamma = 0, beta = 0;  // offsets of W (out x in), b (out), LN gain and bias (out)
};

class MlpLayout {
 public:
  MlpLayout() = default;
  explicit MlpLayout(const MlpSpec& spec);
  const MlpSpec& spec() const { return spec_; }
  int n_layers() const { return static_cast<int>(layers_.size()); }
  const DenseLayout& layer(int l) const { return layers_[static_cast<size_t>(l)]; }
  Index n_params() const { return n_params_; }  // including padding
  int max_width() const { return max_width_; }  // widest layer output

  template <class S>
  Eigen::Map<Matrix<S>> weight(S* base, int l) const {
    const auto& d = layer(l);
    return Eigen::Map<Matrix<S>>(base + d.w, d.out, d.in);
  }
  template <class S>
  Eigen::Map<const Matrix<S>> weight(const S* base, int l) const {
    const auto& d = layer(l);
    return Eigen::Map<const Matrix<S>>(base + d.w, d.out, d.in);
  }
  template <class S>
  VecView<S> block(S* base, Index offset, int l) const {
    return VecView<S>(base + offset, layer(l).out);
  }
  template <class S>
  ConstVecView<S> block(const S* base, Index offset, int l) const {
    return ConstVecView<S>(base + offset, layer(l).out);
  }

 private:
  MlpSpec spec_;
  std::vector<DenseLayout> layers_;
  Index n_params_ = 0;
  int max_width_ = 0;
};

// parameters of one network (a value: copying it copies the weights)
template <class S>
class Mlp {
 public:
  Mlp() = default;
  explicit Mlp(const MlpSpec& spec) : layout_(spec), params_(Vector<S>::Zero(layout_.n_params())) {}

  const MlpLayout& layout() const { return layout_; }
  const MlpSpec& spec() const { return layout_.spec(); }
  Vector<S>& params() { return params_; }
  const Vector<S>& params() const { return params_; }

  Eigen::Map<Matrix<S>> weight(int l) { return layout_.weight(params_.data(), l); }
  Eigen::Map<const Matrix<S>> weight(int l) const { return layout_.weight(params_.data(), l); }
  VecView<S> bias(int l) { return layout_.block(params_.data(), layout_.layer(l).b, l); }
  ConstVecView<S> bias(int l) const { return layout_.block(params_.data(), layout_.layer(l).b, l); }
  VecView<S> gain(int l) { return layout_.block(params_.data(), layout_.layer(l).gamma, l); }
  ConstVecView<S> gain(int l) const { return layout_.block(params_.data(), layout_.layer(l).gamma, l); }
  VecView<S> shift(int l) { return layout_.block(params_.data(), layout_.layer(l).beta, l); }
  ConstVecView<S> shift(int l) const { return layout_.block(params_.data(), layout_.layer(l).beta, l); }

  // PyTorch's default nn.Linear init: W, b ~ U(-1/sqrt(in), 1/sqrt(in)), drawn layer by layer,
  // W in row-major (out, in) order then b; LayerNorm gain 1, bias 0
  void init(Rng& rng);

  // every tensor with its name ("W0", "b0", "ln_gain0", "ln_bias0", ...): f(name, TensorRef)
  void visit(const std::function<void(const std::string&, TensorRef<S>)>& f);

 private:
  MlpLayout layout_;
  Vector<S> params_;  // (n_params)
};

// activations of one forward pass over `cols` samples, kept for the backward pass
template <class S>
struct MlpCache {
  MlpCache() = default;
  MlpCache(const MlpLayout& layout, int cols);
  int cols = 0;
  std::vector<Matrix<S>> pre;   // per layer (out_l x cols): W x + b, kept for the output layer
                                // and LayerNorm layers only (empty otherwise)
  std::vector<Matrix<S>> act;   // per hidden layer (out_l x cols): the ReLU output
  std::vector<Matrix<S>> xhat;  // per hidden layer with LayerNorm (out_l x cols): normalised z
  std::vector<Vector<S>> rstd;  // per hidden layer with LayerNorm (cols): 1 / sqrt(var + eps)
  Matrix<S> grad_a, grad_b;     // (max_width x cols) backward scratch
  Matrix<S> grad_input;         // (in_dim x cols) d loss / d input, when asked for
  const Matrix<S>& output() const { return pre.back(); }  // (out_dim x cols)
};

// forward over x (in_dim x cols); the output is cache.output()
template <class S>
void mlp_forward(const Mlp<S>& net, ConstMatView<S> x, MlpCache<S>& cache);

// backward from d loss / d output (out_dim x cols), after mlp_forward on the same x. Writes (not
// adds) the parameter gradients to grad (layout of net.params()) unless grad is null, and
// d loss / d x to cache.grad_input when want_input_grad.
template <class S>
void mlp_backward(const Mlp<S>& net, ConstMatView<S> x, MlpCache<S>& cache, ConstMatView<S> grad_output, S* grad,
                  bool want_input_grad);

// floating-point operations of the dense products (2 m k n each) of one pass over cols samples
double mlp_forward_flops(const MlpSpec& spec, int cols);
double mlp_backward_flops(const MlpSpec& spec, int cols, bool param_grads, bool input_grad);

}  // namespace curio::nn
