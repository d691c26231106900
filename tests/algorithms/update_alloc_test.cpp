// Zero heap allocation in full SAC and TD3 updates after the first call, on 1 and 2 threads.
// Two independent proofs: this binary compiles the kernels itself with EIGEN_RUNTIME_NO_MALLOC and
// Eigen's assertions on (any Eigen heap allocation while forbidden aborts, naming the site), and it
// interposes the C allocator (malloc/calloc/realloc/aligned allocs, which operator new, Eigen and
// libgomp all end in) and counts calls.
#include <doctest/doctest.h>

#include <vector>

#include "algorithms/sac/update.hpp"
#include "algorithms/td3/update.hpp"
#include "engine/nn/threads.hpp"

#include "support/counting_malloc.hpp"

using curio::test::g_allocations;
using curio::test::g_counting;

using namespace curio;
using namespace curio::nn;

#ifndef EIGEN_RUNTIME_NO_MALLOC
#error "this test must be built with EIGEN_RUNTIME_NO_MALLOC"
#endif

namespace {

struct Batch {
  Matrix<float> obs, actions, rewards, next_obs, dones, noise_next, noise_pi;
  Batch(int obs_dim, int act_dim, int batch) {
    Rng rng(1, StreamPurpose::kLearner, 0);
    const auto fill = [&](Matrix<float>& m, int rows) {
      m.resize(rows, batch);
      for (Index k = 0; k < m.size(); ++k) m.data()[k] = static_cast<float>(rng.normal());
    };
    fill(obs, obs_dim);
    fill(actions, act_dim);
    actions = actions.cwiseMax(-1.0f).cwiseMin(1.0f);
    fill(rewards, 1);
    fill(next_obs, obs_dim);
    dones = Matrix<float>::Zero(1, batch);
    fill(noise_next, act_dim);
    fill(noise_pi, act_dim);
  }
};

template <class F>
long count_allocations(F&& f) {
  g_allocations = 0;
  Eigen::internal::set_is_malloc_allowed(false);
  g_counting = true;
  f();
  g_counting = false;
  Eigen::internal::set_is_malloc_allowed(true);
  return g_allocations.load();
}

}  // namespace

TEST_CASE("the allocation counter counts") {
  const long n = count_allocations([] {
    auto* probe = new std::vector<int>(10);
    g_counting = false;
    delete probe;
  });
  CHECK(n >= 1);
}

TEST_CASE("SAC and TD3 updates allocate nothing after the first call (HalfCheetah shapes)") {
  for (int n_threads : {1, 2}) {
    for (bool layer_norm : {false, true}) {
      CAPTURE(n_threads);
      CAPTURE(layer_norm);
      set_threads(n_threads);
      SacParams p;
      p.obs_dim = 17;
      p.act_dim = 6;
      p.layer_norm = layer_norm;
      const Batch b(17, 6, p.batch_size);
      const SacBatch<float> sb{view(b.obs), view(b.actions), view(b.rewards), view(b.next_obs), view(b.dones),
                               view(b.noise_next), view(b.noise_pi)};
      SacState<float> st = sac_init<float>(p, 1);
      SacWorkspace<float> ws(p);
      SacMetrics m;
      for (int u = 0; u < 2; ++u) sac_update(p, st, ws, sb, m);  // warm-up: OpenMP team start-up
      CHECK(count_allocations([&] {
              for (int u = 0; u < 5; ++u) sac_update(p, st, ws, sb, m);
            }) == 0);

      Td3Params q;
      q.obs_dim = 17;
      q.act_dim = 6;
      q.layer_norm = layer_norm;
      const Td3Batch<float> tb{view(b.obs), view(b.actions), view(b.rewards), view(b.next_obs), view(b.dones),
                               view(b.noise_next)};
      Td3State<float> tt = td3_init<float>(q, 1);
      Td3Workspace<float> tw(q);
      Td3Metrics tm;
      for (int u = 0; u < 2; ++u) td3_update(q, tt, tw, tb, tm);
      CHECK(count_allocations([&] {
              for (int u = 0; u < 5; ++u) td3_update(q, tt, tw, tb, tm);
            }) == 0);
    }
  }
  set_threads(1);
}

TEST_CASE("one-shard SAC (the two-lane form, noise drawn by the update) allocates nothing (Pendulum shapes)") {
  for (int n_threads : {1, 2}) {
    CAPTURE(n_threads);
    set_threads(n_threads);
    SacParams p;
    p.obs_dim = 3;
    p.act_dim = 1;
    p.hidden = {64, 64};
    p.batch_size = 100;
    p.n_shards = 1;
    const Batch b(3, 1, p.batch_size);
    SacBatch<float> sb{view(b.obs), view(b.actions), view(b.rewards), view(b.next_obs), view(b.dones),
                       view(b.noise_next), view(b.noise_pi)};
    Rng rng(3, StreamPurpose::kLearner, 0);
    sb.noise_rng = &rng;
    SacState<float> st = sac_init<float>(p, 1);
    SacWorkspace<float> ws(p);
    SacMetrics m;
    for (int u = 0; u < 2; ++u) sac_update(p, st, ws, sb, m);  // warm-up: the plan is built once
    CHECK(count_allocations([&] {
            for (int u = 0; u < 5; ++u) sac_update(p, st, ws, sb, m);
          }) == 0);
  }
  set_threads(1);
}
