#!/usr/bin/python3
"""An independent reference of two consecutive TD3 updates (numpy, float64), written from the
equations of CleanRL's td3_continuous_action.py as curio documents them (algorithms/td3/update.hpp),
not from curio's kernels. The first update steps the critics, the actor and the three target
networks (update 0 of a delay of 2), the second the critics only. It reads a case written by
tests/io/sac_reference_test.cpp -- the networks before, a mini-batch, its smoothing noise, curio's
networks and losses after each update -- repeats both updates and compares:

    /usr/bin/python3 scripts/td3_reference.py case.h5 [--tol 1e-9]

Exit status 0 when every parameter and loss agrees to --tol (relative to the tensor's scale).
"""
import argparse
import os
import sys

import numpy as np
import h5py

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from sac_reference import (Adam, backward, compare_nets, compare_values, forward, layers, polyak, report,  # noqa: E402
                           unflatten)

NETS = ("actor", "actor_target", "qf1", "qf2", "qf1_target", "qf2_target")


def mu(actor, obs, scale, bias):
    out, acts = forward(actor, obs)
    t = np.tanh(out)
    return t * scale + bias, t, acts


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("case")
    p.add_argument("--tol", type=float, default=1e-9)
    a = p.parse_args()
    f = h5py.File(a.case, "r")
    at = f.attrs
    gamma, tau, lr = at["gamma"], at["tau"], at["learning_rate"]
    policy_noise, noise_clip = at["policy_noise"], at["noise_clip"]
    b1, b2, eps = at["adam_beta1"], at["adam_beta2"], at["adam_eps"]
    scale, bias, low, high = (f[k][:] for k in ("scale", "bias", "low", "high"))
    nets = {n: layers(f["before"], n) for n in NETS}
    obs, act, rew, nobs, done = (f[k][:].astype(np.float64) for k in ("obs", "actions", "rewards", "next_obs", "dones"))
    noise = f["noise_next"][:].astype(np.float64)
    B = obs.shape[0]
    opt = {n: Adam(lr, b1, b2, eps) for n in ("actor", "qf1", "qf2")}
    worst, bad = 0.0, []
    for update in (0, 1):
        # target policy smoothing: a' = clip(mu'(s') + clip(sigma eps, -c, c) * scale, low, high)
        smooth = np.clip(policy_noise * noise, -noise_clip, noise_clip) * scale
        a_next = np.clip(mu(nets["actor_target"], nobs, scale, bias)[0] + smooth, low, high)
        x_next = np.concatenate([nobs, a_next], axis=1)
        q1, q2 = forward(nets["qf1_target"], x_next)[0][:, 0], forward(nets["qf2_target"], x_next)[0][:, 0]
        if update == 0 and (np.all(q1 <= q2) or np.all(q2 <= q1)):
            sys.exit("the case is too weak: one target critic is below the other on every sample")
        q_next = np.minimum(q1, q2)
        y = rew + gamma * (1 - done) * q_next
        losses = {}
        for name in ("qf1", "qf2"):
            out, acts = forward(nets[name], np.concatenate([obs, act], axis=1))
            err = out[:, 0] - y
            losses[name + "_loss"] = float((err ** 2).mean())
            grads, _ = backward(nets[name], acts, (2 * err / B)[:, None])
            nets[name] = unflatten(opt[name].step(nets[name], grads), nets[name])
        if update % 2 == 0:  # delayed: the actor and the targets every second update, from the first
            action, t, acts = mu(nets["actor"], obs, scale, bias)
            out, qacts = forward(nets["qf1"], np.concatenate([obs, action], axis=1))
            losses["actor_loss"] = float(-out[:, 0].mean())
            _, gx = backward(nets["qf1"], qacts, np.full((B, 1), -1.0 / B))
            g_out = gx[:, obs.shape[1]:] * scale * (1 - t * t)
            grads, _ = backward(nets["actor"], acts, g_out)
            nets["actor"] = unflatten(opt["actor"].step(nets["actor"], grads), nets["actor"])
            for n in ("actor", "qf1", "qf2"):
                nets[n + "_target"] = polyak(nets[n], nets[n + "_target"], tau)
        for w, b in (compare_nets(nets, f[f"after{update}"], a.tol, f"update {update}: "),
                     compare_values(losses, f[f"metrics{update}"].attrs, a.tol, f"update {update}: ")):
            worst, bad = max(worst, w), bad + b
    report(worst, bad, "the 6 networks and the losses of two updates")


if __name__ == "__main__":
    main()
