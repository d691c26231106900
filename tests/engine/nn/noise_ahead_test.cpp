// NoiseAhead: the background draw gives exactly the in-place values, on any thread count, and is
// dropped when the stream moved in between.
#include <doctest/doctest.h>

#include "engine/nn/noise_ahead.hpp"
#include "engine/nn/threads.hpp"

using namespace curio;

namespace {

// per sample, per dimension, one value per matrix: the order every agent has always drawn in
void draw_in_place(Rng& r, nn::Matrix<float>& a, nn::Matrix<float>& b) {
  for (nn::Index j = 0; j < a.cols(); ++j)
    for (nn::Index i = 0; i < a.rows(); ++i) {
      a(i, j) = static_cast<float>(r.normal());
      b(i, j) = static_cast<float>(r.normal());
    }
}

}  // namespace

TEST_CASE("NoiseAhead gives the in-place draws, ahead or not, on 1 and 2 threads") {
  for (int n_threads : {1, 2}) {
    CAPTURE(n_threads);
    nn::set_threads(n_threads);
    Rng ref(5, StreamPurpose::kLearner, 0), rng(5, StreamPurpose::kLearner, 0);
    nn::Matrix<float> ra(3, 7), rb(3, 7), a(3, 7), b(3, 7);
    nn::Matrix<float>* const out[] = {&a, &b};
    nn::NoiseAhead<float> ahead(2, 3, 7);
    for (int u = 0; u < 6; ++u) {
      CAPTURE(u);
      draw_in_place(ref, ra, rb);
      ahead.take(rng, out);  // u = 0: nothing ahead yet; then the background draw
      CHECK(a == ra);
      CHECK(b == rb);
      CHECK(rng.state() == ref.state());
      // in the background, or now (the lane form's draw_ahead)
      if (u % 2 == 0)
        ahead.start(rng);
      else
        ahead.draw_ahead(rng);
      if (u == 3) {  // something else draws from the stream: the draw ahead is stale and dropped
        ref.normal();
        rng.normal();
      }
    }
  }
  nn::set_threads(1);
}
