#include "engine/nn/mlp.hpp"

#include <algorithm>
#include <cmath>
#include <type_traits>

#include "engine/nn/gemm.hpp"

namespace curio::nn {
namespace {

constexpr Index kPad = 16;  // scalars: each parameter block starts on a 64-byte boundary (float)
constexpr double kLayerNormEps = 1e-5;

Index padded(Index n) { return (n + kPad - 1) / kPad * kPad; }

// out = op(a) * op(b), op transposing when ta / tb (not both); column-major matrices or maps. Float
// runs the AVX-512 kernel of gemm.hpp (1.3-1.5x Eigen's GEMM at the 256-wide products, and it
// writes C directly instead of zeroing it first); double (the gradient checks) stays on Eigen.
template <class Out, class A, class B>
void matmul(Out&& out, const A& a, bool ta, const B& b, bool tb) {
  using S = typename std::decay_t<Out>::Scalar;
  if constexpr (std::is_same_v<S, float>) {
    sgemm(ta, tb, out.rows(), out.cols(), ta ? a.rows() : a.cols(), 1.0f, a.data(), a.outerStride(), b.data(),
          b.outerStride(), 0.0f, out.data(), out.outerStride());
  } else if (ta) {
    out.noalias() = a.transpose() * b;
  } else if (tb) {
    out.noalias() = a * b.transpose();
  } else {
    out.noalias() = a * b;
  }
}

}  // namespace

MlpLayout::MlpLayout(const MlpSpec& spec) : spec_(spec) {
  std::vector<int> widths;
  widths.push_back(spec.in_dim);
  for (int h : spec.hidden) widths.push_back(h);
  widths.push_back(spec.out_dim);
  Index offset = 0;
  for (size_t l = 0; l + 1 < widths.size(); ++l) {
    DenseLayout d;
    d.in = widths[l];
    d.out = widths[l + 1];
    d.norm = spec.layer_norm && l + 2 < widths.size();
    d.w = offset;
    offset += padded(static_cast<Index>(d.out) * d.in);
    d.b = offset;
    offset += padded(d.out);
    if (d.norm) {
      d.gamma = offset;
      offset += padded(d.out);
      d.beta = offset;
      offset += padded(d.out);
    }
    max_width_ = std::max(max_width_, d.out);
    layers_.push_back(d);
  }
  n_params_ = offset;
}

template <class S>
void Mlp<S>::init(Rng& rng) {
  params_.setZero();
  for (int l = 0; l < layout_.n_layers(); ++l) {
    const DenseLayout& d = layout_.layer(l);
    const double bound = 1.0 / std::sqrt(static_cast<double>(d.in));
    auto w = weight(l);
    for (int r = 0; r < d.out; ++r)
      for (int c = 0; c < d.in; ++c) w(r, c) = static_cast<S>(rng.uniform(-bound, bound));
    auto b = bias(l);
    for (int r = 0; r < d.out; ++r) b(r) = static_cast<S>(rng.uniform(-bound, bound));
    if (d.norm) {
      gain(l).setOnes();
      shift(l).setZero();
    }
  }
}

template <class S>
void Mlp<S>::visit(const std::function<void(const std::string&, TensorRef<S>)>& f) {
  for (int l = 0; l < layout_.n_layers(); ++l) {
    const DenseLayout& d = layout_.layer(l);
    const std::string i = std::to_string(l);
    f("W" + i, {params_.data() + d.w, d.out, d.in});
    f("b" + i, {params_.data() + d.b, d.out, 1});
    if (d.norm) {
      f("ln_gain" + i, {params_.data() + d.gamma, d.out, 1});
      f("ln_bias" + i, {params_.data() + d.beta, d.out, 1});
    }
  }
}

template <class S>
MlpCache<S>::MlpCache(const MlpLayout& layout, int n_cols) : cols(n_cols) {
  const int n_layers = layout.n_layers();
  for (int l = 0; l < n_layers; ++l) {
    const DenseLayout& d = layout.layer(l);
    const bool keep_pre = l + 1 == n_layers || d.norm;
    pre.emplace_back(keep_pre ? Matrix<S>::Zero(d.out, n_cols) : Matrix<S>());
    if (l + 1 < n_layers) {
      act.emplace_back(Matrix<S>::Zero(d.out, n_cols));
      xhat.emplace_back(d.norm ? Matrix<S>::Zero(d.out, n_cols) : Matrix<S>());
      rstd.emplace_back(d.norm ? Vector<S>::Zero(n_cols) : Vector<S>());
    }
  }
  grad_a = Matrix<S>::Zero(layout.max_width(), n_cols);
  grad_b = Matrix<S>::Zero(layout.max_width(), n_cols);
  grad_input = Matrix<S>::Zero(layout.spec().in_dim, n_cols);
}

template <class S>
void mlp_forward(const Mlp<S>& net, ConstMatView<S> x, MlpCache<S>& c) {
  const MlpLayout& lay = net.layout();
  const int n_layers = lay.n_layers();
  for (int l = 0; l < n_layers; ++l) {
    const DenseLayout& d = lay.layer(l);
    ConstMatView<S> in = l == 0 ? x : cview(c.act[static_cast<size_t>(l - 1)]);
    Matrix<S>& z = c.pre[static_cast<size_t>(l)];
    if (l + 1 < n_layers && !d.norm) {
      // dense + relu without keeping z: h = W x, then h = max(h + b, 0) in one pass
      Matrix<S>& h = c.act[static_cast<size_t>(l)];
      matmul(h, net.weight(l), false, in, false);
      h = (h.colwise() + net.bias(l)).cwiseMax(S(0));
      continue;
    }
    // dense: z = W x + b
    matmul(z, net.weight(l), false, in, false);
    z.colwise() += net.bias(l);
    if (l + 1 == n_layers) break;
    Matrix<S>& h = c.act[static_cast<size_t>(l)];
    // layernorm over features, per sample, then relu
    Matrix<S>& xh = c.xhat[static_cast<size_t>(l)];
    Vector<S>& rs = c.rstd[static_cast<size_t>(l)];
    const auto gamma = net.gain(l);
    const auto beta = net.shift(l);
    for (Index j = 0; j < z.cols(); ++j) {
      const S mean = z.col(j).mean();
      xh.col(j) = z.col(j).array() - mean;
      const S var = xh.col(j).squaredNorm() / static_cast<S>(d.out);
      rs(j) = S(1) / std::sqrt(var + static_cast<S>(kLayerNormEps));
      xh.col(j) *= rs(j);
      h.col(j) = (gamma.array() * xh.col(j).array() + beta.array()).cwiseMax(S(0));
    }
  }
}

template <class S>
void mlp_backward(const Mlp<S>& net, ConstMatView<S> x, MlpCache<S>& c, ConstMatView<S> grad_output, S* grad,
                  bool want_input_grad) {
  const MlpLayout& lay = net.layout();
  const int n_layers = lay.n_layers();
  const Index n_cols = x.cols();
  // dz of the current layer: the output gradient, then alternately the two scratch buffers
  const S* dz_data = grad_output.data();
  Index dz_stride = grad_output.outerStride();
  for (int l = n_layers - 1; l >= 0; --l) {
    const DenseLayout& d = lay.layer(l);
    ConstMatView<S> in = l == 0 ? x : cview(c.act[static_cast<size_t>(l - 1)]);
    const ConstMatView<S> dz(dz_data, d.out, n_cols, Eigen::OuterStride<>(dz_stride));
    // parameter gradients: dW = dz x^T, db = sum over samples of dz
    if (grad) {
      matmul(lay.weight(grad, l), dz, false, in, true);
      lay.block(grad, d.b, l) = dz.rowwise().sum();
    }
    if (l == 0) {
      if (want_input_grad) matmul(c.grad_input, net.weight(0), true, dz, false);
      break;
    }
    // input gradient dx = W^T dz, into the scratch buffer dz does not occupy
    Matrix<S>& buf = (l % 2 == 1) ? c.grad_a : c.grad_b;
    MatView<S> dx(buf.data(), d.in, n_cols, Eigen::OuterStride<>(buf.rows()));
    matmul(dx, net.weight(l), true, dz, false);
    // through the relu (and layernorm) of layer l - 1: dx becomes dz of layer l - 1
    const DenseLayout& p = lay.layer(l - 1);
    const Matrix<S>& h = c.act[static_cast<size_t>(l - 1)];
    if (!p.norm) {
      dx.array() = (h.array() > S(0)).select(dx.array(), S(0));
    } else {
      const Matrix<S>& xh = c.xhat[static_cast<size_t>(l - 1)];
      const Vector<S>& rs = c.rstd[static_cast<size_t>(l - 1)];
      const auto gamma = net.gain(l - 1);
      dx.array() = (h.array() > S(0)).select(dx.array(), S(0));  // dy, gradient at the layernorm output
      if (grad) {
        lay.block(grad, p.gamma, l - 1) = (dx.array() * xh.array()).rowwise().sum();
        lay.block(grad, p.beta, l - 1) = dx.rowwise().sum();
      }
      // dz = rstd (g - mean(g) - xhat mean(g xhat)), g = gamma dy, per sample
      const S inv_n = S(1) / static_cast<S>(p.out);
      for (Index j = 0; j < n_cols; ++j) {
        auto col = dx.col(j);
        col.array() *= gamma.array();
        const S mean_g = col.sum() * inv_n;
        const S mean_gx = col.dot(xh.col(j)) * inv_n;
        col = rs(j) * (col.array() - mean_g - xh.col(j).array() * mean_gx).matrix();
      }
    }
    dz_data = buf.data();
    dz_stride = buf.rows();
  }
}

double mlp_forward_flops(const MlpSpec& spec, int cols) {
  const MlpLayout lay(spec);
  double f = 0;
  for (int l = 0; l < lay.n_layers(); ++l) f += 2.0 * lay.layer(l).in * lay.layer(l).out * cols;
  return f;
}

double mlp_backward_flops(const MlpSpec& spec, int cols, bool param_grads, bool input_grad) {
  const MlpLayout lay(spec);
  double f = 0;
  for (int l = 0; l < lay.n_layers(); ++l) {
    const double one = 2.0 * lay.layer(l).in * lay.layer(l).out * cols;
    if (param_grads) f += one;
    if (l > 0 || input_grad) f += one;
  }
  return f;
}

template class Mlp<float>;
template class Mlp<double>;
template struct MlpCache<float>;
template struct MlpCache<double>;
template void mlp_forward(const Mlp<float>&, ConstMatView<float>, MlpCache<float>&);
template void mlp_forward(const Mlp<double>&, ConstMatView<double>, MlpCache<double>&);
template void mlp_backward(const Mlp<float>&, ConstMatView<float>, MlpCache<float>&, ConstMatView<float>, float*, bool);
template void mlp_backward(const Mlp<double>&, ConstMatView<double>, MlpCache<double>&, ConstMatView<double>, double*,
                           bool);

}  // namespace curio::nn
