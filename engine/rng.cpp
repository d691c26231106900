#include "engine/rng.hpp"

namespace curio {
namespace {

__extension__ typedef unsigned __int128 u128;

std::uint64_t splitmix64(std::uint64_t& x) {
  std::uint64_t z = (x += 0x9e3779b97f4a7c15ULL);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

}  // namespace

Rng::Rng(std::uint64_t seed, StreamPurpose purpose, std::uint64_t index) {
  // mix the three key parts so nearby keys give unrelated streams
  std::uint64_t x = seed;
  std::uint64_t h = splitmix64(x);
  x = h ^ (static_cast<std::uint64_t>(purpose) * 0xd1b54a32d192ed03ULL);
  h = splitmix64(x);
  x = h ^ (index * 0x8cb92ba72f3d8dd7ULL + 0x632be59bd9b4e019ULL);
  for (auto& word : state_.s) word = splitmix64(x);
}

std::uint64_t Rng::below(std::uint64_t bound) {
  // Lemire's nearly-divisionless method
  u128 m = static_cast<u128>(next()) * bound;
  auto low = static_cast<std::uint64_t>(m);
  if (low < bound) {
    const std::uint64_t threshold = -bound % bound;
    while (low < threshold) {
      m = static_cast<u128>(next()) * bound;
      low = static_cast<std::uint64_t>(m);
    }
  }
  return static_cast<std::uint64_t>(m >> 64);
}

}  // namespace curio
