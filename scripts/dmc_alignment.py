#!/usr/bin/env python3
"""curio's DeepMind Control tasks against dm_control's own code.

For each task: draw starts with dm_control's own reset (dm_control.suite.load(..., flat_observation)),
copy the physics state (qpos, qvel; Reacher's target position), roll a fixed action sequence through
dm_control and through `curio rollout --qpos --qvel [--param target_x/target_y]`, and compare every
step's reward and observation. Prints one JSON line per (task, start) with the largest relative
difference over each horizon and the first step where a value differs by more than --tol (relative,
floored at 1 in magnitude), then a summary line per task.

Needs dm_control from PyPI (its own MuJoCo Python release; state the version beside any figure).
  python scripts/dmc_alignment.py [--curio build/release/curio] [--starts 5] [--steps 1000] [--tol 1e-3]
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile

import numpy as np

# a start inside or beside each task's goal region (qpos, qvel[, Reacher's target xy]), so that the
# sparse rewards are compared where they are not all 0
GOAL_STARTS = {
    "pendulum": ([0.05], [0.0]),
    "cartpole": ([0.0, 0.02], [0.0, 0.0]),
    "acrobot": ([0.02, -0.01], [0.0, 0.0]),
    "ball_in_cup": ([0.0, 0.0, 0.0, 0.35], [0.0, 0.0, 0.0, 0.0]),
    "reacher": ([0.0, 0.0], [0.0, 0.0], (0.23, 0.01)),
}

TASKS = {
    "PendulumSwingup-v1": ("pendulum", "swingup"),
    "CartpoleSwingup-v1": ("cartpole", "swingup"),
    "CartpoleSwingupSparse-v1": ("cartpole", "swingup_sparse"),
    "AcrobotSwingup-v1": ("acrobot", "swingup"),
    "AcrobotSwingupSparse-v1": ("acrobot", "swingup_sparse"),
    "BallInCupCatch-v1": ("ball_in_cup", "catch"),
    "ReacherEasy-v1": ("reacher", "easy"),
    "ReacherHard-v1": ("reacher", "hard"),
}


def curio_rollout(curio, env_id, qpos, qvel, actions, params):
    with tempfile.NamedTemporaryFile("w", suffix=".csv", delete=False) as f:
        for a in actions:
            f.write(",".join(repr(float(x)) for x in a) + "\n")
        path = f.name
    try:
        args = [curio, "rollout", "--env", env_id, "--actions", path,
                "--qpos", ",".join(repr(float(x)) for x in qpos), "--qvel", ",".join(repr(float(x)) for x in qvel)]
        for p in params:
            args += ["--param", p]
        out = subprocess.run(args, check=True, capture_output=True, text=True).stdout.strip().splitlines()
    finally:
        os.unlink(path)
    rows = np.array([[float(c) for c in line.split(",")] for line in out[1:]])
    return rows[:, 1], rows[:, 4:]  # reward, observation


def rel(a, b):
    return np.abs(a - b) / np.maximum(1.0, np.abs(b))


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--curio", default="build/release/curio")
    ap.add_argument("--starts", type=int, default=5)
    ap.add_argument("--steps", type=int, default=1000)
    ap.add_argument("--tol", type=float, default=1e-3)
    ap.add_argument("--tasks", default=",".join(TASKS))
    ap.add_argument("--horizons", default="50,100,200,500,1000")
    a = ap.parse_args()
    import mujoco
    from dm_control import suite
    horizons = [int(h) for h in a.horizons.split(",") if int(h) <= a.steps]
    print(json.dumps({"mujoco_python": mujoco.__version__, "tol": a.tol}), flush=True)
    for env_id in a.tasks.split(","):
        domain, task = TASKS[env_id]
        first_bad = []
        for start in range(a.starts + 1):  # the last one: the goal start
            env = suite.load(domain, task, task_kwargs={"random": 1000 + start},
                             environment_kwargs={"flat_observation": True})
            spec = env.action_spec()
            ts = env.reset()
            phys = env.physics
            goal = start == a.starts
            if goal:
                g = GOAL_STARTS[domain]
                with phys.reset_context():
                    phys.data.qpos[:] = g[0]
                    phys.data.qvel[:] = g[1]
                    if domain == "reacher":
                        phys.named.model.geom_pos["target", :2] = g[2]
            qpos, qvel = phys.data.qpos.copy(), phys.data.qvel.copy()
            params = []
            if domain == "reacher":
                tx, ty = phys.named.model.geom_pos["target", :2]
                params = [f"target_x={float(tx)!r}", f"target_y={float(ty)!r}"]
            rng = np.random.default_rng(start)
            acts = rng.uniform(spec.minimum, spec.maximum, size=(a.steps,) + spec.shape)
            if goal:
                acts *= 0.1  # small pushes: the goal region is kept a while
            rew_d, obs_d = [], []
            for t in range(a.steps):
                ts = env.step(acts[t])
                rew_d.append(ts.reward)
                obs_d.append(np.asarray(ts.observation["observations"], dtype=np.float64))
                if ts.last():
                    break
            rew_d, obs_d = np.array(rew_d), np.array(obs_d)
            rew_c, obs_c = curio_rollout(a.curio, env_id, qpos, qvel, acts[: len(rew_d)], params)
            n = min(len(rew_c), len(rew_d))
            err = np.maximum(rel(rew_c[:n], rew_d[:n]), rel(obs_c[:n], obs_d[:n]).max(axis=1))
            bad = np.nonzero(err > a.tol)[0]
            fb = int(bad[0]) if len(bad) else n
            first_bad.append(fb)
            line = {"env": env_id, "start": "goal" if goal else start, "steps": n, "first_step_over_tol": fb,
                    "reward_sum_dm_control": float(rew_d[:n].sum()), "reward_sum_curio": float(rew_c[:n].sum())}
            for h in horizons:
                line[f"max_rel_{h}"] = float(err[:h].max())
            print(json.dumps(line), flush=True)
        print(json.dumps({"env": env_id, "summary": True, "first_step_over_tol": first_bad,
                          "min_first_step_over_tol": min(first_bad)}), flush=True)


if __name__ == "__main__":
    sys.exit(main())
