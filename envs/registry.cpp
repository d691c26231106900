#include "envs/registry.hpp"

#include <limits>
#include <sstream>
#include <utility>

#include "engine/error.hpp"

namespace curio {

namespace {

using MeanStd = std::pair<double, double>;

// Tianshou's benchmark curves (thu-ml/tianshou examples/mujoco/benchmark, 10 seeds, gym 0.17 v3
// locomotion and v2 pendulum / reacher tasks, deterministic test of 10 episodes every 5k steps):
// SAC and TD3 at 100k, 300k and 1M steps (docs/tasks.md §1.7)
std::vector<ReferenceReturn> tianshou(MeanStd sac100k, MeanStd sac300k, MeanStd sac1m, MeanStd td3100k, MeanStd td3300k,
                                      MeanStd td31m) {
  const auto r = [](const char* algo, std::int64_t steps, MeanStd v) {
    return ReferenceReturn{"Tianshou", algo, steps, v.first, v.second};
  };
  return {r("SAC", 100000, sac100k), r("SAC", 300000, sac300k), r("SAC", 1000000, sac1m),
          r("TD3", 100000, td3100k), r("TD3", 300000, td3300k), r("TD3", 1000000, td31m)};
}

}  // namespace

const ReferenceReturn* find_reference(const TaskEntry& task, std::string_view source, std::string_view algo,
                                      std::int64_t steps) {
  for (const ReferenceReturn& r : task.references)
    if (r.source == source && r.algo == algo && r.steps == steps) return &r;
  return nullptr;
}

const std::vector<TaskEntry>& task_registry() {
  // reward thresholds: Gymnasium's registrations (none for Walker2d, Humanoid, Pendulum); every v5 id
  // has its v4 id's time limit and threshold. The Tianshou references (gym v3 tasks, §1.7) anchor
  // both versions alike: v3 is no closer to v4 than to v5.
  static const std::vector<TaskEntry> entries = [] {
    constexpr double kNone = std::numeric_limits<double>::quiet_NaN();
    const auto half_cheetah =
        tianshou({6515, 514}, {9059, 1051}, {12122, 1006}, {5336, 376}, {7546, 717}, {10127, 692});
    const auto hopper = tianshou({2613, 991}, {3388, 115}, {3532, 43}, {597, 288}, {1583, 639}, {3133, 772});
    const auto walker2d = tianshou({1305, 795}, {3387, 1182}, {4961, 327}, {483, 174}, {1663, 445}, {3842, 543});
    const auto ant = tianshou({1020, 450}, {3561, 780}, {5714, 369}, {828, 224}, {2836, 523}, {4911, 918});
    const auto humanoid = tianshou({629, 106}, {2045, 1311}, {5416, 214}, {503, 43}, {2311, 776}, {5043, 286});
    const auto inverted_pendulum = tianshou({1000, 0}, {1000, 0}, {1000, 0}, {1000, 0}, {1000, 0}, {1000, 0});
    const auto inverted_double_pendulum =
        tianshou({9354, 4}, {8737, 1866}, {9269, 266}, {9316, 15}, {9051, 776}, {9333, 19});
    const auto reacher =
        tianshou({-4.22, 0.20}, {-3.64, 0.41}, {-3.82, 0.24}, {-4.60, 0.30}, {-3.78, 0.37}, {-3.89, 0.27});
    const auto swimmer = tianshou({39.9, 1.5}, {41.4, 2.0}, {43.6, 1.0}, {44.8, 6.8}, {59.3, 17.2}, {96.2, 33.5});
    return std::vector<TaskEntry>{
        {"HalfCheetah-v4", half_cheetah_params, make_half_cheetah, 4800.0, half_cheetah},
        {"Hopper-v4", hopper_params, make_hopper, 3800.0, hopper},
        {"Walker2d-v4", walker2d_params, make_walker2d, kNone, walker2d},
        {"Ant-v4", ant_params, make_ant, 6000.0, ant},
        {"Humanoid-v4", humanoid_params, make_humanoid, kNone, humanoid},
        {"InvertedPendulum-v4", inverted_pendulum_params, make_inverted_pendulum, 950.0, inverted_pendulum},
        {"InvertedDoublePendulum-v4", inverted_double_pendulum_params, make_inverted_double_pendulum, 9100.0,
         inverted_double_pendulum},
        {"Reacher-v4", reacher_params, make_reacher, -3.75, reacher},
        {"Swimmer-v4", swimmer_params, make_swimmer, 360.0, swimmer},
        {"Pusher-v4", pusher_params, make_pusher, 0.0},
        {"HalfCheetah-v5", half_cheetah_v5_params, make_half_cheetah_v5, 4800.0, half_cheetah},
        {"Hopper-v5", hopper_v5_params, make_hopper_v5, 3800.0, hopper},
        {"Walker2d-v5", walker2d_v5_params, make_walker2d_v5, kNone, walker2d},
        {"Ant-v5", ant_v5_params, make_ant_v5, 6000.0, ant},
        {"Humanoid-v5", humanoid_v5_params, make_humanoid_v5, kNone, humanoid},
        {"InvertedPendulum-v5", inverted_pendulum_v5_params, make_inverted_pendulum_v5, 950.0, inverted_pendulum},
        {"InvertedDoublePendulum-v5", inverted_double_pendulum_v5_params, make_inverted_double_pendulum_v5, 9100.0,
         inverted_double_pendulum},
        {"Reacher-v5", reacher_v5_params, make_reacher_v5, -3.75, reacher},
        {"Swimmer-v5", swimmer_v5_params, make_swimmer_v5, 360.0, swimmer},
        {"Pusher-v5", pusher_v5_params, make_pusher_v5, 0.0},
        {"MountainCarContinuous-v0", mountain_car_params, make_mountain_car, 90.0},
        {"Pendulum-v1", pendulum_params, make_pendulum},
        // the DeepMind Control Suite tasks, EnvPool's ids (no registered thresholds)
        {"PendulumSwingup-v1", dmc_pendulum_swingup_params, make_dmc_pendulum_swingup},
        {"CartpoleSwingup-v1", dmc_cartpole_swingup_params, make_dmc_cartpole_swingup},
        {"CartpoleSwingupSparse-v1", dmc_cartpole_swingup_sparse_params, make_dmc_cartpole_swingup_sparse},
        {"AcrobotSwingup-v1", dmc_acrobot_swingup_params, make_dmc_acrobot_swingup},
        {"AcrobotSwingupSparse-v1", dmc_acrobot_swingup_sparse_params, make_dmc_acrobot_swingup_sparse},
        {"BallInCupCatch-v1", dmc_ball_in_cup_catch_params, make_dmc_ball_in_cup_catch},
        {"ReacherEasy-v1", dmc_reacher_easy_params, make_dmc_reacher_easy},
        {"ReacherHard-v1", dmc_reacher_hard_params, make_dmc_reacher_hard},
    };
  }();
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
