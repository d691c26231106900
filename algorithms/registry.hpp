#pragma once
// The algorithms curio knows, as one explicit list (registry.cpp). Each algorithm's file declares
// its single entry: name, one-line description, its configuration keys (with defaults, ranges and
// documentation), its factory and the FLOP count `curio bench update` reports. make_agent, the
// configuration schema, the help texts, the --algo choices and the benchmarks read this list;
// nothing else names an algorithm.
//
// Why a list and not self-registering statics: curio's modules are static libraries, and a
// linker drops an object file nothing refers to, with its static registrar (the reason the task
// registry is an explicit list too). One line per algorithm in registry.cpp is the price.
#include <functional>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "algorithms/agent.hpp"

namespace curio {

struct AlgorithmEntry {
  std::string name;         // the --algo value, e.g. "sac"
  std::string description;  // one line for help texts
  // every key the factory reads besides AgentConfig's common fields; shared sections (the SAC
  // keys of sac-bonus and oac, the intrinsic model's keys) are listed by each user and must be
  // declared identically
  std::vector<ConfigKey> keys;
  std::function<std::unique_ptr<Agent>(const AgentConfig&, const TaskInfo&, std::uint64_t seed)> make;
  // dense-product FLOPs of one update (2 m k n per product), averaged over delayed actor steps
  std::function<double(const AgentConfig&, const TaskInfo&)> update_flops;
};

// the registered algorithms, in registry order
const std::vector<const AlgorithmEntry*>& algorithms();
// the entry for a name; unknown names throw curio::Error listing the known ones
const AlgorithmEntry& find_algorithm(std::string_view name);
std::vector<std::string> algorithm_names();
// "sac | td3 | ..." for help texts
std::string algorithm_choices_text();
// every algorithm key once, in registry order (checked: a key declared twice is declared alike)
const std::vector<ConfigKey>& algorithm_keys();

}  // namespace curio
