#!/usr/bin/python3
"""Plots of a `geoposed bench` report: PNGs from the CSV files `geoposed bench --plots DIR`
writes into DIR (docs/bench.md, "Plots"). Run by geoposed with Debian's python3-matplotlib;
it can be run again by hand: /usr/bin/python3 DIR/plot_bench.py DIR

Reads DIR/plot.json (what is there: kind "pairs", "run" or "batch") and the CSVs it names;
writes top_view.png, position_error.png, orientation_error.png, nees.png (run), seeds.png
(batch) into DIR and prints the name of each PNG written, one a line.
Exit status: 0 ok, 3 matplotlib or numpy missing, 1 anything else.
"""
import json
import os
import sys

try:
    import numpy as np
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
except ImportError as e:  # the caller reports this and still writes the numeric report
    print(f"plot_bench.py: {e} (Debian: apt-get install python3-matplotlib python3-numpy)",
          file=sys.stderr)
    sys.exit(3)


def load(d, name):
    """A CSV with a '#'-comment header of column names, as a dict of numpy columns."""
    path = os.path.join(d, name)
    with open(path) as f:
        header = f.readline().lstrip("#").strip().split(",")
    data = np.loadtxt(path, delimiter=",", comments="#", ndmin=2)
    return {h: (data[:, i] if data.size else np.array([])) for i, h in enumerate(header)}


def save(fig, d, name, written):
    fig.tight_layout()
    path = os.path.join(d, name)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    written.append(name)


STYLE = {  # trajectory name -> (label, style)
    "reference": ("reference", dict(color="k", lw=1.5)),
    "truth": ("truth", dict(color="k", lw=1.5)),
    "estimate": ("estimate", dict(color="tab:blue", lw=1.0)),
    "gnss": ("GNSS", dict(color="tab:orange", ls="none", marker=".", ms=3)),
    "filter": ("filter", dict(color="tab:blue", lw=1.0)),
    "camera": ("SLAM camera", dict(color="tab:green", lw=1.0)),
    "camera_live": ("camera (live)", dict(color="tab:olive", lw=0.8, ls="--")),
    "keyframes": ("keyframes", dict(color="tab:red", ls="none", marker="^", ms=4)),
}


def top_view(d, meta, written):
    fig, ax = plt.subplots(figsize=(7, 6))
    for name in meta["top_view"]:
        t = load(d, name + ".csv")
        if t["x"].size == 0:
            continue
        label, style = STYLE.get(name, (name, {}))
        ax.plot(t["x"], t["y"], label=label, **style)
    ax.set_xlabel("east [m]" if meta["kind"] != "pairs" else "x [m]")
    ax.set_ylabel("north [m]" if meta["kind"] != "pairs" else "y [m]")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    ax.set_title(meta.get("title", "top view") + (f" (align {meta['align']})" if "align" in meta else ""))
    save(fig, d, "top_view.png", written)


def error_plots(d, meta, written):
    names = meta["errors"]
    sigma = load(d, "filter_sigma.csv") if meta.get("sigma") else None
    fig, axes = plt.subplots(3, 1, figsize=(9, 7), sharex=True)
    for name in names:
        t = load(d, name + ".csv")
        if t["t"].size == 0:
            continue
        label, style = STYLE.get(name, (name, {}))
        style = dict(style, lw=0.8) if style.get("ls") != "none" else style
        for k, ax in enumerate(axes):
            ax.plot(t["t"], t["e" + "xyz"[k]], label=label, **style)
    if sigma is not None and sigma["t"].size:
        for k, ax in enumerate(axes):
            s = 3 * sigma["s" + "xyz"[k]]
            ax.fill_between(sigma["t"], -s, s, color="tab:blue", alpha=0.12, label="filter ±3σ")
    for k, ax in enumerate(axes):
        ax.set_ylabel(["east", "north", "up"][k] + " error [m]" if meta["kind"] != "pairs"
                      else "xyz"[k] + " error [m]")
        ax.grid(True, alpha=0.3)
    axes[0].legend(loc="best", fontsize=8)
    axes[-1].set_xlabel("time [s]")
    axes[0].set_title("position error (reference − estimate)")
    save(fig, d, "position_error.png", written)

    oriented = [n for n in names if n in meta.get("oriented", [])]
    if not oriented:
        return
    fig, axes = plt.subplots(4, 1, figsize=(9, 8), sharex=True)
    for name in oriented:
        t = load(d, name + ".csv")
        if t["t"].size == 0:
            continue
        label, style = STYLE.get(name, (name, {}))
        style = dict(style, lw=0.8)
        axes[0].plot(t["t"], t["rot_deg"], label=label, **style)
        for k in range(3):
            axes[k + 1].plot(t["t"], np.degrees(t["dth" + "xyz"[k]]), label=label, **style)
    if sigma is not None and sigma["t"].size:
        for k in range(3):
            s = 3 * np.degrees(sigma["sth" + "xyz"[k]])
            axes[k + 1].fill_between(sigma["t"], -s, s, color="tab:blue", alpha=0.15,
                                     label="filter ±3σ")
    axes[0].set_ylabel("angle [deg]")
    for k in range(3):
        axes[k + 1].set_ylabel(f"dθ {'xyz'[k]} [deg]")
    for ax in axes:
        ax.grid(True, alpha=0.3)
    axes[0].legend(loc="best", fontsize=8)
    axes[-1].set_xlabel("time [s]")
    axes[0].set_title("orientation error (dθ in the body frame: q_true = q_est Exp(dθ))")
    save(fig, d, "orientation_error.png", written)


def nees_plot(d, meta, written):
    n = load(d, "nees.csv")
    if n["t"].size == 0:
        return
    fig, axes = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
    for ax, (col, dof) in zip(axes, (("position", "3"), ("orientation", "3"))):
        lo, hi = meta["bands"][dof]
        ax.semilogy(n["t"], n[col], lw=0.8, color="tab:blue", label=f"{col} NEES ({dof} dof)")
        ax.axhspan(lo, hi, color="tab:green", alpha=0.15, label=f"95% band [{lo:.3g}, {hi:.3g}]")
        ax.axhline(int(dof), color="tab:green", lw=0.8)
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(loc="best", fontsize=8)
        ax.set_ylabel("NEES")
    axes[-1].set_xlabel("time [s]")
    axes[0].set_title("filter NEES over time")
    save(fig, d, "nees.png", written)


def seeds_plot(d, meta, written):
    s = load(d, "seeds.csv")
    labels = meta["run_labels"]
    if not labels:
        return
    x = np.arange(len(labels))
    fig, axes = plt.subplots(2, 1, figsize=(max(8, 0.35 * len(labels) + 2), 7), sharex=True)
    w = 0.4
    axes[0].bar(x - w / 2, s["filter_ate_m"], w, label="filter ATE RMSE")
    axes[0].bar(x + w / 2, s["gnss_ate_m"], w, label="GNSS-only ATE RMSE")
    axes[0].set_ylabel("ATE RMSE [m]")
    axes[1].bar(x - w / 2, s["tilt_deg"], w, label="tilt RMSE")
    axes[1].bar(x + w / 2, s["yaw_deg"], w, label="yaw RMSE")
    axes[1].set_ylabel("[deg]")
    for ax in axes:
        ax.grid(True, axis="y", alpha=0.3)
        ax.legend(loc="best", fontsize=8)
    axes[-1].set_xticks(x)
    axes[-1].set_xticklabels(labels, rotation=90, fontsize=7)
    axes[0].set_title("per run (scenario/profile/seed); failed runs have no bar")
    save(fig, d, "seeds.png", written)


def main():
    if len(sys.argv) != 2:
        print("usage: plot_bench.py DIR", file=sys.stderr)
        return 1
    d = sys.argv[1]
    with open(os.path.join(d, "plot.json")) as f:
        meta = json.load(f)
    written = []
    if meta.get("top_view"):
        top_view(d, meta, written)
    if meta.get("errors"):
        error_plots(d, meta, written)
    if meta.get("nees"):
        nees_plot(d, meta, written)
    if meta["kind"] == "batch":
        seeds_plot(d, meta, written)
    for name in written:
        print(name)
    return 0


if __name__ == "__main__":
    sys.exit(main())
