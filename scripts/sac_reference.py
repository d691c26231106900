#!/usr/bin/python3
"""An independent reference of one SAC update (numpy, float64), written from the equations of
CleanRL's sac_continuous_action.py as curio documents them (algorithms/sac/agent.cpp), not from curio's
kernels. It reads a case written by tests/io/sac_reference_test.cpp -- the networks before the
update, a mini-batch and its noise, curio's networks and losses after the update -- repeats the
update and compares:

    /usr/bin/python3 scripts/sac_reference.py case.h5 [--tol 1e-9]

Exit status 0 when every parameter and loss agrees to --tol (relative to the tensor's scale).
"""
import argparse
import sys

import h5py
import numpy as np


def layers(g, net):
    out, k = [], 0
    while f"{net}/W{k}" in g:
        out.append([g[f"{net}/W{k}"][:].astype(np.float64), g[f"{net}/b{k}"][:].astype(np.float64)])
        k += 1
    return out


def forward(net, x):
    """x (B, in); returns output and the activations for backward"""
    acts = [x]
    h = x
    for i, (w, b) in enumerate(net):
        z = h @ w.T + b
        h = np.maximum(z, 0.0) if i + 1 < len(net) else z
        acts.append(h)
    return h, acts


def backward(net, acts, g_out):
    """gradients of the parameters and of the input for d loss / d output g_out (B, out)"""
    grads = [None] * len(net)
    g = g_out
    for i in reversed(range(len(net))):
        w, _ = net[i]
        if i + 1 < len(net):
            g = g * (acts[i + 1] > 0)
        grads[i] = [g.T @ acts[i], g.sum(axis=0)]
        g = g @ w
    return grads, g


class Adam:
    def __init__(self, lr, b1, b2, eps):
        self.lr, self.b1, self.b2, self.eps, self.t, self.m, self.v = lr, b1, b2, eps, 0, None, None

    def step(self, params, grads):
        flat_p = [p for layer in params for p in layer] if isinstance(params[0], list) else params
        flat_g = [g for layer in grads for g in layer] if isinstance(grads[0], list) else grads
        if self.m is None:
            self.m = [np.zeros_like(p) for p in flat_p]
            self.v = [np.zeros_like(p) for p in flat_p]
        self.t += 1
        out = []
        for p, g, m, v in zip(flat_p, flat_g, self.m, self.v):
            m[...] = self.b1 * m + (1 - self.b1) * g
            v[...] = self.b2 * v + (1 - self.b2) * g * g
            step = self.lr / (1 - self.b1 ** self.t)
            out.append(p - step * m / (np.sqrt(v) / np.sqrt(1 - self.b2 ** self.t) + self.eps))
        return out


def unflatten(flat, like):
    out, k = [], 0
    for layer in like:
        out.append(flat[k:k + len(layer)])
        k += len(layer)
    return out


def compare_nets(nets, group, tol, tag=""):
    """the largest relative difference of the reference networks (name -> layers) from curio's in
    group (each tensor against its own scale), and the tensors above tol"""
    worst, bad = 0.0, []
    for name, net in nets.items():
        for k, (r, c) in enumerate(zip(net, layers(group, name))):
            for which, x, y in (("W", r[0], c[0]), ("b", r[1], c[1])):
                e = np.abs(x - y).max() / max(1e-12, np.abs(x).max())
                worst = max(worst, e)
                if e > tol:
                    bad.append(f"{tag}{name}/{which}{k}: {e:.3g}")
    return worst, bad


def compare_values(values, curio, tol, tag=""):
    """the same for scalars: values (name -> reference) against curio (name -> curio's value)"""
    worst, bad = 0.0, []
    for k, v in values.items():
        c = float(curio[k])
        e = abs(v - c) / max(1e-12, abs(v))
        worst = max(worst, e)
        if e > tol:
            bad.append(f"{tag}{k}: reference {v:.12g}, curio {c:.12g}")
    return worst, bad


def polyak(new, old, tau):
    """target <- tau * network + (1 - tau) * target, layer by layer"""
    return [[tau * p + (1 - tau) * t for p, t in zip(lp, lt)] for lp, lt in zip(new, old)]


def report(worst, bad, what):
    """print the largest relative difference; exit 1 naming what differs"""
    print(f"largest relative difference {worst:.3g} over {what}")
    if bad:
        print("differ:", "; ".join(bad))
        sys.exit(1)


def policy(actor, obs, noise, scale, bias, lo=-5.0, hi=2.0):
    out, acts = forward(actor, obs)
    a_dim = scale.size
    mean, raw = out[:, :a_dim], out[:, a_dim:]
    t = np.tanh(raw)
    log_std = lo + 0.5 * (hi - lo) * (t + 1)
    std = np.exp(log_std)
    u = mean + std * noise
    y = np.tanh(u)
    action = y * scale + bias
    log1m = 2 * (np.log(2) - u - np.logaddexp(0, -2 * u))  # log(1 - tanh(u)^2), exact
    log_prob = (-0.5 * noise ** 2 - log_std - 0.5 * np.log(2 * np.pi) - log1m - np.log(scale)).sum(axis=1)
    return dict(out=out, acts=acts, mean=mean, t=t, log_std=log_std, std=std, u=u, y=y, action=action,
                log_prob=log_prob, noise=noise, lo=lo, hi=hi)


def policy_backward(pol, g_action, g_log_prob, scale):
    """d loss / d actor output from d/d action (B, A) and d/d log pi (B,)"""
    y, u, noise, std, t = pol["y"], pol["u"], pol["noise"], pol["std"], pol["t"]
    # log pi = sum(-eps^2/2 - log_std - c - log(1 - tanh^2 u) - log scale), u = mean + std eps (eps fixed)
    d_log1m_du = -2 * y  # d/du log(1 - tanh(u)^2)
    g_u = g_action * scale * (1 - y * y) + g_log_prob[:, None] * (-d_log1m_du)
    g_mean = g_u
    g_log_std = g_u * std * noise + g_log_prob[:, None] * (-1.0)
    g_raw = g_log_std * 0.5 * (pol["hi"] - pol["lo"]) * (1 - t * t)
    return np.concatenate([g_mean, g_raw], axis=1)


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("case")
    p.add_argument("--tol", type=float, default=1e-9)
    a = p.parse_args()
    f = h5py.File(a.case, "r")
    at = f.attrs
    gamma, tau, alpha_lr, q_lr, pi_lr = at["gamma"], at["tau"], at["q_lr"], at["q_lr"], at["policy_lr"]
    entropy_target = at["target_entropy"]
    b1, b2, eps = at["adam_beta1"], at["adam_beta2"], at["adam_eps"]
    scale, bias = f["scale"][:], f["bias"][:]
    g0 = f["before"]
    actor, q1, q2, q1t, q2t = (layers(g0, n) for n in ("actor", "qf1", "qf2", "qf1_target", "qf2_target"))
    log_alpha = float(g0["log_alpha"][()])
    obs, act, rew, nobs, done = (f[k][:].astype(np.float64) for k in ("obs", "actions", "rewards", "next_obs", "dones"))
    noise_next, noise_pi = f["noise_next"][:].astype(np.float64), f["noise_pi"][:].astype(np.float64)
    B = obs.shape[0]
    alpha = np.exp(log_alpha)

    # the soft TD target, from the current actor and the target critics
    nxt = policy(actor, nobs, noise_next, scale, bias)
    q1n, _ = forward(q1t, np.concatenate([nobs, nxt["action"]], axis=1))
    q2n, _ = forward(q2t, np.concatenate([nobs, nxt["action"]], axis=1))
    y = rew + gamma * (1 - done) * (np.minimum(q1n[:, 0], q2n[:, 0]) - alpha * nxt["log_prob"])
    # critics: mean squared TD error, one Adam step each
    losses, new_q = {}, []
    for name, q in (("qf1", q1), ("qf2", q2)):
        out, acts = forward(q, np.concatenate([obs, act], axis=1))
        err = out[:, 0] - y
        losses[name + "_loss"] = float((err ** 2).mean())
        grads, _ = backward(q, acts, (2 * err / B)[:, None])
        opt = Adam(q_lr, b1, b2, eps)
        new_q.append(unflatten(opt.step(q, grads), q))
    q1n_, q2n_ = new_q
    # actor: alpha log pi - min Q (updated critics), reparameterised, one Adam step
    pol = policy(actor, obs, noise_pi, scale, bias)
    x = np.concatenate([obs, pol["action"]], axis=1)
    o1, a1 = forward(q1n_, x)
    o2, a2 = forward(q2n_, x)
    pick1 = o1[:, 0] <= o2[:, 0]
    losses["actor_loss"] = float((alpha * pol["log_prob"] - np.minimum(o1[:, 0], o2[:, 0])).mean())
    g1 = (-pick1.astype(np.float64) / B)[:, None]
    g2 = (-(~pick1).astype(np.float64) / B)[:, None]
    _, gx1 = backward(q1n_, a1, g1)
    _, gx2 = backward(q2n_, a2, g2)
    g_action = (gx1 + gx2)[:, obs.shape[1]:]
    g_out = policy_backward(pol, g_action, np.full(B, alpha / B), scale)
    grads, _ = backward(actor, pol["acts"], g_out)
    new_actor = unflatten(Adam(pi_lr, b1, b2, eps).step(actor, grads), actor)
    # temperature: -alpha (log pi + H), with the actor step's log pi
    g_log_alpha = float((-alpha * (pol["log_prob"] + entropy_target)).mean())
    losses["alpha_loss"] = g_log_alpha
    new_log_alpha = Adam(alpha_lr, b1, b2, eps).step([np.array([log_alpha])], [np.array([g_log_alpha])])[0][0]
    # targets
    new_q1t = polyak(q1n_, q1t, tau)
    new_q2t = polyak(q2n_, q2t, tau)

    # compare with curio
    g1_ = f["after"]
    nets = {"actor": new_actor, "qf1": q1n_, "qf2": q2n_, "qf1_target": new_q1t, "qf2_target": new_q2t}
    worst, bad = compare_nets(nets, g1_, a.tol)
    w, b = compare_values({"log_alpha": new_log_alpha}, {"log_alpha": g1_["log_alpha"][()]}, a.tol)
    worst, bad = max(worst, w), bad + b
    w, b = compare_values(losses, f["metrics"].attrs, a.tol)
    worst, bad = max(worst, w), bad + b
    report(worst, bad, "the 5 networks, log alpha and 4 losses")


if __name__ == "__main__":
    main()
