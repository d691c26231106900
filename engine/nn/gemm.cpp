#include "engine/nn/gemm.hpp"

#include <algorithm>
#include <array>
#include <cstring>
#include <utility>

#if defined(__AVX512F__) || (defined(__AVX2__) && defined(__FMA__))
#include <immintrin.h>
#endif

namespace curio::nn {
namespace {

void sgemm_eigen(bool trans_a, bool trans_b, Index m, Index n, Index k, float alpha, const float* a, Index lda,
                 const float* b, Index ldb, float beta, float* c, Index ldc) {
  using Map = Eigen::Map<const Matrix<float>, Eigen::Unaligned, Eigen::OuterStride<>>;
  MatView<float> cm(c, m, n, Eigen::OuterStride<>(ldc));
  const Map am(a, trans_a ? k : m, trans_a ? m : k, Eigen::OuterStride<>(lda));
  const Map bm(b, trans_b ? n : k, trans_b ? k : n, Eigen::OuterStride<>(ldb));
  if (beta == 0.0f)
    cm.setZero();
  else if (beta != 1.0f)
    cm *= beta;
  if (!trans_a && !trans_b) cm.noalias() += alpha * am * bm;
  if (!trans_a && trans_b) cm.noalias() += alpha * am * bm.transpose();
  if (trans_a && !trans_b) cm.noalias() += alpha * am.transpose() * bm;
  if (trans_a && trans_b) cm.noalias() += alpha * am.transpose() * bm.transpose();
}

// The vector unit the kernel is built for: the widest of AVX-512F and AVX2 + FMA that -march
// allows. Everything below the two structs is written once against them: loads and stores with
// a lane mask (for the edges of the operands), broadcast, fused multiply-add, a horizontal sum
// and an L x L transpose. A build with neither (CURIO_NATIVE=OFF, or an older CPU) runs the same
// kernel on GCC's portable 4-float vectors (SSE2 on any x86-64, NEON on AArch64): slower, but
// with the same properties (no allocation; a subset of the columns gives the same bits), which
// Eigen's GEMM lacks.
#if defined(__AVX512F__)
struct Isa {
  using Vec = __m512;
  using Mask = __mmask16;
  static constexpr int L = 16;   // floats per vector
  static constexpr int kNr = 8;  // tile columns: 2 x 8 accumulators of the 32 registers
  static Mask lanes(Index n) { return n >= L ? Mask(0xFFFF) : n <= 0 ? Mask(0) : Mask((1u << n) - 1u); }
  static Vec zero() { return _mm512_setzero_ps(); }
  static Vec set1(float x) { return _mm512_set1_ps(x); }
  static Vec load(const float* p) { return _mm512_loadu_ps(p); }
  static Vec load(Mask m, const float* p) { return _mm512_maskz_loadu_ps(m, p); }
  static void store(float* p, Vec v) { _mm512_storeu_ps(p, v); }
  static void store(Mask m, float* p, Vec v) { _mm512_mask_storeu_ps(p, m, v); }
  static void store_aligned(float* p, Vec v) { _mm512_store_ps(p, v); }
  static Vec fmadd(Vec a, Vec b, Vec c) { return _mm512_fmadd_ps(a, b, c); }
  static Vec mul(Vec a, Vec b) { return _mm512_mul_ps(a, b); }
  static float sum(Vec v) { return _mm512_reduce_add_ps(v); }
  // r[i] holds row i on input, column i on output
  static void transpose(Vec r[L]) {
    Vec t[16];
    for (int i = 0; i < 8; ++i) {
      t[2 * i] = _mm512_unpacklo_ps(r[2 * i], r[2 * i + 1]);
      t[2 * i + 1] = _mm512_unpackhi_ps(r[2 * i], r[2 * i + 1]);
    }
    for (int i = 0; i < 4; ++i) {
      const int b = 4 * i;
      r[b + 0] = _mm512_shuffle_ps(t[b + 0], t[b + 2], 0x44);
      r[b + 1] = _mm512_shuffle_ps(t[b + 0], t[b + 2], 0xEE);
      r[b + 2] = _mm512_shuffle_ps(t[b + 1], t[b + 3], 0x44);
      r[b + 3] = _mm512_shuffle_ps(t[b + 1], t[b + 3], 0xEE);
    }
    for (int i = 0; i < 2; ++i) {
      const int b = 8 * i;
      for (int q = 0; q < 4; ++q) {
        t[b + q] = _mm512_shuffle_f32x4(r[b + q], r[b + q + 4], 0x88);
        t[b + q + 4] = _mm512_shuffle_f32x4(r[b + q], r[b + q + 4], 0xDD);
      }
    }
    for (int q = 0; q < 8; ++q) {
      r[q] = _mm512_shuffle_f32x4(t[q], t[q + 8], 0x88);
      r[q + 8] = _mm512_shuffle_f32x4(t[q], t[q + 8], 0xDD);
    }
  }
};
#elif defined(__AVX2__) && defined(__FMA__)
struct Isa {
  using Vec = __m256;
  using Mask = __m256i;  // all-ones lanes are loaded and stored (vmaskmovps: masked lanes never fault)
  static constexpr int L = 8;
  static constexpr int kNr = 6;  // 2 x 6 accumulators + 2 rows of op(A) + 1 broadcast: 15 of the 16 registers
  static Mask lanes(Index n) {
    const int k = static_cast<int>(std::clamp<Index>(n, 0, L));
    return _mm256_cmpgt_epi32(_mm256_set1_epi32(k), _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7));
  }
  static Vec zero() { return _mm256_setzero_ps(); }
  static Vec set1(float x) { return _mm256_set1_ps(x); }
  static Vec load(const float* p) { return _mm256_loadu_ps(p); }
  static Vec load(Mask m, const float* p) { return _mm256_maskload_ps(p, m); }
  static void store(float* p, Vec v) { _mm256_storeu_ps(p, v); }
  static void store(Mask m, float* p, Vec v) { _mm256_maskstore_ps(p, m, v); }
  static void store_aligned(float* p, Vec v) { _mm256_store_ps(p, v); }
  static Vec fmadd(Vec a, Vec b, Vec c) { return _mm256_fmadd_ps(a, b, c); }
  static Vec mul(Vec a, Vec b) { return _mm256_mul_ps(a, b); }
  static float sum(Vec v) {
    __m128 s = _mm_add_ps(_mm256_castps256_ps128(v), _mm256_extractf128_ps(v, 1));
    s = _mm_add_ps(s, _mm_movehl_ps(s, s));
    return _mm_cvtss_f32(_mm_add_ss(s, _mm_movehdup_ps(s)));
  }
  static void transpose(Vec r[L]) {
    Vec t[8], u[8];
    for (int i = 0; i < 4; ++i) {
      t[2 * i] = _mm256_unpacklo_ps(r[2 * i], r[2 * i + 1]);
      t[2 * i + 1] = _mm256_unpackhi_ps(r[2 * i], r[2 * i + 1]);
    }
    for (int i = 0; i < 2; ++i) {
      const int b = 4 * i;
      u[b + 0] = _mm256_shuffle_ps(t[b + 0], t[b + 2], 0x44);
      u[b + 1] = _mm256_shuffle_ps(t[b + 0], t[b + 2], 0xEE);
      u[b + 2] = _mm256_shuffle_ps(t[b + 1], t[b + 3], 0x44);
      u[b + 3] = _mm256_shuffle_ps(t[b + 1], t[b + 3], 0xEE);
    }
    for (int q = 0; q < 4; ++q) {
      r[q] = _mm256_permute2f128_ps(u[q], u[q + 4], 0x20);
      r[q + 4] = _mm256_permute2f128_ps(u[q], u[q + 4], 0x31);
    }
  }
};
#else
struct Isa {
  typedef float Vec __attribute__((vector_size(16)));
  using Mask = int;  // the number of leading lanes
  static constexpr int L = 4;
  static constexpr int kNr = 4;  // 2 x 4 accumulators + 2 + 1 of the 16 (SSE, NEON: 32) registers
  static Mask lanes(Index n) { return static_cast<int>(std::clamp<Index>(n, 0, L)); }
  static Vec zero() { return Vec{0.0f, 0.0f, 0.0f, 0.0f}; }
  static Vec set1(float x) { return Vec{x, x, x, x}; }
  static Vec load(const float* p) {
    Vec v;
    std::memcpy(&v, p, sizeof v);
    return v;
  }
  static Vec load(Mask m, const float* p) {
    Vec v = zero();
    for (int i = 0; i < m; ++i) v[i] = p[i];
    return v;
  }
  static void store(float* p, Vec v) { std::memcpy(p, &v, sizeof v); }
  static void store(Mask m, float* p, Vec v) {
    for (int i = 0; i < m; ++i) p[i] = v[i];
  }
  static void store_aligned(float* p, Vec v) { store(p, v); }
  // a * b + c as written: fused or not as the target and -ffp-contract decide, the same for every element
  static Vec fmadd(Vec a, Vec b, Vec c) { return a * b + c; }
  static Vec mul(Vec a, Vec b) { return a * b; }
  static float sum(Vec v) { return (v[0] + v[2]) + (v[1] + v[3]); }
  static void transpose(Vec r[L]) {
    Vec t[L];
    for (int i = 0; i < L; ++i) t[i] = Vec{r[0][i], r[1][i], r[2][i], r[3][i]};
    for (int i = 0; i < L; ++i) r[i] = t[i];
  }
};
#endif

using Vec = Isa::Vec;
using Mask = Isa::Mask;
constexpr int kL = Isa::L;
constexpr int kMr = 2 * kL;               // tile rows: two vectors
constexpr int kNr = Isa::kNr;             // tile columns
constexpr Index kMaxK = 1024;             // larger k goes to Eigen
constexpr Index kPackFloats = 64 * 1024;  // 256 KiB: op(A) = A^T is transposed in row blocks of this size

// one tile: C[0:mr, 0:NR] = alpha * sum_k a(:, k) b(k, :) + beta * C. a(i, k) = a[i + k * lda];
// b(k, j) = b[k + j * ldb], or b[k * ldb + j] when BT. MV vectors of rows; FULL: all 2 * kL rows
// (plain loads and stores), otherwise the masks m0, m1 of the two vectors. (The masks travel in a
// struct: a vector type in the function pointer's signature would lose its attributes in std::array.)
struct RowMasks {
  Mask m0, m1;
};

template <int MV, int NR, bool BT, bool FULL>
void tile(Index kk, const float* a, Index lda, const float* b, Index ldb, float* c, Index ldc, float alpha, float beta,
          RowMasks masks) {
  const Mask m0 = masks.m0, m1 = masks.m1;
  // every loop over the tile is unrolled so that the accumulators live in registers
  Vec acc[MV][NR];
#pragma GCC unroll 16
  for (int j = 0; j < NR; ++j)
#pragma GCC unroll 2
    for (int v = 0; v < MV; ++v) acc[v][j] = Isa::zero();
  for (Index p = 0; p < kk; ++p) {
    const float* ap = a + p * lda;
    const Vec a0 = FULL ? Isa::load(ap) : Isa::load(m0, ap);
    const Vec a1 = MV == 2 ? (FULL ? Isa::load(ap + kL) : Isa::load(m1, ap + kL)) : a0;
#pragma GCC unroll 16
    for (int j = 0; j < NR; ++j) {
      const Vec bv = Isa::set1(BT ? b[p * ldb + j] : b[p + j * ldb]);
      acc[0][j] = Isa::fmadd(a0, bv, acc[0][j]);
      if constexpr (MV == 2) acc[MV - 1][j] = Isa::fmadd(a1, bv, acc[MV - 1][j]);
    }
  }
  const Vec va = Isa::set1(alpha);
  const Vec vb = Isa::set1(beta);
#pragma GCC unroll 16
  for (int j = 0; j < NR; ++j) {
    float* cj = c + j * ldc;
#pragma GCC unroll 2
    for (int v = 0; v < MV; ++v) {
      const Mask mk = v == 0 ? m0 : m1;
      Vec r = Isa::mul(va, acc[v][j]);
      if (beta != 0.0f) r = Isa::fmadd(vb, FULL ? Isa::load(cj + kL * v) : Isa::load(mk, cj + kL * v), r);
      if (FULL)
        Isa::store(cj + kL * v, r);
      else
        Isa::store(mk, cj + kL * v, r);
    }
  }
}

using TileFn = void (*)(Index, const float*, Index, const float*, Index, float*, Index, float, float, RowMasks);

template <int MV, bool BT, bool FULL, int... J>
constexpr auto tile_table(std::integer_sequence<int, J...>) {
  return std::array<TileFn, sizeof...(J)>{&tile<MV, J + 1, BT, FULL>...};
}

// the tiles of nr = 1..kNr columns: one vector of rows, two, or two full ones
template <bool BT>
const TileFn* tiles(int kind) {
  static constexpr auto t1 = tile_table<1, BT, false>(std::make_integer_sequence<int, kNr>{});
  static constexpr auto t2 = tile_table<2, BT, false>(std::make_integer_sequence<int, kNr>{});
  static constexpr auto tf = tile_table<2, BT, true>(std::make_integer_sequence<int, kNr>{});
  return kind == 1 ? t1.data() : kind == 2 ? t2.data() : tf.data();
}

// op(A) = A (a(i, k) = a[i + k * lda]); B as in tile
template <bool BT>
void kernel(Index m, Index n, Index kk, float alpha, const float* a, Index lda, const float* b, Index ldb, float beta,
            float* c, Index ldc) {
  const TileFn* t1 = tiles<BT>(1);
  const TileFn* t2 = tiles<BT>(2);
  const TileFn* tf = tiles<BT>(3);
  const RowMasks all{Isa::lanes(kL), Isa::lanes(kL)};
  for (Index j0 = 0; j0 < n; j0 += kNr) {
    const int nr = static_cast<int>(std::min<Index>(kNr, n - j0));
    const float* bj = b + (BT ? j0 : j0 * ldb);
    for (Index i0 = 0; i0 < m; i0 += kMr) {
      const Index mr = std::min<Index>(kMr, m - i0);
      float* cij = c + i0 + j0 * ldc;
      if (mr == kMr)
        tf[nr - 1](kk, a + i0, lda, bj, ldb, cij, ldc, alpha, beta, all);
      else
        (mr > kL ? t2 : t1)[nr - 1](kk, a + i0, lda, bj, ldb, cij, ldc, alpha, beta,
                                    {Isa::lanes(mr), Isa::lanes(mr - kL)});
    }
  }
}

// dst(i, p) = a(p, i0 + i) for i < rows, p < kk, dst column-major with leading dimension ldd (a
// multiple of kL >= rows; rows beyond `rows` are filled with zeros up to the multiple of kL)
void transpose_pack(const float* a, Index lda, Index i0, Index rows, Index kk, float* dst, Index ldd) {
  for (Index ib = 0; ib < rows; ib += kL) {
    const Index nrow = std::min<Index>(kL, rows - ib);
    for (Index pb = 0; pb < kk; pb += kL) {
      const Index np = std::min<Index>(kL, kk - pb);
      const Mask mk = Isa::lanes(np);
      Vec r[kL];
      for (Index i = 0; i < kL; ++i) r[i] = i < nrow ? Isa::load(mk, a + pb + (i0 + ib + i) * lda) : Isa::zero();
      Isa::transpose(r);
      for (Index p = 0; p < np; ++p) Isa::store_aligned(dst + ib + (pb + p) * ldd, r[p]);
    }
  }
}

// c[j * ldc] = alpha * dot(x, b(:, j)) + beta * c[j * ldc] for j < n: x (kk) contiguous, b column-major
void row_times_matrix(Index n, Index kk, float alpha, const float* x, const float* b, Index ldb, float beta, float* c,
                      Index ldc) {
  constexpr int kCols = 4;
  for (Index j0 = 0; j0 < n; j0 += kCols) {
    const int nc = static_cast<int>(std::min<Index>(kCols, n - j0));
    Vec acc[kCols];
#pragma GCC unroll 4
    for (int j = 0; j < kCols; ++j) acc[j] = Isa::zero();
    for (Index p = 0; p < kk; p += kL) {
      const Mask mk = Isa::lanes(kk - p);
      const Vec xv = Isa::load(mk, x + p);
#pragma GCC unroll 4
      for (int j = 0; j < kCols; ++j)
        if (j < nc) acc[j] = Isa::fmadd(xv, Isa::load(mk, b + p + (j0 + j) * ldb), acc[j]);
    }
    for (int j = 0; j < nc; ++j) {
      float* cj = c + (j0 + j) * ldc;
      const float r = alpha * Isa::sum(acc[j]);
      *cj = beta == 0.0f ? r : r + beta * *cj;
    }
  }
}

}  // namespace

void sgemm(bool trans_a, bool trans_b, Index m, Index n, Index k, float alpha, const float* a, Index lda,
           const float* b, Index ldb, float beta, float* c, Index ldc) {
  if (m <= 0 || n <= 0) return;
  if (k <= kMaxK) {
    if (m == 1 && n > 1) {
      // a row vector: the tile would mask all but one of its rows into one latency-bound chain per
      // column. With op(B) = B^T and C contiguous, compute C^T = B op(A)^T instead (n along the
      // vectors, the same sums in the same order); with op(B) = B, dot products of op(A) with
      // the columns of B (the transposed form would have to transpose B: 4 us against 1.3 at
      // 1 x 128 x 256), or Eigen when op(A) is not contiguous
      if (trans_b && ldc == 1)
        sgemm(false, !trans_a, n, 1, k, alpha, b, ldb, a, lda, beta, c, n);
      else if (!trans_b && (trans_a || lda == 1))
        row_times_matrix(n, k, alpha, a, b, ldb, beta, c, ldc);
      else
        sgemm_eigen(trans_a, trans_b, m, n, k, alpha, a, lda, b, ldb, beta, c, ldc);
      return;
    }
    if (k <= 0 || alpha == 0.0f) {  // C = beta * C
      for (Index j = 0; j < n; ++j)
        for (Index i = 0; i < m; ++i) c[i + j * ldc] = beta == 0.0f ? 0.0f : beta * c[i + j * ldc];
      return;
    }
    const auto run = [&](Index mm, const float* aa, Index la, float* cc) {
      if (trans_b)
        kernel<true>(mm, n, k, alpha, aa, la, b, ldb, beta, cc, ldc);
      else
        kernel<false>(mm, n, k, alpha, aa, la, b, ldb, beta, cc, ldc);
    };
    if (!trans_a) {
      run(m, a, lda, c);
      return;
    }
    // op(A) = A^T: transpose blocks of its rows (multiples of the tile height) into the buffer
    alignas(64) static thread_local float buf[kPackFloats];
    const Index block = std::max<Index>(kMr, kPackFloats / k / kMr * kMr);
    for (Index i0 = 0; i0 < m; i0 += block) {
      const Index rows = std::min<Index>(block, m - i0);
      const Index ldd = (rows + kL - 1) / kL * kL;
      transpose_pack(a, lda, i0, rows, k, buf, ldd);
      run(rows, buf, ldd, c + i0);
    }
    return;
  }
  sgemm_eigen(trans_a, trans_b, m, n, k, alpha, a, lda, b, ldb, beta, c, ldc);
}

}  // namespace curio::nn
