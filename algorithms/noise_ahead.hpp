#pragma once
// The N(0, 1) noise of an update (SAC's two samples, TD3's target smoothing), drawn for the next
// update by a kernel-pool worker while the trainer acts and steps the env, instead of on the
// critical path at the start of the update (2048 normals for TD3 on Ant: ~60 us of ~2 ms).
//
// The background draw starts from a copy of the learner stream and is used only if the stream is
// still in that state when the next update takes it; otherwise (a restored checkpoint, anything
// else that drew from the stream) the noise is drawn in place. Either way the values are exactly
// what drawing in place gives: per sample, per action dimension, one value for each matrix in
// order, each static_cast<float>(normal()).
#include <vector>

#include "engine/nn/eigen.hpp"
#include "engine/nn/threads.hpp"
#include "engine/rng.hpp"

namespace curio {

class NoiseAhead {
 public:
  // n_mats matrices of rows x cols
  NoiseAhead(int n_mats, int rows, int cols) : ahead_(static_cast<size_t>(n_mats), nn::Matrix<float>::Zero(rows, cols)) {}
  NoiseAhead(const NoiseAhead&) = delete;
  NoiseAhead& operator=(const NoiseAhead&) = delete;
  ~NoiseAhead() { finish(); }

  // this update's noise into out (n_mats matrices of the shape above); advances rng past it
  void take(Rng& rng, nn::Matrix<float>* const* out) {
    finish();
    if (ready_ && from_ == rng.state()) {
      for (size_t m = 0; m < ahead_.size(); ++m) *out[m] = ahead_[m];
      rng.set_state(to_);
    } else {
      draw(rng, out);
    }
    ready_ = false;
  }

  // start drawing the next update's noise from a copy of rng (which is left as it is)
  void start(const Rng& rng) {
    finish();
    from_ = rng.state();
    running_ = true;
    nn::start_background(
        [](void* c) {
          NoiseAhead& self = *static_cast<NoiseAhead*>(c);
          Rng r(self.from_);
          std::vector<nn::Matrix<float>>& a = self.ahead_;
          for (Index j = 0; j < a[0].cols(); ++j)
            for (Index i = 0; i < a[0].rows(); ++i)
              for (auto& mat : a) mat(i, j) = static_cast<float>(r.normal());
          self.to_ = r.state();
          self.ready_ = true;
        },
        this);
  }

 private:
  using Index = nn::Index;
  void finish() {
    if (running_) nn::wait_background();
    running_ = false;
  }
  void draw(Rng& rng, nn::Matrix<float>* const* out) const {
    for (Index j = 0; j < out[0]->cols(); ++j)
      for (Index i = 0; i < out[0]->rows(); ++i)
        for (size_t m = 0; m < ahead_.size(); ++m) (*out[m])(i, j) = static_cast<float>(rng.normal());
  }

  std::vector<nn::Matrix<float>> ahead_;
  RngState from_, to_;
  bool ready_ = false;    // ahead_ holds the draw from from_ (written by the job, read after finish)
  bool running_ = false;  // a background draw was started and not yet waited for
};

}  // namespace curio
