#pragma once
// The N(0, 1) noise of an update (SAC's two samples, TD3's target smoothing), drawn for the next
// update ahead of time: by a kernel-pool worker in the background while the trainer acts and
// steps the env (start), or by a lane of the update that has time at its end (draw_ahead),
// instead of on the critical path at the start of the update (2048 normals for TD3 on Ant:
// ~60 us of ~2 ms).
//
// The draw ahead starts from a copy of the learner stream and is used only if the stream is
// still in that state when the next update takes it; otherwise (a restored checkpoint, anything
// else that drew from the stream) the noise is drawn in place. Either way the values are exactly
// what drawing in place gives: per sample, per action dimension, one value for each matrix in
// order, each static_cast<S>(normal()).
#include <utility>
#include <vector>

#include "engine/nn/eigen.hpp"
#include "engine/nn/threads.hpp"
#include "engine/rng.hpp"

namespace curio::nn {

template <class S>
class NoiseAhead {
 public:
  NoiseAhead() = default;
  // n_mats matrices of rows x cols
  NoiseAhead(int n_mats, int rows, int cols) : ahead_(static_cast<size_t>(n_mats), Matrix<S>::Zero(rows, cols)) {}
  NoiseAhead(const NoiseAhead&) = delete;
  NoiseAhead& operator=(const NoiseAhead&) = delete;
  // a move waits for the source's background draw (the job refers to the object it started on)
  NoiseAhead(NoiseAhead&& o) noexcept { *this = std::move(o); }
  NoiseAhead& operator=(NoiseAhead&& o) noexcept {
    finish();
    o.finish();
    ahead_ = std::move(o.ahead_);
    from_ = o.from_;
    to_ = o.to_;
    ready_ = std::exchange(o.ready_, false);
    return *this;
  }
  ~NoiseAhead() { finish(); }

  // this update's noise into out (n_mats matrices of the shape above); advances rng past it
  void take(Rng& rng, Matrix<S>* const* out) {
    finish();
    if (ready_ && from_ == rng.state()) {
      for (size_t m = 0; m < ahead_.size(); ++m) *out[m] = ahead_[m];
      rng.set_state(to_);
    } else {
      draw(rng, out);
    }
    ready_ = false;
  }

  // draw the next update's noise now, from a copy of rng (which is left as it is)
  void draw_ahead(const Rng& rng) {
    finish();
    from_ = rng.state();
    Rng r(from_);
    draw_into_ahead(r);
    to_ = r.state();
    ready_ = true;
  }

  // the same in the background, on a pool worker (with one thread: now)
  void start(const Rng& rng) {
    finish();
    from_ = rng.state();
    running_ = true;
    start_background(
        [](void* c) {
          NoiseAhead& self = *static_cast<NoiseAhead*>(c);
          Rng r(self.from_);
          self.draw_into_ahead(r);
          self.to_ = r.state();
          self.ready_ = true;
        },
        this);
  }

 private:
  void finish() {
    if (running_) wait_background();
    running_ = false;
  }
  // the in-place order, into mat(0) .. mat(n_mats - 1)
  template <class Mat>
  void fill(Rng& rng, Mat mat) const {
    const Index rows = ahead_[0].rows(), cols = ahead_[0].cols();
    for (Index j = 0; j < cols; ++j)
      for (Index i = 0; i < rows; ++i)
        for (size_t m = 0; m < ahead_.size(); ++m) mat(m)(i, j) = static_cast<S>(rng.normal());
  }
  void draw(Rng& rng, Matrix<S>* const* out) const {
    fill(rng, [out](size_t m) -> Matrix<S>& { return *out[m]; });
  }
  void draw_into_ahead(Rng& rng) {
    fill(rng, [this](size_t m) -> Matrix<S>& { return ahead_[m]; });
  }

  std::vector<Matrix<S>> ahead_;
  RngState from_, to_;
  bool ready_ = false;    // ahead_ holds the draw from from_ (written by the job, read after finish)
  bool running_ = false;  // a background draw was started and not yet waited for
};

}  // namespace curio::nn
