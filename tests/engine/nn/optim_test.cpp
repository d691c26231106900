// Adam against a hand-computed sequence, Polyak and copy exactness, global norm.
#include <doctest/doctest.h>

#include <cmath>
#include <cstring>

#include "engine/nn/optim.hpp"

using namespace curio::nn;

TEST_CASE("Adam matches a hand-computed sequence (torch semantics)") {
  const AdamConfig cfg{1e-2, 0.9, 0.999, 1e-8};
  Vector<double> p(3), g(3);
  p << 0.5, -1.0, 2.0;
  AdamState<double> st(3);
  // first step: m_hat = g, v_hat = g^2, so p -= lr g / (|g| + eps)
  g << 0.1, -0.2, 0.0;
  adam_step(cfg, st, p, g);
  CHECK(st.step == 1);
  CHECK(p(0) == doctest::Approx(0.5 - 1e-2 * 0.1 / (0.1 + 1e-8)).epsilon(1e-14));
  CHECK(p(1) == doctest::Approx(-1.0 + 1e-2 * 0.2 / (0.2 + 1e-8)).epsilon(1e-14));
  CHECK(p(2) == 2.0);
  CHECK(st.m(0) == doctest::Approx(0.01));
  CHECK(st.v(1) == doctest::Approx(0.001 * 0.04));
  // second step by hand: g = (0.3, 0.1, -0.5)
  g << 0.3, 0.1, -0.5;
  adam_step(cfg, st, p, g);
  const double m0 = 0.9 * 0.01 + 0.1 * 0.3, v0 = 0.999 * (0.001 * 0.01) + 0.001 * 0.09;
  const double m2 = 0.1 * -0.5, v2 = 0.001 * 0.25;
  const double bc1 = 1 - 0.81, bc2 = 1 - 0.999 * 0.999;
  const double p0 = 0.5 - 1e-2 * 0.1 / (0.1 + 1e-8) - (1e-2 / bc1) * m0 / (std::sqrt(v0) / std::sqrt(bc2) + 1e-8);
  const double p2 = 2.0 - (1e-2 / bc1) * m2 / (std::sqrt(v2) / std::sqrt(bc2) + 1e-8);
  CHECK(p(0) == doctest::Approx(p0).epsilon(1e-14));
  CHECK(p(2) == doctest::Approx(p2).epsilon(1e-14));
  CHECK(st.step == 2);
  // a constant gradient moves each step by ~lr (bias correction keeps the first steps full size)
  Vector<double> q = Vector<double>::Zero(1), gc = Vector<double>::Constant(1, 3.0);
  AdamState<double> sc(1);
  for (int t = 0; t < 5; ++t) adam_step(cfg, sc, q, gc);
  CHECK(q(0) == doctest::Approx(-5e-2).epsilon(1e-6));
}

TEST_CASE("Adam update is independent of how the range is cut") {
  const int n = 1000;
  Vector<float> p1 = Vector<float>::LinSpaced(n, -1, 1), p2 = p1, g = Vector<float>::LinSpaced(n, 2, -3);
  AdamState<float> s1(n), s2(n);
  const AdamConfig cfg;
  for (int t = 0; t < 3; ++t) {
    const auto k1 = adam_begin(cfg, s1);
    adam_update(k1, p1.data(), g.data(), s1.m.data(), s1.v.data(), 0, n);
    const auto k2 = adam_begin(cfg, s2);
    adam_update(k2, p2.data(), g.data(), s2.m.data(), s2.v.data(), 0, 333);
    adam_update(k2, p2.data(), g.data(), s2.m.data(), s2.v.data(), 333, n);
  }
  CHECK(std::memcmp(p1.data(), p2.data(), sizeof(float) * n) == 0);
  CHECK(std::memcmp(s1.v.data(), s2.v.data(), sizeof(float) * n) == 0);
}

TEST_CASE("Polyak averaging and copy are exact") {
  const int n = 257;
  Vector<float> src = Vector<float>::LinSpaced(n, -2, 3), dst = Vector<float>::LinSpaced(n, 5, -1);
  Vector<float> ref = dst;
  // tau = 1 copies, tau = 0 keeps, bit for bit
  Vector<float> a = dst;
  polyak_update(src.data(), a.data(), 1.0f, 0, n);
  CHECK(std::memcmp(a.data(), src.data(), sizeof(float) * n) == 0);
  a = dst;
  polyak_update(src.data(), a.data(), 0.0f, 0, n);
  CHECK(std::memcmp(a.data(), dst.data(), sizeof(float) * n) == 0);
  // general tau: the formula, to the last bit of float rounding of the double value
  polyak_update(src.data(), dst.data(), 0.005f, 0, n);
  for (int i = 0; i < n; ++i) {
    const double exact = 0.005 * static_cast<double>(src(i)) + (1 - 0.005) * static_cast<double>(ref(i));
    CHECK(std::abs(dst(i) - exact) <= 2 * std::numeric_limits<float>::epsilon() * std::max(1.0, std::abs(exact)));
  }
  // global norm
  Vector<float> v(2);
  v << 3, 4;
  CHECK(global_norm(v.data(), 2) == 5.0);
}
