// Slow learning checks (label `slow`, not run by default): SAC with the default configuration
// solves Pendulum-v1 within 10k env steps for three seeds.
//   ctest --preset release -L slow      (about a minute per seed on one core)
#include <doctest/doctest.h>

#include "algorithms/trainer.hpp"
#include "envs/registry.hpp"

using namespace curio;

TEST_CASE("SAC, default settings: Pendulum-v1 final evaluation >= -250 within 10k steps, 3 of 3 seeds") {
  for (std::uint64_t seed : {0ull, 1ull, 2ull}) {
    CAPTURE(seed);
    TrainerConfig c;  // the defaults of `curio train` (its schema takes them from here)
    c.env = "Pendulum-v1";
    c.seed = seed;
    c.total_steps = 10000;
    Trainer t(c, make_task("Pendulum-v1"));
    while (!t.done()) t.step();
    MESSAGE("seed " << seed << ": final evaluation " << t.last_eval().mean << " +- " << t.last_eval().std);
    CHECK(t.last_eval().mean >= -250.0);
  }
}
