#!/usr/bin/python3
"""Plot learning curves of one or more curio runs to a PNG.

    /usr/bin/python3 scripts/plot_curves.py RUN_DIR [RUN_DIR ...] --out curves.png [--metric eval/return_mean]

Reads each run's curves.h5 with h5py (Debian's python3-h5py; curio writes one extendible dataset
per metric, e.g. /eval/return_mean, next to /global_step). Runs that share a label (the directory
name without a trailing -s<seed>) are drawn as their mean with a min-max band over seeds.
While a run is still writing, set HDF5_USE_FILE_LOCKING=FALSE to read its file.
"""
import argparse
import collections
import os
import re

import h5py
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def load(run_dir, metric):
    with h5py.File(os.path.join(run_dir, "curves.h5"), "r") as f:
        steps = f["global_step"][:]
        values = f[metric][:]
    keep = ~np.isnan(values)
    return steps[keep], values[keep]


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("runs", nargs="+")
    p.add_argument("--out", required=True)
    p.add_argument("--metric", default="eval/return_mean")
    a = p.parse_args()
    groups = collections.OrderedDict()
    for r in a.runs:
        label = re.sub(r"-s\d+$", "", os.path.basename(os.path.normpath(r)))
        groups.setdefault(label, []).append(load(r, a.metric))
    fig, ax = plt.subplots(figsize=(7, 4.5))
    for label, curves in groups.items():
        n = min(len(s) for s, _ in curves)
        steps = curves[0][0][:n]
        vals = np.stack([v[:n] for _, v in curves])
        ax.plot(steps, vals.mean(axis=0), label=f"{label} ({len(curves)} seed{'s' if len(curves) > 1 else ''})")
        if len(curves) > 1:
            ax.fill_between(steps, vals.min(axis=0), vals.max(axis=0), alpha=0.2)
    ax.set_xlabel("env steps")
    ax.set_ylabel(a.metric)
    ax.grid(alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(a.out, dpi=120)
    print(f"wrote {a.out}")


if __name__ == "__main__":
    main()
