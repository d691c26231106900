#pragma once
// Internal to io/files/checkpoint*.cpp: the parts of a checkpoint around its /state
// (checkpoint_state.hpp declares that) — typed scalar writes and checked reads, the agent's
// tensors under the file's names, the probe and the learning curves.
#include <cmath>
#include <cstdint>
#include <span>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "algorithms/agent.hpp"
#include "algorithms/trainer.hpp"
#include "engine/env_pool.hpp"
#include "engine/error.hpp"
#include "engine/replay.hpp"
#include "io/files/hdf5.hpp"

namespace curio::ckpt {

using h5::Shape;
using h5::Size;

inline constexpr int kProbeRows = 8;

inline Size sz(std::int64_t v) { return static_cast<Size>(v); }

void put_f64(h5::Location& f, const std::string& path, double v);
std::int64_t get_i64(const h5::Location& f, const std::string& path);
double get_f64(const h5::Location& f, const std::string& path);

// one tensor of the agent as the file names it: column-major (rows x cols) in memory, row-major
// (rows, cols) in the file, or 1-D (rows,) when cols == 1
struct AgentTensor {
  std::string path;  // below /state/agent
  float* data;
  std::int64_t rows, cols;
};

// the agent's state as the file holds it: tensors (Adam's flat moment vectors split per tensor of
// their network under torch's names: <net>_adam/m -> <net>_adam/exp_avg/<tensor>, v ->
// exp_avg_sq), int64 counters, RNG streams and double statistics
struct AgentStateRefs {
  std::vector<AgentTensor> tensors;
  std::vector<std::pair<std::string, std::int64_t*>> counters;
  std::vector<std::pair<std::string, RngState*>> rngs;
  std::vector<std::tuple<std::string, double*, std::int64_t>> stats;
};

// the agent's visited state under the file's names
AgentStateRefs agent_state(Agent& agent);
Shape tensor_shape(const AgentTensor& t);

// the probe's fixed observations (kProbeRows x obs_dim)
std::vector<float> probe_obs(int obs_dim);
// the actions of every policy the agent acts with on the probe observations: the deterministic
// target policy, then the exploring one (SAC's sample, TD3's noise, OAC's shift, ...) with noise
// from a fixed stream; a restored agent must reproduce both bit for bit
std::vector<float> probe_action(Agent& agent, const std::vector<float>& obs, int act_dim, bool explore);

// /curves: global_step, one dataset per metric, the visitation grids
void write_curves(h5::Location& f, const std::vector<LogRow>& rows);
std::vector<LogRow> read_curves_rows(const h5::File& f);

}  // namespace curio::ckpt
