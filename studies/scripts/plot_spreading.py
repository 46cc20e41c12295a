#!/usr/bin/env python3
"""Plots a spreading study (the output of `powderbed spread ... --out DIR`) like the paper's
Figures 5 and 8: the heap's dynamic angle and mass against the blade's position for every case,
the bed's relative density, effective layer thickness and mean diameter along x (mean and
standard deviation over the seeds), and the final state of the first seed of each point.

    /usr/bin/python3 studies/scripts/plot_spreading.py DIR [OUT.png]

Needs Debian's python3-matplotlib, python3-h5py and python3-numpy (scripts/install-deps.sh).
"""
import json
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

try:
    import h5py
except ImportError:  # the state panels are skipped
    h5py = None


def load(out_dir):
    with open(os.path.join(out_dir, "summary.json")) as fh:
        summary = json.load(fh)
    results = {}
    cases_dir = os.path.join(out_dir, "cases")
    for name in sorted(os.listdir(cases_dir)) if os.path.isdir(cases_dir) else []:
        path = os.path.join(cases_dir, name, "result.json")
        if os.path.exists(path):
            with open(path) as fh:
                results[name] = json.load(fh)
    return summary, results


def plot(out_dir, out_png):
    summary, results = load(out_dir)
    groups = summary["cases"]
    n_state = len(groups) if h5py else 0
    fig = plt.figure(figsize=(13, 10 + 1.6 * n_state))
    rows = 3 + n_state
    colors = plt.cm.tab10(np.arange(max(1, len(groups))))
    ax_angle = fig.add_subplot(rows, 2, 1)
    ax_mass = fig.add_subplot(rows, 2, 2)
    ax_rd = fig.add_subplot(rows, 2, 3)
    ax_lt = fig.add_subplot(rows, 2, 4)
    ax_md = fig.add_subplot(rows, 2, 5)
    ax_res = fig.add_subplot(rows, 2, 6)
    for g, color in zip(groups, colors):
        label = f"{g['blade_speed_m_s'] * 1e3:g} mm/s, gap {g['layer_gap_m'] * 1e6:g} um"
        for name, r in results.items():
            if r["blade_speed_m_s"] != g["blade_speed_m_s"] or r["layer_gap_m"] != g["layer_gap_m"]:
                continue
            s = r["heap"]["series"]
            x = np.array(s["blade_front_x_m"]) * 1e6
            a = np.array([np.nan if v is None else v for v in s["angle_deg"]])
            ax_angle.plot(x, a, color=color, lw=0.8, label=label if r["seed"] == g["seeds"][0] else None)
            ax_mass.plot(x, np.array(s["mass_kg"]) * 1e9, color=color, lw=0.8)
            lo, hi = r["heap"]["steady_window_x_m"]
            ax_angle.axvspan(lo * 1e6, hi * 1e6, color="0.9", zorder=0)
        xc = np.array(g["sub_region_x_centre_m"]) * 1e6
        for ax, key, scale in ((ax_rd, "relative_density", 1.0), (ax_lt, "layer_thickness_m", 1e6),
                               (ax_md, "mean_diameter_m", 1e6)):
            ax.errorbar(xc, np.array(g[key]["mean"]) * scale, yerr=np.array(g[key]["std"]) * scale,
                        color=color, marker="o", ms=3, capsize=2, lw=0.8, label=label)
        m = g["reservoir_mass_fraction"]
        if m["mean"] is not None:
            ax_res.bar(label, m["mean"] * 100, yerr=m["std"] * 100, color=color, capsize=3)
    ax_angle.set(xlabel="blade front x [um]", ylabel="dynamic angle of repose [deg]",
                 title="Heap in front of the blade (grey: steady window)")
    ax_angle.legend(fontsize=7)
    ax_mass.set(xlabel="blade front x [um]", ylabel="heap mass [ug]", title="Heap mass")
    ax_rd.set(xlabel="x [um]", ylabel="relative density", title="Bed: relative density")
    ax_lt.set(xlabel="x [um]", ylabel="effective layer thickness [um]", title="Bed: effective layer thickness")
    if groups:
        ax_lt.axhline(groups[0]["layer_gap_m"] * 1e6, color="k", lw=0.5, ls="--")
    ax_md.set(xlabel="x [um]", ylabel="mean diameter [um]", title="Bed: mean diameter")
    ax_res.set(ylabel="reservoir mass left [% of the feedstock]", title="Reservoir after the pass")
    ax_res.tick_params(axis="x", labelsize=7)
    for ax in (ax_rd, ax_lt, ax_md):
        ax.legend(fontsize=7)

    # Final state of the first seed of each point: x-z view coloured by diameter.
    for k, g in enumerate(groups[:n_state]):
        if not g["seeds"]:
            continue
        name = f"{g['name']}-seed{g['seeds'][0]}"
        path = os.path.join(out_dir, "cases", name, "result.h5")
        if not os.path.exists(path):
            continue
        ax = fig.add_subplot(rows, 1, 4 + k)
        with h5py.File(path, "r") as f:
            p = f["particles/position"][:] * 1e6
            d = f["particles/diameter"][:] * 1e6
        order = np.argsort(p[:, 1])
        x_range = (p[:, 0].min() - 50, p[:, 0].max() + 50)
        ax.set_xlim(*x_range)
        ax.set_ylim(p[:, 2].min() - 30, p[:, 2].max() + 30)
        ax.set_aspect("equal")
        # Marker size in points: the diameter at the axis' scale.
        points_per_um = ax.get_position().width * fig.get_figwidth() * 72.0 / (x_range[1] - x_range[0])
        ax.scatter(p[order, 0], p[order, 2], s=(d[order] * points_per_um) ** 2, c=d[order], cmap="viridis",
                   vmin=13, vmax=42, linewidths=0)
        ax.set(xlabel="x [um]", ylabel="z [um]", title=f"{name}: final state (colour: diameter 13-42 um)")
    fig.tight_layout()
    fig.savefig(out_png, dpi=110)
    print(f"wrote {out_png}")


if __name__ == "__main__":
    if len(sys.argv) not in (2, 3):
        sys.exit(__doc__)
    d = sys.argv[1]
    plot(d, sys.argv[2] if len(sys.argv) == 3 else os.path.join(d, "spreading.png"))
