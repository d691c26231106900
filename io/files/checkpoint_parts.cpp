// The parts of a checkpoint (checkpoint_parts.hpp): what write_checkpoint and read_checkpoint
// (checkpoint.cpp) assemble.
#include "io/files/checkpoint_parts.hpp"

#include <mujoco/mujoco.h>

#include <algorithm>
#include <map>

#include "engine/mujoco_support.hpp"
#include "engine/nn/eigen.hpp"

namespace curio::ckpt {

// ---- small typed writes and checked reads ---------------------------------------------------

void put_f64(h5::Location& f, const std::string& path, double v) { f.write<double>(path, {&v, 1}, {1}); }

std::int64_t get_i64(const h5::Location& f, const std::string& path) { return f.read<std::int64_t>(path, {1})[0]; }
double get_f64(const h5::Location& f, const std::string& path) { return f.read<double>(path, {1})[0]; }

// ---- the agent's tensors --------------------------------------------------------------------

AgentStateRefs agent_state(Agent& agent) {
  AgentStateRefs refs;
  std::vector<AgentTensor> raw;
  agent.visit({.tensor = [&](const std::string& name, float* d, std::int64_t r, std::int64_t c) { raw.push_back({name, d, r, c}); },
               .counter = [&](const std::string& name, std::int64_t& v) { refs.counters.emplace_back(name, &v); },
               .rng = [&](const std::string& name, RngState& s) { refs.rngs.emplace_back(name, &s); },
               .stats = [&](const std::string& name, double* d, std::int64_t n) { refs.stats.emplace_back(name, d, n); }});
  std::map<std::string, std::vector<const AgentTensor*>> nets;
  for (const auto& t : raw) {
    const auto slash = t.path.find('/');
    if (slash != std::string::npos && t.path.find("_adam/") == std::string::npos)
      nets[t.path.substr(0, t.path.rfind('/'))].push_back(&t);
  }
  std::vector<AgentTensor>& out = refs.tensors;
  for (const auto& t : raw) {
    const auto pos = t.path.find("_adam/");
    const std::string leaf = pos == std::string::npos ? "" : t.path.substr(pos + 6);
    const auto net = pos == std::string::npos ? nets.end() : nets.find(t.path.substr(0, pos));
    if ((leaf == "m" || leaf == "v") && net != nets.end()) {
      const float* base = net->second.front()->data;
      for (const AgentTensor* p : net->second) base = std::min<const float*>(base, p->data);
      // the moments cover the network's parameter vector, alignment padding included (the
      // padding's moments stay zero: its gradient is zero); each tensor maps to its own range
      for (const AgentTensor* p : net->second)
        if (p->data - base + p->rows * p->cols > t.rows * t.cols)
          throw Error("agent state: " + t.path + " (" + std::to_string(t.rows * t.cols) +
                      " values) does not cover tensor " + p->path);
      for (const AgentTensor* p : net->second) {
        const std::string tensor = p->path.substr(p->path.rfind('/') + 1);
        out.push_back({t.path.substr(0, pos) + "_adam/" + (leaf == "m" ? "exp_avg/" : "exp_avg_sq/") + tensor,
                       t.data + (p->data - base), p->rows, p->cols});
      }
    } else {
      out.push_back({leaf == "m" ? t.path.substr(0, pos) + "_adam/exp_avg"
                     : leaf == "v" ? t.path.substr(0, pos) + "_adam/exp_avg_sq"
                                   : t.path,
                     t.data, t.rows, t.cols});
    }
  }
  return refs;
}

Shape tensor_shape(const AgentTensor& t) {
  return t.cols == 1 ? Shape{sz(t.rows)} : Shape{sz(t.rows), sz(t.cols)};
}

// ---- probe ----------------------------------------------------------------------------------

std::vector<float> probe_obs(int obs_dim) {
  Rng r(0x70726f6265ULL, StreamPurpose::kEval, 7);
  std::vector<float> o(static_cast<size_t>(kProbeRows) * obs_dim);
  for (auto& x : o) x = static_cast<float>(r.normal());
  return o;
}

// the actions of every policy the agent acts with on the probe observations: the deterministic
// target policy, then the exploring one (SAC's sample, TD3's noise, OAC's shift, ...) with noise
// from a fixed stream; a restored agent must reproduce both bit for bit
std::vector<float> probe_action(Agent& agent, const std::vector<float>& obs, int act_dim, bool explore) {
  std::vector<float> a(static_cast<size_t>(kProbeRows) * act_dim);
  Rng noise(0x70726f6265ULL, StreamPurpose::kEval, 8);
  agent.act(obs, kProbeRows, explore, noise, a);
  return a;
}

// ---- curves ---------------------------------------------------------------------------------

void write_curves(h5::Location& f, const std::vector<LogRow>& rows) {
  h5::Group g = f.create_group("curves");
  std::vector<std::string> metrics;
  if (!rows.empty())
    for (const auto& [k, v] : rows.front().values) metrics.push_back(k);
  g.write_string_list_attr("metrics", metrics);
  std::vector<std::int64_t> steps;
  for (const auto& r : rows) steps.push_back(r.step);
  f.write<std::int64_t>("curves/global_step", steps, {sz(static_cast<std::int64_t>(rows.size()))});
  for (size_t k = 0; k < metrics.size(); ++k) {
    std::vector<double> v;
    for (const auto& r : rows) {
      if (r.values.size() != metrics.size() || r.values[k].first != metrics[k])
        throw Error("checkpoint: learning-curve rows do not all have the same columns");
      v.push_back(r.values[k].second);
    }
    f.write<double>("curves/" + metrics[k], v, {sz(static_cast<std::int64_t>(rows.size()))});
  }
  // the visitation histogram at each row, when the run keeps one
  if (!rows.empty() && !rows.front().visitation.empty()) {
    const std::size_t cells = rows.front().visitation.size();
    std::vector<std::int64_t> grid;
    grid.reserve(rows.size() * cells);
    for (const auto& r : rows) {
      if (r.visitation.size() != cells) throw Error("checkpoint: learning-curve rows hold visitation grids of unequal size");
      grid.insert(grid.end(), r.visitation.begin(), r.visitation.end());
    }
    f.write<std::int64_t>("curves/visitation", grid, {sz(static_cast<std::int64_t>(rows.size())), sz(static_cast<std::int64_t>(cells))});
  }
}

std::vector<LogRow> read_curves_rows(const h5::File& f) {
  const h5::Group g = f.open_group("curves");
  const auto metrics = g.read_string_list_attr("metrics");
  const auto steps = f.read<std::int64_t>("curves/global_step");
  std::vector<LogRow> rows(steps.size());
  for (size_t i = 0; i < steps.size(); ++i) rows[i].step = steps[i];
  for (const auto& name : metrics) {
    const auto v = f.read<double>("curves/" + name, {sz(static_cast<std::int64_t>(steps.size()))});
    for (size_t i = 0; i < steps.size(); ++i) rows[i].values.emplace_back(name, v[i]);
  }
  if (f.exists("curves/visitation")) {
    const h5::Dataset ds = f.open_dataset("curves/visitation");
    ds.check(h5::Dtype::kInt64, {sz(static_cast<std::int64_t>(steps.size())), h5::kAnyDim});
    const auto grid = ds.read_all<std::int64_t>();
    const std::size_t cells = steps.empty() ? 0 : grid.size() / steps.size();
    for (size_t i = 0; i < steps.size(); ++i)
      rows[i].visitation.assign(grid.begin() + static_cast<std::ptrdiff_t>(i * cells),
                                grid.begin() + static_cast<std::ptrdiff_t>((i + 1) * cells));
  }
  return rows;
}

}  // namespace curio::ckpt
