#include "engine/nn/gemm.hpp"

#include <algorithm>
#include <array>
#include <utility>

#ifdef __AVX512F__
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

#ifdef __AVX512F__

constexpr int kMr = 32;                   // tile rows: two 16-float vectors
constexpr int kNr = 8;                    // tile columns: 16 accumulators
constexpr Index kMaxK = 1024;             // larger k goes to Eigen
constexpr Index kPackFloats = 64 * 1024;  // 256 KiB: op(A) = A^T is transposed in row blocks of this size

// one tile: C[0:mr, 0:NR] = alpha * sum_k a(:, k) b(k, :) + beta * C. a(i, k) = a[i + k * lda];
// b(k, j) = b[k + j * ldb], or b[k * ldb + j] when BT. MV vectors of rows, masks for the last one.
template <int MV, int NR, bool BT>
void tile(Index kk, const float* a, Index lda, const float* b, Index ldb, float* c, Index ldc, float alpha, float beta,
          __mmask16 m0, __mmask16 m1) {
  // every loop over the tile is unrolled so that the accumulators live in registers
  __m512 acc[MV][NR];
#pragma GCC unroll 16
  for (int j = 0; j < NR; ++j)
#pragma GCC unroll 2
    for (int v = 0; v < MV; ++v) acc[v][j] = _mm512_setzero_ps();
  for (Index p = 0; p < kk; ++p) {
    const float* ap = a + p * lda;
    const __m512 a0 = _mm512_maskz_loadu_ps(m0, ap);
    const __m512 a1 = MV == 2 ? _mm512_maskz_loadu_ps(m1, ap + 16) : a0;
#pragma GCC unroll 16
    for (int j = 0; j < NR; ++j) {
      const __m512 bv = _mm512_set1_ps(BT ? b[p * ldb + j] : b[p + j * ldb]);
      acc[0][j] = _mm512_fmadd_ps(a0, bv, acc[0][j]);
      if constexpr (MV == 2) acc[MV - 1][j] = _mm512_fmadd_ps(a1, bv, acc[MV - 1][j]);
    }
  }
  const __m512 va = _mm512_set1_ps(alpha);
  const __m512 vb = _mm512_set1_ps(beta);
#pragma GCC unroll 16
  for (int j = 0; j < NR; ++j) {
    float* cj = c + j * ldc;
#pragma GCC unroll 2
    for (int v = 0; v < MV; ++v) {
      const __mmask16 mk = v == 0 ? m0 : m1;
      __m512 r = _mm512_mul_ps(va, acc[v][j]);
      if (beta != 0.0f) r = _mm512_fmadd_ps(vb, _mm512_maskz_loadu_ps(mk, cj + 16 * v), r);
      _mm512_mask_storeu_ps(cj + 16 * v, mk, r);
    }
  }
}

using TileFn = void (*)(Index, const float*, Index, const float*, Index, float*, Index, float, float, __mmask16,
                        __mmask16);

template <int MV, bool BT, int... J>
constexpr auto tile_table(std::integer_sequence<int, J...>) {
  return std::array<TileFn, sizeof...(J)>{&tile<MV, J + 1, BT>...};
}

template <bool BT>
const TileFn* tiles(int mv) {
  static constexpr auto t1 = tile_table<1, BT>(std::make_integer_sequence<int, kNr>{});
  static constexpr auto t2 = tile_table<2, BT>(std::make_integer_sequence<int, kNr>{});
  return mv == 1 ? t1.data() : t2.data();
}

__mmask16 lanes(Index n) { return n >= 16 ? __mmask16(0xFFFF) : n <= 0 ? __mmask16(0) : __mmask16((1u << n) - 1u); }

// op(A) = A (a(i, k) = a[i + k * lda]); B as in tile
template <bool BT>
void kernel(Index m, Index n, Index kk, float alpha, const float* a, Index lda, const float* b, Index ldb, float beta,
            float* c, Index ldc) {
  const TileFn* t1 = tiles<BT>(1);
  const TileFn* t2 = tiles<BT>(2);
  for (Index j0 = 0; j0 < n; j0 += kNr) {
    const int nr = static_cast<int>(std::min<Index>(kNr, n - j0));
    const float* bj = b + (BT ? j0 : j0 * ldb);
    for (Index i0 = 0; i0 < m; i0 += kMr) {
      const Index mr = std::min<Index>(kMr, m - i0);
      const TileFn f = mr > 16 ? t2[nr - 1] : t1[nr - 1];
      f(kk, a + i0, lda, bj, ldb, c + i0 + j0 * ldc, ldc, alpha, beta, lanes(mr), lanes(mr - 16));
    }
  }
}

// 16 x 16 transpose: r[i] holds row i on input, column i on output
inline void transpose16(__m512 r[16]) {
  __m512 t[16];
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

// dst(i, p) = a(p, i0 + i) for i < rows, p < kk, dst column-major with leading dimension ldd (a
// multiple of 16 >= rows; rows beyond `rows` are filled with zeros up to the multiple of 16)
void transpose_pack(const float* a, Index lda, Index i0, Index rows, Index kk, float* dst, Index ldd) {
  for (Index ib = 0; ib < rows; ib += 16) {
    const Index nrow = std::min<Index>(16, rows - ib);
    for (Index pb = 0; pb < kk; pb += 16) {
      const Index np = std::min<Index>(16, kk - pb);
      const __mmask16 mk = lanes(np);
      __m512 r[16];
      for (Index i = 0; i < 16; ++i)
        r[i] = i < nrow ? _mm512_maskz_loadu_ps(mk, a + pb + (i0 + ib + i) * lda) : _mm512_setzero_ps();
      transpose16(r);
      for (Index p = 0; p < np; ++p) _mm512_store_ps(dst + ib + (pb + p) * ldd, r[p]);
    }
  }
}

// c[j * ldc] = alpha * dot(x, b(:, j)) + beta * c[j * ldc] for j < n: x (kk) contiguous, b column-major
void row_times_matrix(Index n, Index kk, float alpha, const float* x, const float* b, Index ldb, float beta, float* c,
                      Index ldc) {
  constexpr int kCols = 4;
  for (Index j0 = 0; j0 < n; j0 += kCols) {
    const int nc = static_cast<int>(std::min<Index>(kCols, n - j0));
    __m512 acc[kCols];
#pragma GCC unroll 4
    for (int j = 0; j < kCols; ++j) acc[j] = _mm512_setzero_ps();
    for (Index p = 0; p < kk; p += 16) {
      const __mmask16 mk = lanes(kk - p);
      const __m512 xv = _mm512_maskz_loadu_ps(mk, x + p);
#pragma GCC unroll 4
      for (int j = 0; j < kCols; ++j)
        if (j < nc) acc[j] = _mm512_fmadd_ps(xv, _mm512_maskz_loadu_ps(mk, b + p + (j0 + j) * ldb), acc[j]);
    }
    for (int j = 0; j < nc; ++j) {
      float* cj = c + (j0 + j) * ldc;
      const float r = alpha * _mm512_reduce_add_ps(acc[j]);
      *cj = beta == 0.0f ? r : r + beta * *cj;
    }
  }
}

#endif  // __AVX512F__

}  // namespace

void sgemm(bool trans_a, bool trans_b, Index m, Index n, Index k, float alpha, const float* a, Index lda,
           const float* b, Index ldb, float beta, float* c, Index ldc) {
  if (m <= 0 || n <= 0) return;
#ifdef __AVX512F__
  if (k <= kMaxK) {
    if (m == 1 && n > 1) {
      // a row vector: the tile would mask 31 of its 32 rows into one latency-bound chain per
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
      const Index ldd = (rows + 15) / 16 * 16;
      transpose_pack(a, lda, i0, rows, k, buf, ldd);
      run(rows, buf, ldd, c + i0);
    }
    return;
  }
#endif
  sgemm_eigen(trans_a, trans_b, m, n, k, alpha, a, lda, b, ldb, beta, c, ldc);
}

}  // namespace curio::nn
