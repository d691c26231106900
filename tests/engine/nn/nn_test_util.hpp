#pragma once
// helpers of the engine/nn tests: random fills from Rng streams and central finite differences
#include <doctest/doctest.h>

#include <cmath>
#include <functional>

#include "engine/nn/eigen.hpp"
#include "engine/rng.hpp"

namespace curio::nn::test {

template <class S>
Matrix<S> random_matrix(Index rows, Index cols, std::uint64_t seed, double lo = -1.0, double hi = 1.0) {
  Rng rng(seed, StreamPurpose::kLearner, 77);
  Matrix<S> m(rows, cols);
  for (Index j = 0; j < cols; ++j)
    for (Index i = 0; i < rows; ++i) m(i, j) = static_cast<S>(rng.uniform(lo, hi));
  return m;
}

template <class S>
Matrix<S> normal_matrix(Index rows, Index cols, std::uint64_t seed) {
  Rng rng(seed, StreamPurpose::kLearner, 78);
  Matrix<S> m(rows, cols);
  for (Index j = 0; j < cols; ++j)
    for (Index i = 0; i < rows; ++i) m(i, j) = static_cast<S>(rng.normal());
  return m;
}

// compare analytic d f / d x[k] with central differences for every k of x (n values at x)
inline void check_gradient(const char* what, double* x, Index n, const double* analytic,
                           const std::function<double()>& f, double h = 1e-6, double tol = 1e-6) {
  int bad = 0;
  for (Index k = 0; k < n; ++k) {
    const double x0 = x[k];
    x[k] = x0 + h;
    const double fp = f();
    x[k] = x0 - h;
    const double fm = f();
    x[k] = x0;
    const double numeric = (fp - fm) / (2 * h);
    const double err = std::abs(numeric - analytic[k]);
    if (err > tol * std::max(1.0, std::abs(numeric))) {
      if (++bad <= 5) MESSAGE(what << "[" << k << "]: analytic " << analytic[k] << " numeric " << numeric);
    }
  }
  CHECK_MESSAGE(bad == 0, what << ": " << bad << " of " << n << " gradient entries differ");
}

}  // namespace curio::nn::test
