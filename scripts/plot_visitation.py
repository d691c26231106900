#!/usr/bin/python3
"""Draw the state-visitation histograms of curio runs side by side, with their learning curves.

    /usr/bin/python3 scripts/plot_visitation.py RUN_DIR [RUN_DIR ...] --out visitation.png
        [--step N] [--labels a,b,...] [--metric eval/return_mean]

Top row: one panel per run, the cumulative histogram of behaviour states (curves.h5's
/visitation/counts, e.g. MountainCar's position x velocity) at the last log row at or before
--step (default: the run's end), on a log colour scale shared by all panels; cells never visited
are white. The panel title gives the run's label, the step, the coverage (fraction of cells
visited) and the final evaluation. Bottom: the runs' learning curves (--metric), each in the colour
of its panel's title, with the --step marked. Needs Debian's python3-h5py and python3-matplotlib.
"""
import argparse
import os

import h5py
import matplotlib

matplotlib.use("Agg")
import matplotlib.colors as mcolors  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def load(run_dir, step, metric):
    path = os.path.join(run_dir, "curves.h5")
    with h5py.File(path, "r") as f:
        if "visitation/counts" not in f:
            raise SystemExit(f"{path}: no /visitation/counts (the run kept no visitation histogram; see visitation.* keys)")
        g = f["visitation"]
        a = {k: g.attrs[k] for k in ("bins_x", "bins_y", "x_index", "y_index", "x_lo", "x_hi", "y_lo", "y_hi")}
        for k in ("x_label", "y_label"):  # the axes of a plane computed from the observation
            if k in g.attrs:
                v = g.attrs[k]
                a[k] = v.decode() if isinstance(v, bytes) else str(v)
        steps = f["global_step"][:]
        counts = f["visitation/counts"][:]
        n = min(len(steps), len(counts))
        steps, counts = steps[:n], counts[:n]
        row = n - 1 if step is None else int(np.searchsorted(steps, step, side="right")) - 1
        if row < 0:
            raise SystemExit(f"{path}: no row at or before step {step}")
        grid = counts[row].reshape(int(a["bins_x"]), int(a["bins_y"]))
        values = f[metric][:n] if metric in f else np.full(n, np.nan)
    return {"attrs": a, "steps": steps, "grid": grid, "step": int(steps[row]), "curve": values}


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("runs", nargs="+")
    p.add_argument("--out", required=True)
    p.add_argument("--step", type=int, default=None, help="histogram at the last row at or before this env step")
    p.add_argument("--labels", default=None, help="comma-separated panel labels (default: directory names)")
    p.add_argument("--metric", default="eval/return_mean")
    p.add_argument("--xlabel", default=None)
    p.add_argument("--ylabel", default=None)
    a = p.parse_args()
    labels = a.labels.split(",") if a.labels else [os.path.basename(os.path.normpath(r)) for r in a.runs]
    if len(labels) != len(a.runs):
        raise SystemExit(f"--labels names {len(labels)} runs, {len(a.runs)} given")
    runs = [load(r, a.step, a.metric) for r in a.runs]

    n = len(runs)
    colours = plt.get_cmap("tab10").colors
    fig = plt.figure(figsize=(max(8.0, 3.2 * n), 6.4))
    grid = fig.add_gridspec(2, n, height_ratios=[1.15, 1.0], hspace=0.45, wspace=0.12)
    vmax = max(1, max(int(r["grid"].max()) for r in runs))
    norm = mcolors.LogNorm(vmin=1, vmax=vmax)
    cmap = plt.get_cmap("viridis").copy()
    cmap.set_bad("white")
    image = None
    for k, (r, label) in enumerate(zip(runs, labels)):
        ax = fig.add_subplot(grid[0, k])
        at = r["attrs"]
        shown = np.ma.masked_less(r["grid"].T.astype(float), 1)  # rows = y, columns = x
        image = ax.imshow(shown, origin="lower", aspect="auto", norm=norm, cmap=cmap,
                          extent=(at["x_lo"], at["x_hi"], at["y_lo"], at["y_hi"]), interpolation="nearest")
        coverage = float((r["grid"] > 0).mean())
        finite = r["curve"][~np.isnan(r["curve"])]
        final = f" · eval {finite[-1]:.1f}" if len(finite) else ""
        step = f"{r['step'] / 1000:g}k" if r["step"] >= 1000 else str(r["step"])
        ax.set_title(f"{label}\n{step} steps · coverage {coverage:.2f}{final}", fontsize=8.5, color=colours[k % 10])
        ax.set_xlabel(a.xlabel or at.get("x_label") or f"obs[{at['x_index']}]", fontsize=8)
        if k == 0:
            ax.set_ylabel(a.ylabel or at.get("y_label") or f"obs[{at['y_index']}]", fontsize=8)
        else:
            ax.set_yticklabels([])
        ax.tick_params(labelsize=7)
    bar = fig.colorbar(image, ax=fig.axes, fraction=0.02, pad=0.01)
    bar.set_label("visits (log scale)", fontsize=8)

    ax = fig.add_subplot(grid[1, :])
    for k, (r, label) in enumerate(zip(runs, labels)):
        keep = ~np.isnan(r["curve"])
        ax.plot(r["steps"][keep], r["curve"][keep], marker="o", ms=3, color=colours[k % 10], label=label)
    if a.step is not None:
        ax.axvline(a.step, color="grey", ls="--", lw=1)
    ax.set_xlabel("env steps")
    ax.set_ylabel(a.metric)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, ncol=min(n, 6))
    fig.savefig(a.out, dpi=110, bbox_inches="tight")
    print(f"wrote {a.out}")


if __name__ == "__main__":
    main()
