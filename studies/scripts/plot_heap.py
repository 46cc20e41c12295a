#!/usr/bin/env python3
"""Side views of the heap in front of the blade from a spreading case's snapshots, with the five
points the dynamic angle of repose was fitted to (so the angle can be checked by eye, like the
paper's Figure 5).

    /usr/bin/python3 studies/scripts/plot_heap.py DIR/cases/CASE [OUT.png] [--frames N]

draw() is also used by report.py (`powderbed report`).
Needs Debian's python3-matplotlib, python3-h5py and python3-numpy (scripts/install-deps.sh).
"""
import json
import os
import sys

import matplotlib

matplotlib.use("Agg")
import h5py  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def spread_snapshots(h5):
    return [k for k in sorted(h5["snapshots"]) if h5["snapshots"][k].attrs["stage"] == "spread"] \
        if "snapshots" in h5 else []


def draw(case_dir, frames):
    """The figure of up to `frames` snapshots of the spread stage; None when there is none."""
    with open(os.path.join(case_dir, "result.json")) as fh:
        result = json.load(fh)
    series, layout = result["heap"]["series"], result["layout"]
    with h5py.File(os.path.join(case_dir, "result.h5"), "r") as h5:
        spread = spread_snapshots(h5)
        if not spread:
            return None
        pick = [spread[int(i)] for i in np.linspace(0, len(spread) - 1, min(frames, len(spread)))]
        fig, axes = plt.subplots(len(pick), 1, figsize=(11, 2.8 * len(pick)), squeeze=False)
        blade_x = np.array(series["blade_front_x_m"])
        # One height for all frames, so that they are drawn at one scale.
        z_top = max(h5["snapshots"][k]["position"][:, 2].max() for k in pick) * 1e6 + 50
        for ax, key in zip(axes[:, 0], pick):
            g = h5["snapshots"][key]
            x, d = g["position"][:], g["diameter"][:]
            front = g.attrs["blade_front_x_m"]
            ax.scatter(x[:, 0] * 1e6, x[:, 2] * 1e6, s=(d * 1e6 / 8) ** 2, c=d * 1e6, cmap="viridis",
                       vmin=13, vmax=42)
            ax.axvline(front * 1e6, color="k", lw=1)
            ax.axhline(layout["blade_bottom_m"] * 1e6, color="grey", ls=":", lw=1)
            angle = None
            if len(blade_x):
                j = int(np.argmin(np.abs(blade_x - front)))
                angle = series["angle_deg"][j]
                if series["fit_points_x_m"][j]:
                    ax.plot(np.array(series["fit_points_x_m"][j]) * 1e6,
                            np.array(series["fit_points_z_m"][j]) * 1e6, "r-o", ms=4, label="five-point fit")
            text = "n/a" if angle is None else f"{angle:.1f} deg"
            ax.set_title(f"{result['case']}: t = {g.attrs['time_s']*1e3:.1f} ms, blade front {front*1e6:.0f} um, "
                         f"heap angle {text}", fontsize=9)
            ax.set_aspect("equal")
            ax.set_xlim(front * 1e6 - 300, front * 1e6 + 900)
            ax.set_ylim(0, z_top)
            ax.set_ylabel("z [um]")
    axes[-1, 0].set_xlabel("x [um] (black: blade's leading face; dotted: its lower edge; red: five-point fit)")
    fig.tight_layout()
    return fig


def main(case_dir, out, frames):
    fig = draw(case_dir, frames)
    if fig is None:
        sys.exit(f"{case_dir}: no snapshots of the spread stage (output.snapshot_interval_s too long?)")
    fig.savefig(out, dpi=90)
    print("wrote", out)


if __name__ == "__main__":
    args = [a for a in sys.argv[1:] if not a.startswith("--")]
    n = 4
    if "--frames" in sys.argv:
        n = int(sys.argv[sys.argv.index("--frames") + 1])
        args = [a for a in args if a != str(n)]
    if not args:
        sys.exit(__doc__)
    main(args[0], args[1] if len(args) > 1 else os.path.join(args[0], "heap.png"), n)
