#!/usr/bin/python3
"""Same-run baseline for `curio bench update --algo sac`: the same SAC update in PyTorch (Debian's
python3-torch 1.13, which runs on libtorch 1.13), on random data, one JSON line per run.

Needs `apt-get install python3-torch libopenblas0-pthread` (not part of curio's dependencies;
without OpenBLAS, Debian's torch falls back to the reference BLAS and runs ~10x slower).

    /usr/bin/python3 scripts/torch_sac_bench.py [--threads T] [--seconds S] [--obs-dim 17] [--act-dim 6]
                                                [--hidden 256,256] [--batch 256]

One update, as CleanRL's sac_continuous_action.py does it and as curio's sac_update does it: a fresh
sample a' ~ pi(.|s') through both target critics (no gradient), both critics' TD loss with one Adam
step on their joint parameters, the actor through min(Q1, Q2) with an Adam step, the automatic
temperature step, and Polyak averaging of the target critics. Mini-batches and noise come from 8
pre-generated tables that are cycled, as in curio's bench.

Both modes call torch.set_num_threads(T) and compute the target under torch.no_grad(). "tuned" adds
set_to_none gradients, Adam(foreach=True) and no critic weight gradients in the actor step; "stock"
is CleanRL's code as it is.
"""
import argparse
import json
import time

import torch
from torch import nn


def mlp(sizes):
    layers = []
    for i in range(len(sizes) - 1):
        layers.append(nn.Linear(sizes[i], sizes[i + 1]))
        if i + 2 < len(sizes):
            layers.append(nn.ReLU())
    return nn.Sequential(*layers)


class Actor(nn.Module):
    def __init__(self, obs_dim, act_dim, hidden):
        super().__init__()
        self.net = mlp([obs_dim, *hidden, 2 * act_dim])
        self.act_dim = act_dim

    def sample(self, obs, eps):
        out = self.net(obs)
        mean, raw = out[:, : self.act_dim], out[:, self.act_dim :]
        log_std = -5.0 + 3.5 * (torch.tanh(raw) + 1.0)
        std = log_std.exp()
        u = mean + std * eps
        a = torch.tanh(u)
        log_prob = (-0.5 * eps.pow(2) - log_std - 0.5 * torch.log(torch.tensor(2 * torch.pi))).sum(1)
        log_prob = log_prob - torch.log(1.0 - a.pow(2) + 1e-6).sum(1)
        return a, log_prob


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--seconds", type=float, default=3.0)
    ap.add_argument("--obs-dim", type=int, default=17)
    ap.add_argument("--act-dim", type=int, default=6)
    ap.add_argument("--hidden", default="256,256")
    ap.add_argument("--batch", type=int, default=256)
    ap.add_argument("--mode", choices=["stock", "tuned"], default="tuned")
    o = ap.parse_args()
    torch.set_num_threads(o.threads)
    torch.manual_seed(0)
    hidden = [int(w) for w in o.hidden.split(",")]
    od, ad, bs = o.obs_dim, o.act_dim, o.batch
    actor = Actor(od, ad, hidden)
    qf1, qf2 = mlp([od + ad, *hidden, 1]), mlp([od + ad, *hidden, 1])
    qf1_t, qf2_t = mlp([od + ad, *hidden, 1]), mlp([od + ad, *hidden, 1])
    qf1_t.load_state_dict(qf1.state_dict())
    qf2_t.load_state_dict(qf2.state_dict())
    tuned = o.mode == "tuned"
    kw = {"foreach": True} if tuned else {}
    q_opt = torch.optim.Adam(list(qf1.parameters()) + list(qf2.parameters()), lr=1e-3, **kw)
    a_opt = torch.optim.Adam(actor.parameters(), lr=3e-4, **kw)
    log_alpha = torch.zeros(1, requires_grad=True)
    al_opt = torch.optim.Adam([log_alpha], lr=1e-3)
    target_entropy = -float(ad)
    tables = [
        dict(
            obs=torch.randn(bs, od), act=torch.rand(bs, ad) * 2 - 1, rew=torch.randn(bs),
            next_obs=torch.randn(bs, od), done=(torch.rand(bs) < 0.01).float(),
            eps_next=torch.randn(bs, ad), eps_pi=torch.randn(bs, ad),
        )
        for _ in range(8)
    ]
    gamma, tau = 0.99, 0.005
    target_params = list(qf1_t.parameters()) + list(qf2_t.parameters())
    params = list(qf1.parameters()) + list(qf2.parameters())

    def update(b):
        alpha = log_alpha.exp().item()
        with torch.no_grad():
            a_next, logp_next = actor.sample(b["next_obs"], b["eps_next"])
            x_next = torch.cat([b["next_obs"], a_next], 1)
            q_next = torch.min(qf1_t(x_next), qf2_t(x_next)).view(-1) - alpha * logp_next
            y = b["rew"] + (1 - b["done"]) * gamma * q_next
        x = torch.cat([b["obs"], b["act"]], 1)
        q_loss = (qf1(x).view(-1) - y).pow(2).mean() + (qf2(x).view(-1) - y).pow(2).mean()
        q_opt.zero_grad(set_to_none=tuned)
        q_loss.backward()
        q_opt.step()
        if tuned:  # the actor step needs the critics' input gradients only, not their weight gradients
            for p in params:
                p.requires_grad_(False)
        a_pi, logp = actor.sample(b["obs"], b["eps_pi"])
        x_pi = torch.cat([b["obs"], a_pi], 1)
        actor_loss = (alpha * logp - torch.min(qf1(x_pi), qf2(x_pi)).view(-1)).mean()
        a_opt.zero_grad(set_to_none=tuned)
        actor_loss.backward()
        a_opt.step()
        if tuned:
            for p in params:
                p.requires_grad_(True)
        alpha_loss = (-log_alpha.exp() * (logp.detach() + target_entropy)).mean()
        al_opt.zero_grad(set_to_none=tuned)
        alpha_loss.backward()
        al_opt.step()
        with torch.no_grad():
            for p, tp in zip(params, target_params):
                tp.mul_(1 - tau).add_(p, alpha=tau)

    for k in range(10):  # warm-up
        update(tables[k % 8])
    n, t0 = 0, time.perf_counter()
    while time.perf_counter() - t0 < o.seconds:
        update(tables[n % 8])
        n += 1
    dt = time.perf_counter() - t0
    print(json.dumps({"bench": "torch_sac_update", "mode": o.mode, "torch": torch.__version__, "threads": o.threads,
                      "obs_dim": od, "act_dim": ad, "hidden": hidden, "batch": bs, "updates_per_s": round(n / dt, 2)}))


if __name__ == "__main__":
    main()
