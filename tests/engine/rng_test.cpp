#include <doctest/doctest.h>

#include <cmath>
#include <set>

#include "engine/rng.hpp"

using namespace curio;

TEST_CASE("streams are keyed by (seed, purpose, index) and reproducible") {
  Rng a(7, StreamPurpose::kEnvReset, 3), b(7, StreamPurpose::kEnvReset, 3);
  for (int i = 0; i < 100; ++i) CHECK(a.next() == b.next());
  // different index, purpose or seed: different streams
  std::set<std::uint64_t> firsts;
  for (std::uint64_t seed : {0ull, 1ull})
    for (auto p : {StreamPurpose::kEnvReset, StreamPurpose::kLearner})
      for (std::uint64_t idx : {0ull, 1ull, 2ull}) firsts.insert(Rng(seed, p, idx).next());
  CHECK(firsts.size() == 12);
}

TEST_CASE("state round-trips exactly") {
  Rng a(42, StreamPurpose::kLearner, 0);
  for (int i = 0; i < 10; ++i) a.next();
  Rng b(a.state());
  for (int i = 0; i < 50; ++i) CHECK(a.uniform() == b.uniform());
}

TEST_CASE("uniform and normal have the right moments") {
  Rng r(1, StreamPurpose::kEnvSample, 0);
  const int n = 200000;
  double su = 0, su2 = 0, sn = 0, sn2 = 0;
  double lo = 1, hi = 0;
  for (int i = 0; i < n; ++i) {
    const double u = r.uniform();
    lo = std::min(lo, u);
    hi = std::max(hi, u);
    su += u;
    su2 += u * u;
    const double z = r.normal();
    sn += z;
    sn2 += z * z;
  }
  CHECK(lo >= 0.0);
  CHECK(hi < 1.0);
  CHECK(std::abs(su / n - 0.5) < 0.005);
  CHECK(std::abs(su2 / n - 1.0 / 3.0) < 0.005);
  CHECK(std::abs(sn / n) < 0.01);
  CHECK(std::abs(sn2 / n - 1.0) < 0.01);
}

TEST_CASE("below() is unbiased and in range") {
  Rng r(3, StreamPurpose::kLearner, 0);
  int counts[3] = {0, 0, 0};
  for (int i = 0; i < 30000; ++i) {
    const auto v = r.below(3);
    REQUIRE(v < 3);
    counts[v]++;
  }
  for (int c : counts) CHECK(std::abs(c - 10000) < 400);
}
