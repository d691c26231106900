// Zero heap allocation in EnvPool::step for every registered task, resets included (a task added to
// the registry is checked here without a line of its own).
#include <doctest/doctest.h>

#include <string>
#include <vector>

#include "engine/env_pool.hpp"
#include "envs/registry.hpp"

#include "support/counting_malloc.hpp"

using curio::test::g_allocations;
using curio::test::g_counting;

using namespace curio;

TEST_CASE("EnvPool::step allocates nothing for any registered task") {
  REQUIRE(curio::test::counted_probe() >= 1);  // the counter itself works
  for (const auto& e : task_registry()) {
    const std::string id(e.id);
    CAPTURE(id);
    auto task = make_task(id, {"max_episode_steps=7"});  // resets happen inside the counted window
    const TaskInfo& ti = task->info();
    EnvPool pool(task, {.n_env = 4, .n_threads = 2, .seed = 1});
    std::vector<float> a(static_cast<size_t>(4) * ti.act_dim);
    for (size_t k = 0; k < a.size(); ++k) a[k] = (k % 2 ? 0.7f : -0.7f) * ti.act_high[k % ti.act_dim];
    pool.reset();
    for (int i = 0; i < 5; ++i) pool.step(a);  // warm-up: TBB worker start-up
    g_allocations = 0;
    g_counting = true;
    for (int i = 0; i < 40; ++i) pool.step(a);
    g_counting = false;
    CHECK(g_allocations.load() == 0);
  }
}
