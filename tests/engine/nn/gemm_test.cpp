// sgemm (engine/nn/gemm.hpp) against a double-precision reference, for each vector unit it is built
// for (tests/CMakeLists.txt: native, AVX2, portable): every transposition case,
// beta 0 and 1 (and a general alpha/beta), edge sizes around the tiles (32 x 8, 16 x 6, 8 x 4),
// the MLP shapes.
#include <doctest/doctest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "engine/nn/gemm.hpp"
#include "engine/rng.hpp"

using namespace curio;
using namespace curio::nn;

namespace {

std::vector<float> random_floats(Index n, std::uint64_t seed) {
  Rng rng(seed, StreamPurpose::kLearner, 91);
  std::vector<float> v(static_cast<size_t>(n));
  for (auto& x : v) x = static_cast<float>(rng.uniform(-1.0, 1.0));
  return v;
}

// checks one product; leading dimensions are padded by `pad` to exercise strides
void check(bool ta, bool tb, Index m, Index n, Index k, float alpha, float beta, Index pad, std::uint64_t seed) {
  CAPTURE(ta);
  CAPTURE(tb);
  CAPTURE(m);
  CAPTURE(n);
  CAPTURE(k);
  CAPTURE(alpha);
  CAPTURE(beta);
  CAPTURE(pad);
  const Index a_rows = ta ? k : m, a_cols = ta ? m : k;
  const Index b_rows = tb ? n : k, b_cols = tb ? k : n;
  const Index lda = a_rows + pad, ldb = b_rows + pad, ldc = m + pad;
  const auto a = random_floats(lda * a_cols, seed);
  const auto b = random_floats(ldb * b_cols, seed + 1);
  auto c = random_floats(ldc * n, seed + 2);
  const auto c0 = c;
  if (beta == 0.0f)  // beta 0 must not read C
    for (Index j = 0; j < n; ++j)
      for (Index i = 0; i < m; ++i) c[static_cast<size_t>(i + j * ldc)] = std::numeric_limits<float>::quiet_NaN();
  sgemm(ta, tb, m, n, k, alpha, a.data(), lda, b.data(), ldb, beta, c.data(), ldc);
  int bad = 0;
  for (Index j = 0; j < n; ++j) {
    for (Index i = 0; i < m; ++i) {
      double s = 0, s_abs = 0;
      for (Index p = 0; p < k; ++p) {
        const double x = a[static_cast<size_t>(ta ? p + i * lda : i + p * lda)];
        const double y = b[static_cast<size_t>(tb ? j + p * ldb : p + j * ldb)];
        s += x * y;
        s_abs += std::abs(x * y);
      }
      const double c_old = c0[static_cast<size_t>(i + j * ldc)];
      const double ref = alpha * s + (beta == 0.0f ? 0.0 : beta * c_old);
      const double scale = std::abs(alpha) * s_abs + std::abs(beta * c_old);
      const double got = c[static_cast<size_t>(i + j * ldc)];
      if (!(std::abs(got - ref) <= 1e-5 * std::max(scale, 1e-30)) && bad++ < 5)
        FAIL_CHECK("C(" << i << "," << j << ") = " << got << ", reference " << ref);
    }
  }
  CHECK(bad == 0);
  // the padding rows of C are untouched
  for (Index j = 0; j < n; ++j)
    for (Index i = m; i < ldc; ++i)
      REQUIRE(c[static_cast<size_t>(i + j * ldc)] == c0[static_cast<size_t>(i + j * ldc)]);
}

const bool kCases[3][2] = {{false, false}, {true, false}, {false, true}};

// the AVX2 build of the kernel (tests/CMakeLists.txt) runs only where the CPU has AVX2 and FMA
bool skip_here() {
#ifdef CURIO_GEMM_NEEDS_AVX2
  __builtin_cpu_init();
  return !(__builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma"));
#else
  return false;
#endif
}
const bool kSkip = skip_here();

}  // namespace

TEST_CASE("sgemm matches a double reference on small and odd sizes" * doctest::skip(kSkip)) {
  const Index sizes[] = {1, 2, 3, 7, 8, 9, 15, 16, 17, 23, 31, 32, 33, 47, 48, 49, 65};
  std::uint64_t seed = 1;
  for (const auto& tc : kCases)
    for (Index m : sizes)
      for (Index n : {Index(1), Index(5), Index(8), Index(9), Index(17)})
        for (Index k : {Index(1), Index(3), Index(16), Index(23)}) {
          check(tc[0], tc[1], m, n, k, 1.0f, 0.0f, 0, seed++);
          check(tc[0], tc[1], m, n, k, 1.0f, 1.0f, 3, seed++);
        }
}

TEST_CASE("sgemm matches a double reference on the MLP shapes" * doctest::skip(kSkip)) {
  // (out, in) of the SAC layers, batch columns 128 and 256: forward W x, backward W^T dz, dz x^T
  const Index layers[][2] = {{256, 23}, {256, 17}, {256, 256}, {1, 256}, {12, 256}};
  std::uint64_t seed = 1000;
  for (const auto& l : layers)
    for (Index cols : {Index(128), Index(256)}) {
      const Index out = l[0], in = l[1];
      for (float beta : {0.0f, 1.0f}) {
        check(false, false, out, cols, in, 1.0f, beta, 0, seed++);  // forward
        check(true, false, in, cols, out, 1.0f, beta, 0, seed++);   // input gradient
        check(false, true, out, in, cols, 1.0f, beta, 0, seed++);   // weight gradient
      }
    }
}

TEST_CASE("sgemm: general alpha and beta, both transposed, large k and the Eigen fallback" * doctest::skip(kSkip)) {
  std::uint64_t seed = 5000;
  for (const auto& tc : kCases) check(tc[0], tc[1], 37, 29, 41, -0.5f, 0.25f, 2, seed++);
  check(true, true, 37, 29, 41, 2.0f, 1.0f, 1, seed++);
  check(true, true, 5, 3, 1, 1.0f, 0.0f, 0, seed++);
  for (const auto& tc : kCases) {
    check(tc[0], tc[1], 70, 11, 1024, 1.0f, 0.0f, 1, seed++);  // largest k of the kernel
    check(tc[0], tc[1], 9, 7, 1030, 1.0f, 1.0f, 0, seed++);    // Eigen
  }
  check(true, false, 300, 9, 700, 1.0f, 0.0f, 5, seed++);  // op(A) = A^T in several row blocks
  for (bool ta : {false, true})
    for (bool tb : {false, true}) {  // row vectors, computed transposed when C is contiguous
      check(ta, tb, 1, 128, 256, 1.0f, 0.0f, 0, seed++);
      check(ta, tb, 1, 37, 19, 0.5f, 1.0f, 0, seed++);
      check(ta, tb, 1, 37, 19, 1.0f, 1.0f, 2, seed++);
    }
}

TEST_CASE("sgemm is deterministic and a subset of the columns gives the same bits" * doctest::skip(kSkip)) {
  const auto a = random_floats(256 * 256, 1), b = random_floats(256 * 256, 2);
  for (const auto& tc : kCases)
    for (Index m : {Index(1), Index(23), Index(256)}) {
      CAPTURE(tc[0]);
      CAPTURE(tc[1]);
      CAPTURE(m);
      const Index n = 128, k = 256, lda = tc[0] ? k : m, ldb = tc[1] ? n : k;
      std::vector<float> c1(static_cast<size_t>(m * n)), c2(c1.size()), c3(c1.size());
      sgemm(tc[0], tc[1], m, n, k, 1.0f, a.data(), lda, b.data(), ldb, 0.0f, c1.data(), m);
      sgemm(tc[0], tc[1], m, n, k, 1.0f, a.data(), lda, b.data(), ldb, 0.0f, c2.data(), m);
      CHECK(c1 == c2);
      // columns [5, 42) alone
      const Index j0 = 5, nj = 37;
      sgemm(tc[0], tc[1], m, nj, k, 1.0f, a.data(), lda, b.data() + (tc[1] ? j0 : j0 * ldb), ldb, 0.0f,
            c3.data() + j0 * m, m);
      for (Index i = j0 * m; i < (j0 + nj) * m; ++i) REQUIRE(c3[static_cast<size_t>(i)] == c1[static_cast<size_t>(i)]);
    }
}
