// Zero heap allocation after warm-up in every registered agent's act() (exploring and
// deterministic), observe() and update(), on 1 and 2 kernel threads. The C allocator is
// interposed and counted (operator new, Eigen and the thread pools all end in it).
#include <doctest/doctest.h>

#include <cstdint>
#include <string>
#include <vector>

#include "algorithms/registry.hpp"
#include "engine/nn/threads.hpp"

#include "support/counting_malloc.hpp"

using namespace curio;
using curio::test::count_allocations;

TEST_CASE("act, observe and update of every agent allocate nothing after warm-up (HalfCheetah shapes)") {
  TaskInfo task;
  task.id = "test";
  task.obs_dim = 17;
  task.act_dim = 6;
  task.act_low.assign(6, -1.f);
  task.act_high.assign(6, 1.f);
  for (int n_threads : {1, 2}) {
    nn::set_threads(n_threads);
    for (const AlgorithmEntry* e : algorithms())
    for (const char* variant : {"", "cae.mixing=episode", "cae.kl=sample"}) {
      if (*variant && std::string(e->name) != "cae-sac") continue;
      CAPTURE(e->name);
      CAPTURE(variant);
      CAPTURE(n_threads);
      AgentConfig c;
      c.algo = e->name;
      if (std::string(variant) == "cae.mixing=episode") c.settings.set("cae.mixing", std::string("episode"));
      if (std::string(variant) == "cae.kl=sample") c.settings.set("cae.kl", std::string("sample"));
      c.hidden = {64, 64};
      c.batch_size = 64;
      auto agent = e->make(c, task, 1);
      MiniBatch b;
      b.resize(c.batch_size, task.obs_dim, task.act_dim);
      Rng rng(2, StreamPurpose::kLearner, 0);
      for (float& x : b.obs) x = static_cast<float>(rng.normal());
      for (float& x : b.next_obs) x = static_cast<float>(rng.normal());
      for (float& x : b.action) x = static_cast<float>(rng.uniform(-1, 1));
      std::vector<float> obs(b.obs.begin(), b.obs.begin() + 4 * task.obs_dim), out(4 * 6);
      std::vector<std::int64_t> episode{0, 1, 2, 3};
      std::vector<std::uint8_t> source(4);
      const auto round = [&] {
        agent->act(obs, 4, true, rng, out);
        agent->act_training(obs, 4, rng, out, ActStep{episode, source});
        for (auto& k : episode) ++k;
        agent->act(obs, 4, false, rng, out);
        agent->observe(obs, 4);
        agent->update(b, rng);
      };
      for (int k = 0; k < 3; ++k) round();  // warm-up: acting buffers, thread pools
      CHECK(count_allocations([&] {
              for (int k = 0; k < 5; ++k) round();
            }) == 0);
    }
  }
  nn::set_threads(1);
}
