#pragma once
// Eigen types and views of engine/nn. Layout is features x batch, column-major: one column is one
// sample, so an env pool's row-major (n_env x dim) batch is read as a (dim x n_env) matrix in place.
//
// The float MLP products run on curio's AVX-512 kernel (gemm.hpp); Eigen does the double products
// (gradient checks), the kernel's fallbacks and the elementwise work. Settings (INTERFACE
// definitions of curio_nn_config, so every user of these headers agrees):
// - EIGEN_DONT_PARALLELIZE: Eigen's own threading off; parallelism is ours (threads.hpp), so two
//   schedulers never fight.
// - EIGEN_STACK_ALLOCATION_LIMIT = 1 MiB: Eigen's GEMM puts its packing buffers (blockA = kc x mc,
//   blockB = kc x nc) on the stack below this limit and on the heap above it, on every call. For
//   the 256 x 256 x 256 float product of a SAC MLP, kc = 256, mc = 144, nc = 256 on this machine, so
//   blockB is 256 KiB: with the default limit (128 KiB) every product goes to malloc/free. Measured
//   on the 2-core build machine (-O3 -march=native, 1 thread): 29-30 GFLOP/s with the default
//   limit, 134 GFLOP/s with the raised one (4.5x); 1024^3 is 124-125 either way. A raised stack
//   limit was chosen over a private blocking space (internal Eigen API) and a pooling allocator
//   (global effect) because it is one documented macro. 1 MiB covers every MLP product up to width
//   ~1024 at batch <= 1024 and keeps the stack use per product <= 2 MiB, well inside the 8 MiB
//   threads of glibc/libgomp; larger products fall back to the heap, where malloc is negligible
//   next to their cost. The zero-allocation test (tests/algorithms/update_alloc_test.cpp) checks it.
#ifndef EIGEN_DONT_PARALLELIZE
#error "engine/nn must be built with EIGEN_DONT_PARALLELIZE (link curio::nn or curio_nn_config)"
#endif
#include <Eigen/Core>

#include <cstdint>

namespace curio::nn {

using Index = Eigen::Index;

// owning, column-major
template <class S>
using Matrix = Eigen::Matrix<S, Eigen::Dynamic, Eigen::Dynamic>;
template <class S>
using Vector = Eigen::Matrix<S, Eigen::Dynamic, 1>;

// non-owning column-major views with a run-time column stride: a whole matrix, a range of its
// columns (a shard) or a range of its rows (the action rows of a critic input) are all one type
template <class S>
using MatView = Eigen::Map<Matrix<S>, Eigen::Unaligned, Eigen::OuterStride<>>;
template <class S>
using ConstMatView = Eigen::Map<const Matrix<S>, Eigen::Unaligned, Eigen::OuterStride<>>;
template <class S>
using VecView = Eigen::Map<Vector<S>>;
template <class S>
using ConstVecView = Eigen::Map<const Vector<S>>;

// view of a whole matrix
template <class S>
MatView<S> view(Matrix<S>& m) {
  return MatView<S>(m.data(), m.rows(), m.cols(), Eigen::OuterStride<>(m.rows()));
}
template <class S>
ConstMatView<S> view(const Matrix<S>& m) {
  return ConstMatView<S>(m.data(), m.rows(), m.cols(), Eigen::OuterStride<>(m.rows()));
}
// read-only view of a matrix, also of a non-const one
template <class S>
ConstMatView<S> cview(const Matrix<S>& m) {
  return view(m);
}
// rows [row0, row0 + n_rows) and columns [col0, col0 + n_cols) of a view
template <class S>
MatView<S> sub(MatView<S> m, Index row0, Index n_rows, Index col0, Index n_cols) {
  return MatView<S>(m.data() + col0 * m.outerStride() + row0, n_rows, n_cols, Eigen::OuterStride<>(m.outerStride()));
}
template <class S>
ConstMatView<S> sub(ConstMatView<S> m, Index row0, Index n_rows, Index col0, Index n_cols) {
  return ConstMatView<S>(m.data() + col0 * m.outerStride() + row0, n_rows, n_cols,
                         Eigen::OuterStride<>(m.outerStride()));
}
template <class S>
ConstMatView<S> cols(ConstMatView<S> m, Index col0, Index n_cols) {
  return sub(m, 0, m.rows(), col0, n_cols);
}
template <class S>
MatView<S> cols(MatView<S> m, Index col0, Index n_cols) {
  return sub(m, 0, m.rows(), col0, n_cols);
}
template <class S>
ConstMatView<S> as_const(MatView<S> m) {
  return ConstMatView<S>(m.data(), m.rows(), m.cols(), Eigen::OuterStride<>(m.outerStride()));
}

// a row-major (batch x dim) buffer, e.g. an env pool's observations, read as (dim x batch)
template <class S>
ConstMatView<S> batch_view(const S* data, Index batch_size, Index dim) {
  return ConstMatView<S>(data, dim, batch_size, Eigen::OuterStride<>(dim));
}
template <class S>
MatView<S> batch_view(S* data, Index batch_size, Index dim) {
  return MatView<S>(data, dim, batch_size, Eigen::OuterStride<>(dim));
}

// a named tensor of state, for checkpoints and tests: rows x cols, column-major at data
template <class S>
struct TensorRef {
  S* data;
  Index rows;
  Index cols;
};

// column-major (rows x cols) <-> row-major copies; a weight (out x in) exports as row-major (out, in)
template <class S>
void copy_to_row_major(const TensorRef<S>& t, S* out) {
  for (Index r = 0; r < t.rows; ++r)
    for (Index c = 0; c < t.cols; ++c) out[r * t.cols + c] = t.data[c * t.rows + r];
}
template <class S>
void copy_from_row_major(const S* in, const TensorRef<S>& t) {
  for (Index r = 0; r < t.rows; ++r)
    for (Index c = 0; c < t.cols; ++c) t.data[c * t.rows + r] = in[r * t.cols + c];
}

}  // namespace curio::nn
