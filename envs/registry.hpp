#pragma once
// The explicit list of tasks (no self-registering statics: static libraries drop them).
// Adding a task = one file + one line in registry.cpp (a v5 task lives in its v4 task's file).
#include <cstdint>
#include <limits>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "engine/params.hpp"
#include "engine/task.hpp"

namespace curio {

// a published return to compare with (docs/tasks.md §1.7): the mean and std over the source's seeds
// of its deterministic evaluations at `steps` env steps
struct ReferenceReturn {
  std::string_view source;  // e.g. "Tianshou"
  std::string_view algo;    // the published algorithm: "SAC", "TD3"
  std::int64_t steps = 0;
  double mean = 0, std = 0;
};

struct TaskEntry {
  std::string_view id;                                   // Gymnasium's spelling (EnvPool's for DMC)
  ParamSet (*defaults)();                                // the task's documented parameters
  std::shared_ptr<const Task> (*make)(const ParamSet&);  // build with resolved parameters
  // Gymnasium's registered reward_threshold (an episode return that counts as solved); NaN: none
  double reward_threshold = std::numeric_limits<double>::quiet_NaN();
  std::vector<ReferenceReturn> references{};
};

// the reference of `source` for `algo` at exactly `steps`, or null
const ReferenceReturn* find_reference(const TaskEntry& task, std::string_view source, std::string_view algo,
                                      std::int64_t steps);

// every task, in the order `curio envs` lists them
const std::vector<TaskEntry>& task_registry();
// the entry for an id; unknown ids throw curio::Error listing the known ones
const TaskEntry& find_task(std::string_view id);
// defaults of a task plus the parameters every task has (max_episode_steps)
ParamSet task_params(std::string_view id);
// build a task; overrides are "name=value" strings, checked against task_params(id)
std::shared_ptr<const Task> make_task(std::string_view id, const std::vector<std::string>& overrides = {});
std::shared_ptr<const Task> make_task(std::string_view id, const ParamSet& params);

// per-task factories (defined in each task's file)
ParamSet pendulum_params();
std::shared_ptr<const Task> make_pendulum(const ParamSet&);
ParamSet mountain_car_params();
std::shared_ptr<const Task> make_mountain_car(const ParamSet&);
ParamSet half_cheetah_params();
std::shared_ptr<const Task> make_half_cheetah(const ParamSet&);
ParamSet hopper_params();
std::shared_ptr<const Task> make_hopper(const ParamSet&);
ParamSet walker2d_params();
std::shared_ptr<const Task> make_walker2d(const ParamSet&);
ParamSet ant_params();
std::shared_ptr<const Task> make_ant(const ParamSet&);
ParamSet humanoid_params();
std::shared_ptr<const Task> make_humanoid(const ParamSet&);
ParamSet inverted_pendulum_params();
std::shared_ptr<const Task> make_inverted_pendulum(const ParamSet&);
ParamSet inverted_double_pendulum_params();
std::shared_ptr<const Task> make_inverted_double_pendulum(const ParamSet&);
ParamSet reacher_params();
std::shared_ptr<const Task> make_reacher(const ParamSet&);
ParamSet swimmer_params();
std::shared_ptr<const Task> make_swimmer(const ParamSet&);
ParamSet pusher_params();
std::shared_ptr<const Task> make_pusher(const ParamSet&);
// the Gymnasium v5 versions, each in its v4 task's file (docs/tasks.md §1.8)
ParamSet half_cheetah_v5_params();
std::shared_ptr<const Task> make_half_cheetah_v5(const ParamSet&);
ParamSet hopper_v5_params();
std::shared_ptr<const Task> make_hopper_v5(const ParamSet&);
ParamSet walker2d_v5_params();
std::shared_ptr<const Task> make_walker2d_v5(const ParamSet&);
ParamSet ant_v5_params();
std::shared_ptr<const Task> make_ant_v5(const ParamSet&);
ParamSet humanoid_v5_params();
std::shared_ptr<const Task> make_humanoid_v5(const ParamSet&);
ParamSet inverted_pendulum_v5_params();
std::shared_ptr<const Task> make_inverted_pendulum_v5(const ParamSet&);
ParamSet inverted_double_pendulum_v5_params();
std::shared_ptr<const Task> make_inverted_double_pendulum_v5(const ParamSet&);
ParamSet reacher_v5_params();
std::shared_ptr<const Task> make_reacher_v5(const ParamSet&);
ParamSet swimmer_v5_params();
std::shared_ptr<const Task> make_swimmer_v5(const ParamSet&);
ParamSet pusher_v5_params();
std::shared_ptr<const Task> make_pusher_v5(const ParamSet&);
// the DeepMind Control Suite tasks, one file per domain (envs/dmc_<domain>.cpp; docs/tasks.md §14)
ParamSet dmc_pendulum_swingup_params();
std::shared_ptr<const Task> make_dmc_pendulum_swingup(const ParamSet&);
ParamSet dmc_cartpole_swingup_params();
std::shared_ptr<const Task> make_dmc_cartpole_swingup(const ParamSet&);
ParamSet dmc_cartpole_swingup_sparse_params();
std::shared_ptr<const Task> make_dmc_cartpole_swingup_sparse(const ParamSet&);
ParamSet dmc_acrobot_swingup_params();
std::shared_ptr<const Task> make_dmc_acrobot_swingup(const ParamSet&);
ParamSet dmc_acrobot_swingup_sparse_params();
std::shared_ptr<const Task> make_dmc_acrobot_swingup_sparse(const ParamSet&);
ParamSet dmc_ball_in_cup_catch_params();
std::shared_ptr<const Task> make_dmc_ball_in_cup_catch(const ParamSet&);
ParamSet dmc_reacher_easy_params();
std::shared_ptr<const Task> make_dmc_reacher_easy(const ParamSet&);
ParamSet dmc_reacher_hard_params();
std::shared_ptr<const Task> make_dmc_reacher_hard(const ParamSet&);

}  // namespace curio
