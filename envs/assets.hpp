#pragma once
// MJCF text of each MuJoCo task, embedded at build time from envs/assets/<name>.xml
#include <string_view>

namespace curio::assets {
std::string_view half_cheetah_xml();
std::string_view hopper_xml();
std::string_view walker2d_xml();
std::string_view ant_xml();
std::string_view humanoid_xml();
std::string_view inverted_pendulum_xml();
std::string_view inverted_double_pendulum_xml();
std::string_view reacher_xml();
std::string_view swimmer_xml();
std::string_view pusher_xml();
// the DeepMind Control Suite domains
std::string_view dmc_pendulum_xml();
std::string_view dmc_cartpole_xml();
std::string_view dmc_acrobot_xml();
std::string_view dmc_ball_in_cup_xml();
std::string_view dmc_reacher_xml();
}  // namespace curio::assets
