#include "io/cli/commands.hpp"

#include <CLI/CLI.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "engine/env_pool.hpp"
#include "engine/error.hpp"
#include "envs/registry.hpp"
#include "io/files/csv.hpp"

namespace curio {
namespace {

struct EnvsOptions {
  bool params = false;
};

void run_envs(const EnvsOptions& o) {
  std::printf("%-28s %7s %7s %-22s %9s %8s\n", "env", "obs_dim", "act_dim", "action bounds", "max_steps", "dt");
  for (const auto& e : task_registry()) {
    const auto task = e.make(e.defaults());
    const TaskInfo& ti = task->info();
    bool uniform = true;
    for (int j = 0; j < ti.act_dim; ++j)
      uniform = uniform && ti.act_low[j] == ti.act_low[0] && ti.act_high[j] == ti.act_high[0];
    char bounds[64];
    std::snprintf(bounds, sizeof(bounds), "[%g, %g]%s", ti.act_low[0], ti.act_high[0], uniform ? "" : " (varies)");
    std::printf("%-28s %7d %7d %-22s %9d %8g\n", ti.id.c_str(), ti.obs_dim, ti.act_dim, bounds, ti.max_episode_steps,
                ti.dt);
    if (o.params) {
      for (const auto& p : task->params().defs())
        std::printf("    %-44s %-10g [%g, %g]  %s\n", p.name.c_str(), p.value, p.lo, p.hi, p.doc.c_str());
    }
  }
}

struct RolloutOptions {
  std::string env;
  std::string actions;
  std::uint64_t seed = 0;
  double reset_noise = -1;  // < 0: the task's default
  std::vector<std::string> params;
  std::vector<double> qpos, qvel;  // empty: the reset's
};

// replace the env's qpos / qvel after its reset (then mj_forward, as dm_control's and EnvPool's
// alignment tests do: EnvPool::load_slot)
void set_start_state(EnvPool& pool, const RolloutOptions& o) {
  if (o.qpos.empty() && o.qvel.empty()) return;
  const TaskInfo& ti = pool.info();
  const mjModel* m = pool.task().model();
  if (!m) throw Error("--qpos / --qvel: " + ti.id + " is not a MuJoCo task (it has no qpos or qvel)");
  const auto check = [&](const std::vector<double>& v, const char* what, int n) {
    if (v.empty()) return;
    if (static_cast<int>(v.size()) != n)
      throw Error(std::string(what) + " has " + std::to_string(v.size()) + " values; " + ti.id + " has " +
                  std::string(what + 2) + " of size " + std::to_string(n));
    for (size_t i = 0; i < v.size(); ++i)
      if (!std::isfinite(v[i]))
        throw Error(std::string(what) + ": value " + std::to_string(i) + " is not finite (" + std::to_string(v[i]) + ")");
  };
  check(o.qpos, "--qpos", m->nq);
  check(o.qvel, "--qvel", m->nv);
  SlotRecord r = pool.save_slot(0);
  size_t offset = 0;
  for (const auto& [field, size] : mj_state_layout(m)) {
    const std::vector<double>* v = field == "qpos" ? &o.qpos : field == "qvel" ? &o.qvel : nullptr;
    if (v && !v->empty()) std::copy(v->begin(), v->end(), r.mj_state.begin() + static_cast<std::ptrdiff_t>(offset));
    offset += static_cast<size_t>(size);
  }
  pool.load_slot(0, r);
}

void run_rollout(const RolloutOptions& o) {
  std::vector<std::string> overrides = o.params;
  if (o.reset_noise >= 0) overrides.push_back("reset_noise_scale=" + std::to_string(o.reset_noise));
  auto task = make_task(o.env, overrides);
  const TaskInfo& ti = task->info();
  const std::vector<float> actions = read_numeric_csv(o.actions, ti.act_dim, "actions");
  EnvPool pool(task, {.n_env = 1, .n_threads = 1, .seed = o.seed});
  pool.reset();
  set_start_state(pool, o);
  // header
  std::string out = "step,reward,terminated,truncated";
  for (int j = 0; j < ti.obs_dim; ++j) out += ",obs" + std::to_string(j);
  std::puts(out.c_str());
  const size_t n_steps = actions.size() / static_cast<size_t>(ti.act_dim);
  char cell[32];
  for (size_t t = 0; t < n_steps; ++t) {
    const Batch& b = pool.step({actions.data() + t * ti.act_dim, static_cast<size_t>(ti.act_dim)});
    const bool done = b.done(0);
    // the observation after this step: for a finished episode, the pre-reset one
    const auto obs = done ? b.final_obs_row(0) : b.obs_row(0);
    out = std::to_string(t);
    std::snprintf(cell, sizeof(cell), ",%.9g", b.reward[0]);
    out += cell;
    out += b.terminated[0] ? ",1" : ",0";
    out += b.truncated[0] ? ",1" : ",0";
    for (float v : obs) {
      std::snprintf(cell, sizeof(cell), ",%.9g", v);
      out += cell;
    }
    std::puts(out.c_str());
    if (b.unstable[0]) std::fprintf(stderr, "curio rollout: step %zu was numerically unstable; the env was reset\n", t);
    if (done) break;
  }
}

}  // namespace

void add_io_commands(CLI::App& app) {
  auto envs_opt = std::make_shared<EnvsOptions>();
  auto* envs = app.add_subcommand("envs", "list the tasks with dimensions, action bounds and time limits");
  envs->add_flag("--params", envs_opt->params, "also list each task's parameters (defaults, ranges, meaning)");
  envs->callback([envs_opt] { run_envs(*envs_opt); });

  auto ro = std::make_shared<RolloutOptions>();
  auto* rollout = app.add_subcommand("rollout", "step one env with actions from a CSV file; CSV of steps on stdout");
  rollout->add_option("--env", ro->env, "task id, e.g. HalfCheetah-v4 (see `curio envs`)")->required();
  rollout->add_option("--actions", ro->actions, "CSV file: one row per step, act_dim numbers, no header")->required();
  rollout->add_option("--seed", ro->seed, "seed of the env's reset stream")->capture_default_str();
  rollout->add_option("--reset-noise", ro->reset_noise,
                      "reset_noise_scale; 0 starts from the deterministic centre of the initial-state distribution")
      ->check(CLI::Range(0.0, 1e6));
  rollout->add_option("--param", ro->params, "task parameter override name=value (repeatable; see `curio envs --params`)");
  rollout->add_option("--qpos", ro->qpos, "start from this qpos (nq comma-separated numbers) instead of the reset's")
      ->delimiter(',');
  rollout->add_option("--qvel", ro->qvel, "start from this qvel (nv comma-separated numbers) instead of the reset's")
      ->delimiter(',');
  rollout->callback([ro] { run_rollout(*ro); });
}

}  // namespace curio
