#pragma once
// Gymnasium versions of the MuJoCo tasks (docs/tasks.md §1.8). A v5 task is its v4 task with the
// differences expressed once, in the same file: the task class takes a GymVersion, its parameter
// table adds the v5 parameters, and a v5 model that differs from the v4 one (Walker2d, Pusher) is
// derived from curio's v4 MJCF text by named edits. What every v5 task shares is here.
#include <mujoco/mujoco.h>

#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "engine/error.hpp"
#include "engine/params.hpp"

namespace curio {

enum class GymVersion { kV4 = 4, kV5 = 5 };

// the Gymnasium id, e.g. gym_id("Hopper", kV5) = "Hopper-v5"
inline std::string gym_id(std::string_view name, GymVersion v) {
  return std::string(name) + (v == GymVersion::kV5 ? "-v5" : "-v4");
}

// v5's `frame_skip` constructor argument (v4 hard-codes the same value), first in the table as in
// Gymnasium's signatures; v4 tables have no such entry
inline void add_frame_skip_param(std::vector<ParamDef>& defs, int v4_value) {
  defs.insert(defs.begin(), ParamDef{"frame_skip", static_cast<double>(v4_value), 1, 1000,
                                     "physics steps per env step (dt = timestep x frame_skip)", ParamKind::kInteger});
}

// the frame skip a task runs with: the parameter where the table has one (v5), else v4's value
inline int frame_skip_of(const ParamSet& p, int v4_value) {
  return p.has("frame_skip") ? static_cast<int>(p.get("frame_skip")) : v4_value;
}

// whether d holds a state right after a reset. Gymnasium's reset clears all of mjData
// (mj_resetData) and its mj_forward does not compute cfrc_ext, so its reset observation shows zero
// contact forces; curio's reset (mj_reset_state) leaves the previous episode's last cfrc_ext in
// place. Only a reset state has time 0 (every step advances it), so the v5 tasks that observe
// cfrc_ext (Ant, Humanoid) observe 0 there (docs/tasks.md §1.8).
inline bool at_reset(const mjData* d) { return d->time == 0.0; }

// `xml` with each edit's `from` text replaced by its `to` text; every `from` must occur exactly
// once, so an edit that no longer matches the v4 file fails loudly instead of silently deriving
// the v4 model (`what` names the derived model in the error)
using XmlEdit = std::pair<std::string_view, std::string_view>;  // (from, to)
inline std::string edit_xml(std::string_view xml, const std::vector<XmlEdit>& edits, std::string_view what) {
  std::string out(xml);
  for (const auto& [from, to] : edits) {
    const auto at = out.find(from);
    if (at == std::string::npos || out.find(from, at + 1) != std::string::npos)
      throw Error(std::string(what) + ": the edit of '" + std::string(from) + "' does not match exactly once");
    out.replace(at, from.size(), to);
  }
  return out;
}

}  // namespace curio
