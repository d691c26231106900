// Slow learning checks (label `slow`, not run by default): SAC, sac-bonus and OAC with their
// default configurations solve Pendulum-v1 within 10k env steps for three seeds (the extra
// exploration must not break a dense task); TD3 within 15k.
//   ctest --preset release -L slow      (about a minute per seed on one core)
#include <doctest/doctest.h>

#include <string>

#include "algorithms/trainer.hpp"
#include "envs/registry.hpp"

using namespace curio;

namespace {
void solves_pendulum(const std::string& algo, std::int64_t steps) {
  for (std::uint64_t seed : {0ull, 1ull, 2ull}) {
    CAPTURE(algo);
    CAPTURE(seed);
    TrainerConfig c;  // the defaults of `curio train` (its schema takes them from here)
    c.seed = seed;
    c.total_steps = steps;
    c.agent.algo = algo;
    Trainer t(c, make_task("Pendulum-v1"));
    while (!t.done()) t.step();
    MESSAGE(algo << " seed " << seed << ": final evaluation " << t.last_eval().mean << " +- " << t.last_eval().std);
    CHECK(t.last_eval().mean >= -250.0);
  }
}
}  // namespace

TEST_CASE("SAC, default settings: Pendulum-v1 final evaluation >= -250 within 10k steps, 3 of 3 seeds") {
  solves_pendulum("sac", 10000);
}

TEST_CASE("sac-bonus and OAC, default settings: Pendulum-v1 >= -250 within 10k steps, 3 of 3 seeds") {
  solves_pendulum("sac-bonus", 10000);
  solves_pendulum("oac", 10000);
}

TEST_CASE("TD3, default settings: Pendulum-v1 >= -250 within 15k steps, 3 of 3 seeds") { solves_pendulum("td3", 15000); }
