#pragma once
// Random streams keyed by (seed, purpose, index): xoshiro256++ seeded through SplitMix64.
// Every random draw in curio comes from such a stream, so results depend only on the seed and
// never on the thread count or on scheduling. The state is four words and is serialisable.
#include <array>
#include <cmath>
#include <cstdint>

namespace curio {

// purposes of streams; a stream is keyed by (seed, purpose, index)
enum class StreamPurpose : std::uint64_t {
  kEnvReset = 1,   // env slot i: reset noise, goals
  kEnvSample = 2,  // random actions for env i
  kLearner = 3,    // mini-batch sampling, policy noise
  kInit = 4,       // network initialisation
  kEval = 5,       // evaluation pool
  kEpisode = 6,    // per-episode choices (CAE's policy per episode): index (env slot << 40) + episode id
};

struct RngState {
  std::array<std::uint64_t, 4> s{};
  bool operator==(const RngState&) const = default;
};

class Rng {
 public:
  Rng() : Rng(0, StreamPurpose::kEnvReset, 0) {}
  Rng(std::uint64_t seed, StreamPurpose purpose, std::uint64_t index);
  explicit Rng(const RngState& state) : state_(state) {}

  // raw 64-bit output (xoshiro256++)
  std::uint64_t next() {
    auto& s = state_.s;
    const std::uint64_t result = rotl(s[0] + s[3], 23) + s[0];
    const std::uint64_t t = s[1] << 17;
    s[2] ^= s[0];
    s[3] ^= s[1];
    s[1] ^= s[2];
    s[0] ^= s[3];
    s[2] ^= t;
    s[3] = rotl(s[3], 45);
    return result;
  }

  // uniform in [0, 1) with 53 random bits
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }
  // uniform in [lo, hi)
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  // standard normal (Box-Muller, one value per call, no cached second value: the state stays 4 words)
  double normal() {
    const double u1 = 1.0 - uniform();  // (0, 1]
    const double u2 = uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586 * u2);
  }
  // uniform integer in [0, bound) without modulo bias (Lemire)
  std::uint64_t below(std::uint64_t bound);

  const RngState& state() const { return state_; }
  void set_state(const RngState& s) { state_ = s; }
  // the state in place, for state visitors that read or restore it later (checkpoints)
  RngState& mutable_state() { return state_; }

 private:
  static std::uint64_t rotl(std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
  RngState state_;
};

}  // namespace curio
