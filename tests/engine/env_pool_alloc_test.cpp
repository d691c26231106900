// Zero heap allocation in EnvPool::step after construction, proven by interposing the C allocator
// (malloc/calloc/realloc/free, which operator new, TBB and MuJoCo all end in) and MuJoCo's own hook.
#include <doctest/doctest.h>

#include <cstdint>
#include <vector>

#include "engine/env_pool.hpp"
#include "envs/registry.hpp"

#include "support/counting_malloc.hpp"

using curio::test::g_allocations;
using curio::test::g_counting;

using namespace curio;

TEST_CASE("EnvPool::step allocates nothing after construction") {
  for (const char* id : {"HalfCheetah-v4", "Pendulum-v1", "MountainCarContinuous-v0"}) {
    CAPTURE(id);
    auto task = make_task(id, {"max_episode_steps=20"});  // resets happen inside the counted window
    const TaskInfo& ti = task->info();
    EnvPool pool(task, {.n_env = 8, .n_threads = 2, .seed = 1});
    std::vector<float> a(static_cast<size_t>(8) * ti.act_dim, 0.3f);
    pool.reset();
    for (int i = 0; i < 5; ++i) pool.step(a);  // warm-up: TBB worker start-up
    REQUIRE(curio::test::counted_probe() >= 1);  // the counter itself works

    g_allocations = 0;
    g_counting = true;
    for (int i = 0; i < 200; ++i) pool.step(a);
    g_counting = false;
    CHECK(g_allocations.load() == 0);
  }
}

TEST_CASE("the asynchronous pool's send and recv allocate nothing after construction") {
  for (const char* id : {"Hopper-v4", "Pendulum-v1"}) {
    CAPTURE(id);
    auto task = make_task(id, {"max_episode_steps=20"});
    const TaskInfo& ti = task->info();
    EnvPool pool(task, {.n_env = 8, .n_threads = 2, .seed = 1, .batch_size = 3});
    std::vector<float> a(static_cast<size_t>(3) * ti.act_dim, 0.3f);
    std::vector<std::int32_t> ids(3);
    pool.async_reset();
    const auto round = [&] {
      const Batch& b = pool.recv();
      for (int r = 0; r < 3; ++r) ids[r] = b.env_id[r];
      pool.send(a, ids);
    };
    for (int i = 0; i < 20; ++i) round();  // warm-up: the workers are running
    g_allocations = 0;
    g_counting = true;
    for (int i = 0; i < 300; ++i) round();
    g_counting = false;
    CHECK(g_allocations.load() == 0);
  }
}
