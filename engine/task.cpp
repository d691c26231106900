#include "engine/task.hpp"

#include <cmath>

#include "engine/error.hpp"

namespace curio {

bool Task::sound(Slot& slot) const {
  for (int i = 0; i < kCarryDim; ++i)
    if (!std::isfinite(slot.carry[i])) return false;
  return true;
}

MjTask::MjTask(std::string id, std::string_view xml, int obs_dim, int frame_skip, int max_episode_steps,
               bool rne_post_constraint)
    : model_(SharedModel::from_xml(id, xml)), rne_post_constraint_(rne_post_constraint) {
  const mjModel* m = model_->get();
  info_.id = std::move(id);
  info_.obs_dim = obs_dim;
  info_.act_dim = m->nu;
  info_.max_episode_steps = max_episode_steps;
  info_.frame_skip = frame_skip;
  info_.dt = m->opt.timestep * frame_skip;
  for (int i = 0; i < m->nu; ++i) {
    info_.act_low.push_back(static_cast<float>(m->actuator_ctrlrange[2 * i]));
    info_.act_high.push_back(static_cast<float>(m->actuator_ctrlrange[2 * i + 1]));
  }
}

int MjTask::body_id(const char* name) const {
  const int id = mj_name2id(model(), mjOBJ_BODY, name);
  if (id < 0) throw Error(info_.id + ": model has no body '" + name + "'");
  return id;
}

int MjTask::site_id(const char* name) const {
  const int id = mj_name2id(model(), mjOBJ_SITE, name);
  if (id < 0) throw Error(info_.id + ": model has no site '" + name + "'");
  return id;
}

void MjTask::init_slot(Slot& slot) const { slot.data = model_->make_data(); }

void MjTask::reset(Slot& slot) const {
  const mjModel* m = model();
  mjData* d = slot.data.get();
  // qpos = qpos0, qvel = 0, warnings cleared (equivalent to mj_resetData for the future)
  mj_reset_state(m, d);
  if (reset_noise_scale() != 0.0) reset_model(d, slot.rng);
  mj_forward(m, d);
  record_carry(d, slot.carry);
  for (int i = 0; i < mjNWARNING; ++i) slot.warnings_seen[i] = d->warning[i].number;
}

StepOutcome MjTask::step(Slot& slot, const float* raw) const {
  const mjModel* m = model();
  mjData* d = slot.data.get();
  // the simulation sees the clamped action; MuJoCo would clamp too (every motor is ctrllimited)
  for (int i = 0; i < m->nu; ++i) d->ctrl[i] = slot.act_clamped[i];
  for (int k = 0; k < info_.frame_skip; ++k) mj_step(m, d);
  // contact forces (cfrc_ext) and cacc/cfrc_int are filled only by this call
  if (rne_post_constraint_) mj_rnePostConstraint(m, d);
  const std::array<double, kCarryDim> before = slot.carry;
  StepOutcome out = reward(d, before, raw);
  record_carry(d, slot.carry);
  return out;
}

bool MjTask::sound(Slot& slot) const {
  const mjModel* m = model();
  const mjData* d = slot.data.get();
  bool ok = true;
  // new MuJoCo warnings (bad qacc, contact/constraint buffer full, ...) mean the step is not sound
  for (int i = 0; i < mjNWARNING; ++i) {
    if (d->warning[i].number != slot.warnings_seen[i]) ok = false;
    slot.warnings_seen[i] = d->warning[i].number;
  }
  for (int i = 0; i < m->nq && ok; ++i) ok = std::isfinite(d->qpos[i]);
  for (int i = 0; i < m->nv && ok; ++i) ok = std::isfinite(d->qvel[i]);
  return ok && Task::sound(slot);
}

}  // namespace curio
