#pragma once
// Single-threaded float GEMM for the MLP products of engine/nn:
//   C (m x n) = alpha * op(A) * op(B) + beta * C,   all operands column-major
// with op(X) = X or X^T, on a register-blocked kernel of multiply-adds: tiles of two vectors of
// rows by a few columns, built for the widest vector unit -march allows (AVX-512F: 32 x 8 tiles,
// 16 of the 32 registers accumulating; AVX2 + FMA: 16 x 6, 12 of the 16; otherwise GCC's portable
// 4-float vectors, 8 x 4), each step two row vectors of op(A) times broadcast elements of op(B),
// read straight from the operands (no packing), except op(A) = A^T, which is transposed into a
// 256 KiB thread_local buffer in row blocks; a 1-row C runs as dot products or transposed. For
// k > 1024 it calls Eigen. No heap allocation. Deterministic: each element of C is a sum over k in
// an order that depends neither on n nor on the element's position (sequential in k in the tile
// kernel), so a product over a subset of the columns gives the same bits. (The tile's sums are the
// same sequence of fused multiply-adds with AVX-512 and AVX2; the 1-row dot products are not.)
// beta == 0 never reads C (NaN in C is ignored). Measured against Eigen's GEMM on the 2-core
// AVX-512 build machine, 1 thread: 1.3-1.5x at 256 x {128, 256} x 256, up to 3x at the narrow
// MLP layers (tests/engine/nn/gemm_test.cpp checks it against a double reference).
#include "engine/nn/eigen.hpp"

namespace curio::nn {

void sgemm(bool trans_a, bool trans_b, Index m, Index n, Index k, float alpha, const float* a, Index lda,
           const float* b, Index ldb, float beta, float* c, Index ldc);

}  // namespace curio::nn
