#include "algorithms/agent.hpp"

#include "engine/error.hpp"

namespace curio {

std::unique_ptr<Agent> make_sac_agent(const AgentConfig& c, const TaskInfo& task, std::uint64_t seed);
std::unique_ptr<Agent> make_td3_agent(const AgentConfig& c, const TaskInfo& task, std::uint64_t seed);

std::unique_ptr<Agent> make_agent(const AgentConfig& c, const TaskInfo& task, std::uint64_t seed) {
  if (c.algo == "sac") return make_sac_agent(c, task, seed);
  if (c.algo == "td3") return make_td3_agent(c, task, seed);
  throw Error("algorithm '" + c.algo + "' is unknown; known: sac td3");
}

}  // namespace curio
