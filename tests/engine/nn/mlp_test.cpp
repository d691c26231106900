// MLP: finite-difference gradients (parameters and input, with and without LayerNorm), batched
// kernel against a naive per-sample reference, initialisation, layout and export.
#include <doctest/doctest.h>

#include <cmath>
#include <vector>

#include "engine/nn/mlp.hpp"
#include "nn_test_util.hpp"

using namespace curio;
using namespace curio::nn;
using namespace curio::nn::test;

namespace {

Mlp<double> random_mlp(const MlpSpec& spec, std::uint64_t seed) {
  Mlp<double> net(spec);
  Rng rng(seed, StreamPurpose::kInit, 0);
  net.init(rng);
  // non-trivial LayerNorm gains and biases
  for (int l = 0; l < net.layout().n_layers(); ++l)
    if (net.layout().layer(l).norm) {
      net.gain(l) = random_matrix<double>(net.layout().layer(l).out, 1, seed + 10 + l, 0.5, 1.5);
      net.shift(l) = random_matrix<double>(net.layout().layer(l).out, 1, seed + 20 + l, -0.3, 0.3);
    }
  return net;
}

// naive per-sample forward and backward (plain loops, double), for the reference
struct NaiveResult {
  std::vector<double> out, grad_params, grad_input;
};
NaiveResult naive_mlp(const Mlp<double>& net, const std::vector<double>& x, const std::vector<double>& dout) {
  const MlpLayout& lay = net.layout();
  const int n_layers = lay.n_layers();
  NaiveResult r;
  r.grad_params.assign(static_cast<size_t>(lay.n_params()), 0.0);
  std::vector<std::vector<double>> in(n_layers + 1), z(n_layers), xh(n_layers);
  std::vector<double> rstd(n_layers, 0.0);
  in[0] = x;
  for (int l = 0; l < n_layers; ++l) {
    const auto& d = lay.layer(l);
    const auto w = net.weight(l);
    z[l].assign(d.out, 0.0);
    for (int o = 0; o < d.out; ++o) {
      double s = net.bias(l)(o);
      for (int i = 0; i < d.in; ++i) s += w(o, i) * in[l][i];
      z[l][o] = s;
    }
    if (l + 1 == n_layers) break;
    std::vector<double> y = z[l];
    if (d.norm) {
      double mean = 0, var = 0;
      for (double v : z[l]) mean += v / d.out;
      for (double v : z[l]) var += (v - mean) * (v - mean) / d.out;
      rstd[l] = 1.0 / std::sqrt(var + 1e-5);
      xh[l].resize(d.out);
      for (int o = 0; o < d.out; ++o) {
        xh[l][o] = (z[l][o] - mean) * rstd[l];
        y[o] = net.gain(l)(o) * xh[l][o] + net.shift(l)(o);
      }
    }
    in[l + 1].resize(d.out);
    for (int o = 0; o < d.out; ++o) in[l + 1][o] = std::max(0.0, y[o]);
  }
  r.out = z[n_layers - 1];
  std::vector<double> dz = dout;
  for (int l = n_layers - 1; l >= 0; --l) {
    const auto& d = lay.layer(l);
    const auto w = net.weight(l);
    for (int o = 0; o < d.out; ++o) {
      r.grad_params[static_cast<size_t>(d.b + o)] += dz[o];
      for (int i = 0; i < d.in; ++i) r.grad_params[static_cast<size_t>(d.w + i * d.out + o)] += dz[o] * in[l][i];
    }
    std::vector<double> dx(d.in, 0.0);
    for (int i = 0; i < d.in; ++i)
      for (int o = 0; o < d.out; ++o) dx[i] += w(o, i) * dz[o];
    if (l == 0) {
      r.grad_input = dx;
      break;
    }
    const auto& p = lay.layer(l - 1);
    for (int i = 0; i < d.in; ++i)
      if (in[l][i] <= 0) dx[i] = 0;
    if (p.norm) {
      std::vector<double> g(p.out);
      double mg = 0, mgx = 0;
      for (int o = 0; o < p.out; ++o) {
        r.grad_params[static_cast<size_t>(p.gamma + o)] += dx[o] * xh[l - 1][o];
        r.grad_params[static_cast<size_t>(p.beta + o)] += dx[o];
        g[o] = dx[o] * net.gain(l - 1)(o);
        mg += g[o] / p.out;
        mgx += g[o] * xh[l - 1][o] / p.out;
      }
      for (int o = 0; o < p.out; ++o) dx[o] = rstd[l - 1] * (g[o] - mg - xh[l - 1][o] * mgx);
    }
    dz = dx;
  }
  return r;
}

}  // namespace

TEST_CASE("mlp gradients match finite differences (double), parameters and input") {
  for (bool norm : {false, true}) {
    CAPTURE(norm);
    const MlpSpec spec{5, {7, 6}, 3, norm};
    Mlp<double> net = random_mlp(spec, 3);
    const int n_cols = 4;
    Matrix<double> x = random_matrix<double>(5, n_cols, 1);
    const Matrix<double> w = random_matrix<double>(3, n_cols, 2);  // loss = sum w * output
    MlpCache<double> cache(net.layout(), n_cols);
    const auto loss = [&] {
      mlp_forward(net, cview(x), cache);
      return (w.array() * cache.output().array()).sum();
    };
    loss();
    Vector<double> grad = Vector<double>::Zero(net.params().size());
    // twice: gradients are written, not added
    mlp_backward(net, cview(x), cache, view(w), grad.data(), true);
    mlp_backward(net, cview(x), cache, view(w), grad.data(), true);
    const Matrix<double> grad_x = cache.grad_input;
    // padding carries no gradient
    const Vector<double> analytic = grad;
    check_gradient("params", net.params().data(), net.params().size(), analytic.data(), loss);
    check_gradient("input", x.data(), x.size(), grad_x.data(), loss);
    // the backward without parameter gradients gives the same input gradient
    loss();
    mlp_backward(net, cview(x), cache, view(w), static_cast<double*>(nullptr), true);
    CHECK((cache.grad_input - grad_x).cwiseAbs().maxCoeff() == 0.0);
  }
}

TEST_CASE("batched mlp equals the naive per-sample reference (float and double)") {
  for (bool norm : {false, true}) {
    CAPTURE(norm);
    const MlpSpec spec{9, {33, 17}, 4, norm};
    const Mlp<double> net = random_mlp(spec, 5);
    const int n_cols = 37;
    const Matrix<double> x = random_matrix<double>(9, n_cols, 6);
    const Matrix<double> dout = random_matrix<double>(4, n_cols, 7);
    // reference: per sample, gradients summed over samples
    std::vector<double> ref_out(4 * n_cols), ref_gx(9 * n_cols), ref_gp(static_cast<size_t>(net.params().size()), 0.0);
    for (int j = 0; j < n_cols; ++j) {
      std::vector<double> xj(x.col(j).data(), x.col(j).data() + 9), dj(dout.col(j).data(), dout.col(j).data() + 4);
      const NaiveResult r = naive_mlp(net, xj, dj);
      for (int o = 0; o < 4; ++o) ref_out[j * 4 + o] = r.out[o];
      for (int i = 0; i < 9; ++i) ref_gx[j * 9 + i] = r.grad_input[i];
      for (size_t k = 0; k < ref_gp.size(); ++k) ref_gp[k] += r.grad_params[k];
    }
    // double
    {
      MlpCache<double> c(net.layout(), n_cols);
      Vector<double> g = Vector<double>::Zero(net.params().size());
      mlp_forward(net, view(x), c);
      mlp_backward(net, view(x), c, view(dout), g.data(), true);
      for (int k = 0; k < 4 * n_cols; ++k) CHECK(c.output().data()[k] == doctest::Approx(ref_out[k]).epsilon(1e-12));
      for (int k = 0; k < 9 * n_cols; ++k) CHECK(c.grad_input.data()[k] == doctest::Approx(ref_gx[k]).epsilon(1e-10));
      for (size_t k = 0; k < ref_gp.size(); ++k) REQUIRE(g[static_cast<Index>(k)] == doctest::Approx(ref_gp[k]).epsilon(1e-10));
    }
    // float
    {
      Mlp<float> netf(spec);
      netf.params() = net.params().cast<float>();
      const Matrix<float> xf = x.cast<float>(), df = dout.cast<float>();
      MlpCache<float> c(netf.layout(), n_cols);
      Vector<float> g = Vector<float>::Zero(netf.params().size());
      mlp_forward(netf, view(xf), c);
      mlp_backward(netf, view(xf), c, view(df), g.data(), true);
      double max_err = 0;
      for (int k = 0; k < 4 * n_cols; ++k) max_err = std::max(max_err, std::abs(c.output().data()[k] - ref_out[k]));
      for (int k = 0; k < 9 * n_cols; ++k) max_err = std::max(max_err, std::abs(c.grad_input.data()[k] - ref_gx[k]));
      for (size_t k = 0; k < ref_gp.size(); ++k)
        max_err = std::max(max_err, std::abs(g[static_cast<Index>(k)] - ref_gp[k]) / std::max(1.0, std::abs(ref_gp[k])));
      CHECK(max_err < 1e-4);
    }
  }
}

TEST_CASE("mlp works on column ranges of a row-major batch without a copy") {
  const MlpSpec spec{6, {16}, 2, false};
  Mlp<float> net(spec);
  Rng rng(1, StreamPurpose::kInit, 0);
  net.init(rng);
  // a row-major (batch x obs_dim) buffer as an env pool writes it
  const int batch = 10;
  std::vector<float> rows(static_cast<size_t>(batch) * 6);
  for (size_t k = 0; k < rows.size(); ++k) rows[k] = static_cast<float>(std::sin(0.37 * k));
  const auto all = batch_view<float>(static_cast<const float*>(rows.data()), batch, 6);
  CHECK(all(2, 3) == rows[3 * 6 + 2]);
  MlpCache<float> full(net.layout(), batch), part(net.layout(), 4);
  mlp_forward(net, all, full);
  mlp_forward(net, cols(all, 3, 4), part);
  CHECK((full.output().middleCols(3, 4) - part.output()).cwiseAbs().maxCoeff() == 0.0f);
}

TEST_CASE("mlp init is PyTorch's default, deterministic, and exports row-major (out, in)") {
  const MlpSpec spec{20, {64}, 3, true};
  Mlp<float> a(spec), b(spec);
  Rng ra(9, StreamPurpose::kInit, 4), rb(9, StreamPurpose::kInit, 4);
  a.init(ra);
  b.init(rb);
  CHECK(a.params() == b.params());
  const float bound0 = 1.0f / std::sqrt(20.0f);
  CHECK(a.weight(0).cwiseAbs().maxCoeff() <= bound0);
  CHECK(a.weight(0).cwiseAbs().maxCoeff() > 0.9f * bound0);
  CHECK(a.bias(0).cwiseAbs().maxCoeff() <= bound0);
  CHECK(a.weight(1).cwiseAbs().maxCoeff() <= 1.0f / 8.0f);
  CHECK(a.gain(0).minCoeff() == 1.0f);
  CHECK(a.shift(0).cwiseAbs().maxCoeff() == 0.0f);
  // the first draws are W0 in row-major order
  Rng r(9, StreamPurpose::kInit, 4);
  CHECK(a.weight(0)(0, 0) == static_cast<float>(r.uniform(-bound0, bound0)));
  CHECK(a.weight(0)(0, 1) == static_cast<float>(r.uniform(-bound0, bound0)));
  // visit lists every tensor once; row-major export round-trips
  std::vector<std::string> names;
  Index total = 0;
  a.visit([&](const std::string& n, TensorRef<float> t) {
    names.push_back(n);
    total += t.rows * t.cols;
  });
  CHECK(names == std::vector<std::string>{"W0", "b0", "ln_gain0", "ln_bias0", "W1", "b1"});
  CHECK(total == 20 * 64 + 64 * 3 + 64 + 64 + 64 + 3);
  const TensorRef<float> w0{a.weight(0).data(), 64, 20};
  std::vector<float> rm(64 * 20);
  copy_to_row_major(w0, rm.data());
  CHECK(rm[5 * 20 + 7] == a.weight(0)(5, 7));
  Mlp<float> c(spec);
  copy_from_row_major(rm.data(), TensorRef<float>{c.weight(0).data(), 64, 20});
  CHECK(c.weight(0) == a.weight(0));
  // copy is exact
  Mlp<float> d = a;
  CHECK(d.params() == a.params());
}

TEST_CASE("flop counts") {
  const MlpSpec spec{23, {256, 256}, 1, false};
  CHECK(mlp_forward_flops(spec, 256) == 2.0 * 256 * (23 * 256 + 256 * 256 + 256));
  CHECK(mlp_backward_flops(spec, 256, true, false) == 2.0 * 256 * (23 * 256 + 256 * 256 + 256) + 2.0 * 256 * (256 * 256 + 256));
}
