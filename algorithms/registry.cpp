#include "algorithms/registry.hpp"

#include "engine/error.hpp"

namespace curio {

// each declared in its algorithm's file
const AlgorithmEntry& sac_algorithm();
const AlgorithmEntry& td3_algorithm();
const AlgorithmEntry& sac_bonus_algorithm();
const AlgorithmEntry& oac_algorithm();
const AlgorithmEntry& cae_sac_algorithm();
const AlgorithmEntry& cae_td3_algorithm();

const std::vector<const AlgorithmEntry*>& algorithms() {
  static const std::vector<const AlgorithmEntry*> list{
      &sac_algorithm(),
      &td3_algorithm(),
      &sac_bonus_algorithm(),
      &oac_algorithm(),
      &cae_sac_algorithm(),
      &cae_td3_algorithm(),
  };
  return list;
}

const AlgorithmEntry& find_algorithm(std::string_view name) {
  for (const AlgorithmEntry* e : algorithms())
    if (e->name == name) return *e;
  std::string known;
  for (const AlgorithmEntry* e : algorithms()) known += " " + e->name;
  throw Error("algorithm '" + std::string(name) + "' is unknown; known:" + known);
}

std::vector<std::string> algorithm_names() {
  std::vector<std::string> names;
  for (const AlgorithmEntry* e : algorithms()) names.push_back(e->name);
  return names;
}

std::string algorithm_choices_text() {
  std::string s;
  for (const AlgorithmEntry* e : algorithms()) s += (s.empty() ? "" : " | ") + e->name;
  return s;
}

const std::vector<ConfigKey>& algorithm_keys() {
  static const std::vector<ConfigKey> keys = [] {
    std::vector<ConfigKey> all;
    for (const AlgorithmEntry* e : algorithms())
      for (const ConfigKey& k : e->keys) {
        bool seen = false;
        for (const ConfigKey& o : all) {
          if (o.name != k.name) continue;
          if (!(o == k)) throw Error("algorithm registry: key " + k.name + " is declared differently by " + e->name);
          seen = true;
        }
        if (!seen) all.push_back(k);
      }
    return all;
  }();
  return keys;
}

AgentConfig::AgentConfig() : settings(algorithm_keys()) {}

std::unique_ptr<Agent> make_agent(const AgentConfig& c, const TaskInfo& task, std::uint64_t seed) {
  return find_algorithm(c.algo).make(c, task, seed);
}

}  // namespace curio
