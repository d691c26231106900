// The contract every registered task keeps, checked for each entry of the registry: a task added
// to envs/registry.cpp is checked here without a line of its own. The per-task files keep what is
// specific to a task (its model's facts, its equations, its reset distribution, its limits).
//   dimensions and bounds; the reset / step contract (finite values, the same-step auto-reset with
//   the true final observation, episode returns and lengths, the time limit a truncation);
//   reset_noise_scale = 0 makes every start the same; the state record is complete (save, step,
//   restore, step: the same results); 1 and 2 threads give the same batches.
#include <doctest/doctest.h>

#include <cmath>
#include <string>
#include <vector>

#include "engine/env_pool.hpp"
#include "envs/registry.hpp"
#include "envs/task_checks.hpp"

using namespace curio;
using namespace curio::test;

namespace {

// the task's own parameters that would end an episode before its time limit on random actions
std::vector<std::string> no_early_end(const TaskEntry& e, int limit) {
  std::vector<std::string> o{"max_episode_steps=" + std::to_string(limit)};
  if (e.defaults().has("terminate_when_unhealthy")) o.push_back("terminate_when_unhealthy=0");
  return o;
}

bool all_finite(std::span<const float> x) {
  for (float v : x)
    if (!std::isfinite(v)) return false;
  return true;
}

void check_dimensions(const Task& task, const std::string& id) {
  const TaskInfo& ti = task.info();
  CHECK(ti.id == id);
  CHECK(ti.obs_dim > 0);
  CHECK(ti.act_dim > 0);
  REQUIRE(ti.act_low.size() == static_cast<size_t>(ti.act_dim));
  REQUIRE(ti.act_high.size() == static_cast<size_t>(ti.act_dim));
  for (int j = 0; j < ti.act_dim; ++j) {
    CHECK(std::isfinite(ti.act_low[j]));
    CHECK(std::isfinite(ti.act_high[j]));
    CHECK(ti.act_low[j] < ti.act_high[j]);
  }
  CHECK(ti.dt > 0);
  CHECK(ti.frame_skip >= 1);
  CHECK(ti.max_episode_steps > 0);
  if (const mjModel* m = task.model()) {  // a MuJoCo task: one actuator per action, its ctrlrange the bounds
    CHECK(m->nu == ti.act_dim);
    for (int j = 0; j < m->nu && j < ti.act_dim; ++j) {
      CHECK(m->actuator_ctrlrange[2 * j] == doctest::Approx(ti.act_low[j]));
      CHECK(m->actuator_ctrlrange[2 * j + 1] == doctest::Approx(ti.act_high[j]));
    }
  }
}

// random actions over several episodes of `limit` steps: every value finite, every episode ends by
// termination or at exactly the limit as a truncation, its return the sum of its rewards, the
// observation after a done row the next episode's first
void check_step_contract(const TaskEntry& e, int limit) {
  const auto task = make_task(e.id, no_early_end(e, limit));
  const TaskInfo& ti = task->info();
  const int n_env = 3, n_steps = 4 * limit;
  EnvPool pool(task, {.n_env = n_env, .n_threads = 1, .seed = 5});
  const Batch& first = pool.reset();
  CHECK(all_finite(first.obs));
  const auto acts = random_actions(ti, n_env * n_steps, 9);
  std::vector<double> ret(n_env, 0.0);
  std::vector<int> len(n_env, 0), episodes(n_env, 0);
  const size_t width = static_cast<size_t>(n_env) * ti.act_dim;
  for (int t = 0; t < n_steps; ++t) {
    const Batch& b = pool.step({acts.data() + static_cast<size_t>(t) * width, width});
    REQUIRE(all_finite(b.obs));
    for (int i = 0; i < n_env; ++i) {
      REQUIRE(std::isfinite(b.reward[i]));
      ret[i] += b.reward[i];
      ++len[i];
      CHECK_FALSE((b.terminated[i] && b.truncated[i]));
      if (!b.done(i)) {
        REQUIRE(len[i] < limit);  // the limit always ends an episode
        continue;
      }
      CHECK(all_finite(b.final_obs_row(i)));
      CHECK(b.episode_length[i] == len[i]);
      CHECK(b.episode_return[i] == doctest::Approx(ret[i]).epsilon(1e-5));
      if (b.truncated[i]) CHECK(len[i] == limit);  // no step of these short episodes is unstable
      CHECK(b.unstable[i] == 0);
      ret[i] = 0;
      len[i] = 0;
      ++episodes[i];
    }
  }
  for (int i = 0; i < n_env; ++i) CHECK(episodes[i] >= 3);
}

// reset_noise_scale = 0: envs of different seeds start from the same state
void check_centre_is_deterministic(const std::string& id) {
  const auto task = make_task(id, {"reset_noise_scale=0"});
  EnvPool a(task, {.n_env = 2, .n_threads = 1, .seed = 1}), b(task, {.n_env = 1, .n_threads = 1, .seed = 77});
  a.reset();
  b.reset();
  const SlotRecord a0 = a.save_slot(0), a1 = a.save_slot(1), b0 = b.save_slot(0);
  CHECK(a0.mj_state == a1.mj_state);
  CHECK(a0.mj_state == b0.mj_state);
  CHECK(a0.carry == a1.carry);
  CHECK(a0.carry == b0.carry);
}

}  // namespace

TEST_CASE("conformance: every registered task keeps the task contract") {
  int checked = 0;
  for (const TaskEntry& e : task_registry()) {
    const std::string id(e.id);
    CAPTURE(id);
    const auto task = e.make(e.defaults());
    check_dimensions(*task, id);
    check_step_contract(e, 5);
    check_time_limit(id, 5, no_early_end(e, 5));  // zero actions: exactly 5 steps, then truncation
    check_centre_is_deterministic(id);
    // the Gymnasium tasks start at the model's qpos0 with zero velocity plus noise
    if (id.ends_with("-v4") || id.ends_with("-v5")) check_deterministic_centre(id);
    check_state_completeness(id);
    check_threads_independent(id, {"max_episode_steps=9"}, 4, 20);
    ++checked;
  }
  CHECK(checked == static_cast<int>(task_registry().size()));
  MESSAGE(checked << " tasks");
}
