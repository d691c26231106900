#include "envs/registry.hpp"

#include <sstream>

#include "engine/error.hpp"

namespace curio {

const std::vector<TaskEntry>& task_registry() {
  // reward thresholds: Gymnasium's registrations (none for Walker2d, Humanoid, Pendulum)
  static const std::vector<TaskEntry> entries = {
      {"HalfCheetah-v4", half_cheetah_params, make_half_cheetah, 4800.0},
      {"Hopper-v4", hopper_params, make_hopper, 3800.0},
      {"Walker2d-v4", walker2d_params, make_walker2d},
      {"Ant-v4", ant_params, make_ant, 6000.0},
      {"Humanoid-v4", humanoid_params, make_humanoid},
      {"InvertedPendulum-v4", inverted_pendulum_params, make_inverted_pendulum, 950.0},
      {"InvertedDoublePendulum-v4", inverted_double_pendulum_params, make_inverted_double_pendulum, 9100.0},
      {"Reacher-v4", reacher_params, make_reacher, -3.75},
      {"Swimmer-v4", swimmer_params, make_swimmer, 360.0},
      {"Pusher-v4", pusher_params, make_pusher, 0.0},
      {"MountainCarContinuous-v0", mountain_car_params, make_mountain_car, 90.0},
      {"Pendulum-v1", pendulum_params, make_pendulum},
  };
  return entries;
}

const TaskEntry& find_task(std::string_view id) {
  for (const auto& e : task_registry())
    if (e.id == id) return e;
  std::ostringstream msg;
  msg << "env '" << id << "' is unknown; known:";
  for (const auto& e : task_registry()) msg << ' ' << e.id;
  throw Error(msg.str());
}

ParamSet task_params(std::string_view id) { return find_task(id).defaults(); }

std::shared_ptr<const Task> make_task(std::string_view id, const ParamSet& params) {
  return find_task(id).make(params);
}

std::shared_ptr<const Task> make_task(std::string_view id, const std::vector<std::string>& overrides) {
  ParamSet p = task_params(id);
  for (const auto& o : overrides) p.set_from_string(o);
  return make_task(id, p);
}

}  // namespace curio
