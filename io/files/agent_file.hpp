#pragma once
// policy.h5: an agent's complete state (networks, targets, Adam moments, temperature, counters)
// written atomically (temp file, fsync, rename) and read back with every shape checked.
// Tensors are stored row-major (rows, cols) under /agent/<name>, so a weight (out, in) reads
// untransposed in h5py; integers are root attributes.
#include <string>

#include "algorithms/agent.hpp"

namespace curio {

void save_agent(Agent& agent, const std::string& path, const std::string& config_text, const std::string& env_id);
// load into an agent built from the same configuration; throws naming the file and the tensor
void load_agent(Agent& agent, const std::string& path, const std::string& env_id);

}  // namespace curio
