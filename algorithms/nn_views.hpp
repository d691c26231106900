#pragma once
// Views of row-major (n x dim) buffers — the env pool's batches and the replay's mini-batches —
// as column-major (dim x n) matrices for the kernels, without a copy.
#include "engine/nn/eigen.hpp"

namespace curio {

inline nn::ConstMatView<float> col_view(const float* data, int dim, int n) {
  return nn::ConstMatView<float>(data, dim, n, Eigen::OuterStride<>(dim));
}

}  // namespace curio
