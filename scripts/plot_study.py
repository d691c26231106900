#!/usr/bin/python3
"""Plots of a curio study (study.h5 written by `curio study`), next to the file:

    /usr/bin/python3 scripts/plot_study.py STUDY_DIR/study.h5 [--runs STUDY_DIR] [--seed 0]

  curves.png      per task: the IQM of the evaluation return over runs at each aggregation step,
                  with its 95 % stratified-bootstrap interval as a band, one colour per variant
  final.png       per task: the final score's IQM and interval per variant (rliable's interval
                  plot), with the individual runs as dots and the solved threshold when there is one
  visitation-<task>.png  for tasks with a visitation histogram (MountainCarContinuous): one panel
                  per variant, seed --seed's run (needs --runs, the study directory)
"""
import argparse
import os
import sys

import h5py
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import plot_visitation  # noqa: E402

COLOURS = plt.get_cmap("tab10").colors


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("study")
    p.add_argument("--runs", default=None, help="the study directory (for the visitation panels)")
    p.add_argument("--seed", type=int, default=0)
    a = p.parse_args()
    out = os.path.dirname(os.path.abspath(a.study))
    with h5py.File(a.study, "r") as f:
        name = f.attrs["study"]
        agg = f["aggregate"]
        envs = list(agg.keys())
        data = {}
        for env in envs:
            data[env] = {}
            for v in agg[env].keys():
                g = agg[env][v]
                data[env][v] = {k: g[k][:] for k in g.keys()}
        # the study file's order of tasks and variants (HDF5 groups list names alphabetically)
        envs = [e for e in f.attrs["envs"] if e in data]
        order = {env: [v for v in f.attrs["variants"] if v in data[env]] for env in envs}

    # learning curves with IQM bands
    fig, axes = plt.subplots(1, len(envs), figsize=(5.2 * len(envs), 3.8), squeeze=False)
    for ax, env in zip(axes[0], envs):
        for k, v in enumerate(order[env]):
            d = data[env][v]
            c = COLOURS[k % 10]
            n = len(d["final"])
            ax.plot(d["steps"], d["iqm"], color=c, marker="o", ms=3, label=f"{v} ({n} runs)")
            ax.fill_between(d["steps"], d["iqm_lo"], d["iqm_hi"], color=c, alpha=0.18)
        ax.set_title(env, fontsize=10)
        ax.set_xlabel("env steps")
        ax.set_ylabel("evaluation return (IQM, 95% CI)")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle(f"study {name}", fontsize=11)
    fig.tight_layout()
    fig.savefig(os.path.join(out, "curves.png"), dpi=110)
    plt.close(fig)

    # final-score intervals
    fig, axes = plt.subplots(1, len(envs), figsize=(5.2 * len(envs), 0.6 + 0.55 * max(len(o) for o in order.values())),
                             squeeze=False)
    for ax, env in zip(axes[0], envs):
        for k, v in enumerate(order[env]):
            d = data[env][v]
            point, lo, hi = d["final_iqm"]
            y = len(order[env]) - 1 - k
            ax.barh(y, hi - lo, left=lo, height=0.5, color=COLOURS[k % 10], alpha=0.35)
            ax.plot([point, point], [y - 0.25, y + 0.25], color=COLOURS[k % 10], lw=2.5)
            ax.scatter(d["final"], np.full(len(d["final"]), y), color="black", s=9, zorder=3)
        ax.set_yticks(range(len(order[env])))
        ax.set_yticklabels(list(reversed(order[env])), fontsize=9)
        ax.set_xlabel("final evaluation return: IQM (line), 95% CI (bar), runs (dots)", fontsize=8)
        ax.set_title(env, fontsize=10)
        ax.grid(axis="x", alpha=0.3)
    fig.tight_layout()
    fig.savefig(os.path.join(out, "final.png"), dpi=110)
    plt.close(fig)

    # visitation panels
    if a.runs:
        for env in envs:
            if not any("coverage_iqm" in data[env][v] for v in order[env]):
                continue
            dirs, labels = [], []
            for v in order[env]:
                d = os.path.join(a.runs, env, v, f"s{a.seed}")
                if os.path.exists(os.path.join(d, "curves.h5")):
                    dirs.append(d)
                    labels.append(v)
            if not dirs:
                continue
            sys.argv = ["plot_visitation.py", *dirs, "--labels", ",".join(labels),
                        "--out", os.path.join(out, f"visitation-{env}.png")]
            if env.startswith("MountainCar"):
                sys.argv += ["--xlabel", "position", "--ylabel", "velocity"]
            plot_visitation.main()
    print(f"wrote plots to {out}")


if __name__ == "__main__":
    main()
