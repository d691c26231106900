#include "engine/task.hpp"

#include <algorithm>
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

int MjTask::geom_id(const char* name) const {
  const int id = mj_name2id(model(), mjOBJ_GEOM, name);
  if (id < 0) throw Error(info_.id + ": model has no geom '" + name + "'");
  return id;
}

int MjTask::site_id(const char* name) const {
  const int id = mj_name2id(model(), mjOBJ_SITE, name);
  if (id < 0) throw Error(info_.id + ": model has no site '" + name + "'");
  return id;
}

void MjTask::reset_model(mjData* d, Rng& rng) const {
  if (reset_noise_ == ResetNoise::kNone) return;
  const mjModel* m = model();
  const double s = reset_noise_scale();
  for (int i = 0; i < m->nq; ++i) d->qpos[i] += rng.uniform(-s, s);
  if (reset_noise_ == ResetNoise::kUniform)
    for (int i = 0; i < m->nv; ++i) d->qvel[i] += rng.uniform(-s, s);
  else
    for (int i = 0; i < m->nv; ++i) d->qvel[i] += s * rng.normal();
}

int MjTask::observe_qpos_qvel(const mjData* d, int qpos_from, float* obs, double clip) const {
  const mjModel* m = model();
  int k = 0;
  for (int i = qpos_from; i < m->nq; ++i) obs[k++] = static_cast<float>(d->qpos[i]);
  if (clip > 0)
    for (int i = 0; i < m->nv; ++i) obs[k++] = static_cast<float>(std::clamp(d->qvel[i], -clip, clip));
  else
    for (int i = 0; i < m->nv; ++i) obs[k++] = static_cast<float>(d->qvel[i]);
  return k;
}

void MjTask::initialize_episode(mjData* d, Rng& rng) const {
  if (reset_noise_scale() != 0.0) reset_model(d, rng);
}

void MjTask::init_slot(Slot& slot) const {
  slot.data = model_->make_data();
  // the split step (step()) finishes the stages of a state computed before it: a slot stepped
  // before its first reset (the asynchronous pool allows that) starts from qpos0's
  if (refresh_kinematics_) mj_forward(model(), slot.data.get());
}

void MjTask::reset(Slot& slot) const {
  const mjModel* m = model();
  mjData* d = slot.data.get();
  // qpos = qpos0, qvel = 0, warnings cleared (equivalent to mj_resetData for the future)
  mj_reset_state(m, d);
  initialize_episode(d, slot.rng);
  mj_forward(m, d);
  record_carry(d, slot.carry);
  for (int i = 0; i < mjNWARNING; ++i) slot.warnings_seen[i] = d->warning[i].number;
}

StepOutcome MjTask::step(Slot& slot, const float* raw) const {
  const mjModel* m = model();
  mjData* d = slot.data.get();
  // the simulation sees the clamped action; MuJoCo would clamp too (every motor is ctrllimited)
  for (int i = 0; i < m->nu; ++i) d->ctrl[i] = slot.act_clamped[i];
  // `before` is the carry at the start of the whole step, for every action-repeat group (the DMC
  // tasks, the only ones that repeat, read no carry)
  const std::array<double, kCarryDim> before = slot.carry;
  const int group = info_.frame_skip / action_repeat_;
  StepOutcome out;
  // frames refreshed at the new qpos (refresh_kinematics_): mj_step leaves xpos, xmat, site_xpos
  // and geom_xpos at the state its last stage started from. As dm_control does, the step is split
  // so that the refresh is the next step's own first half: mj_step1 at the end computes the
  // position and velocity stages at the new state (no stage of them reads ctrl), and the next
  // step finishes from there (mj_step2 for Euler; for RK4 the acceleration stages and the
  // integrator, mj_step's own sequence); a reset's or load's mj_forward counts as an mj_step1. So
  // the trajectory is a plain mj_step loop's and nothing is computed twice.
  for (int r = 0; r < action_repeat_; ++r) {
    if (refresh_kinematics_) {
      if (m->opt.integrator == mjINT_RK4) {
        mj_forwardSkip(m, d, mjSTAGE_VEL, 0);
        mj_checkAcc(m, d);
        mj_RungeKutta(m, d, 4);
      } else {
        mj_step2(m, d);
      }
      for (int k = 1; k < group; ++k) mj_step(m, d);
      mj_step1(m, d);
    } else {
      for (int k = 0; k < group; ++k) mj_step(m, d);
    }
    // contact forces (cfrc_ext) and cacc/cfrc_int are filled only by this call
    if (rne_post_constraint_) mj_rnePostConstraint(m, d);
    const StepOutcome o = reward(d, before, raw);
    out.reward += o.reward;
    if (o.terminated) {
      out.terminated = true;
      break;
    }
  }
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
