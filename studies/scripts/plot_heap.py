#!/usr/bin/env python3
"""Side views of the heap in front of the blade from a spreading case's snapshots, with the five
points the dynamic angle of repose was fitted to and the chord from the heap's crest to its toe
(so both readings can be checked by eye, like the paper's Figure 5). A sample that failed a check
has its fit drawn grey and the reason under the frame's title.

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

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))  # plot_spreading beside it
import plot_spreading  # noqa: E402


def spread_snapshots(h5):
    return [k for k in sorted(h5["snapshots"]) if h5["snapshots"][k].attrs["stage"] == "spread"] \
        if "snapshots" in h5 else []


def sample_value(series, key, j):
    """series[key][j], or None when the result has no such key (an older result)."""
    values = series.get(key)
    return None if values is None else values[j]


def angle_text(value):
    return "n/a" if value is None else f"{value:.1f} deg"


def draw_sample(ax, series, j):
    """Sample j's fitted points (red) and chord (orange), grey if rejected; returns the title's
    text, with the reason it was rejected."""
    verdict = sample_value(series, "verdict", j)
    rejected = verdict is not None and verdict != "valid"
    if series["fit_points_x_m"][j]:
        ax.plot(np.array(series["fit_points_x_m"][j]) * 1e6, np.array(series["fit_points_z_m"][j]) * 1e6,
                "o-", color="0.55" if rejected else "r", ms=4, label="five-point fit", zorder=7)
    crest = (sample_value(series, "crest_x_m", j), sample_value(series, "crest_z_m", j))
    toe = (sample_value(series, "toe_x_m", j), sample_value(series, "toe_z_m", j))
    if None not in crest + toe:
        chord_rejected = series["chord_angle_deg"][j] is None
        ax.plot([crest[0] * 1e6, toe[0] * 1e6], [crest[1] * 1e6, toe[1] * 1e6], "^--",
                color="0.55" if chord_rejected else "darkorange", ms=5, lw=1.4, label="chord", zorder=7)
    text = f"fit {angle_text(series['angle_deg'][j])}"
    if "chord_angle_deg" in series:
        text += f", chord {angle_text(series['chord_angle_deg'][j])}"
    if rejected:  # on a line of its own: the frame is narrower than the reason
        text += "\nrejected: " + sample_value(series, "problem", j)
    return text


def _relabelled(artist, label):
    """A legend entry that looks like artist (a line or a patch) with another label."""
    import copy
    h = copy.copy(artist)
    h.set_label(label)
    return h


def draw(case_dir, frames):
    """The figure of up to `frames` snapshots of the spread stage; None when there is none."""
    with open(os.path.join(case_dir, "result.json")) as fh:
        result = json.load(fh)
    heap, layout = result["heap"], plot_spreading.layout_of(result)
    series = heap["series"]
    sizes = plot_spreading.sizes_um(result)
    width = plot_spreading.blade_width_um(result)
    with h5py.File(os.path.join(case_dir, "result.h5"), "r") as h5:
        spread = spread_snapshots(h5)
        if not spread:
            return None
        pick = [spread[int(i)] for i in np.linspace(0, len(spread) - 1, min(frames, len(spread)))]
        # One height for all frames, so that they are drawn at one scale; the frames' height follows
        # the view's aspect (1200 µm wide), so that they fill the figure's width.
        z_top = max(h5["snapshots"][k]["position"][:, 2].max() for k in pick) * 1e6 + 50
        z_top = max(z_top, layout["blade_bottom_m"] * 1e6 + 80)
        with plt.rc_context(plot_spreading.RC):
            n_keys = 2
            fig, axes = plt.subplots(len(pick), 1, figsize=(11, len(pick) * (9.2 * z_top / 1200 + 0.8) + 0.35 * n_keys),
                                     squeeze=False)
            blade_x = np.array(series["blade_front_x_m"])
            scatters = []
            for ax, key in zip(axes[:, 0], pick):
                g = h5["snapshots"][key]
                x, d = g["position"][:], g["diameter"][:]
                front = g.attrs["blade_front_x_m"] * 1e6
                d_um = d * 1e6
                if not sizes:  # no config (an older result): the sizes found, when there are few
                    found = np.unique(np.round(d_um, 1))
                    sizes = list(found) if len(found) <= len(plot_spreading.SIZE_COLORS) else None
                classes = plot_spreading.size_classes(d_um, sizes)
                colors = (np.array(plot_spreading.SIZE_COLORS)[classes] if classes is not None else
                          plt.cm.viridis((d_um - plot_spreading.D_MIN_UM) /
                                         (plot_spreading.D_MAX_UM - plot_spreading.D_MIN_UM)))
                sc = ax.scatter(x[:, 0] * 1e6, x[:, 2] * 1e6, s=4, c=colors, linewidths=0)
                sc.diameters_um = d_um
                scatters.append(sc)
                plot_spreading.draw_tables(ax, layout)
                plot_spreading.draw_blade(ax, front, width, layout["blade_bottom_m"] * 1e6, z_top + 100)
                if "mean_diameter_m" in heap:  # the band next to the face where a fitted point is rejected
                    margin = heap["face_margin_diameters"] * heap["mean_diameter_m"] * 1e6
                    ax.axvspan(front, front + margin, color="k", alpha=0.08, lw=0,
                               label="margin at the blade's face")
                text = "heap angle n/a"
                if len(blade_x):
                    text = draw_sample(ax, series, int(np.argmin(np.abs(blade_x * 1e6 - front))))
                ax.set_title(f"{result['case']}: t = {g.attrs['time_s']*1e3:.1f} ms, blade front {front:.0f} µm, "
                             f"{text}", fontsize=9)
                ax.set_aspect("equal")
                ax.set_xlim(front - 300, front + 900)
                ax.set_ylim(0, z_top)
                ax.set_ylabel("z [µm]")
            axes[-1, 0].set_xlabel("x [µm]")
            seen = {}
            for ax in axes[:, 0]:
                for h, lab in zip(*ax.get_legend_handles_labels()):
                    seen.setdefault(lab, h)
            short = {"tables, reservoir floor, build plate": "tables", "blade": "blade",
                     "blade's lower edge": "its lower edge", "height of the lower edge": "that height",
                     "margin at the blade's face": "margin at its face"}
            handles = [_relabelled(h, short[lab]) for lab, h in ((k, seen[k]) for k in short if k in seen)] + [
                plt.Line2D([], [], color="r", marker="o", ms=4, label="five-point fit"),
                plt.Line2D([], [], color="darkorange", marker="^", ms=5, ls="--", label="chord, crest to toe"),
                plt.Line2D([], [], color="0.55", marker="o", ms=4, label="rejected (grey)")]
            bottom = 0.32 * n_keys / fig.get_figheight()
            fig.legend(handles=handles, loc="lower center", bbox_to_anchor=(0.5, bottom * (n_keys - 1) / n_keys),
                       ncol=len(handles), frameon=False, fontsize=9, handlelength=1.8, columnspacing=1.0)
            if classes is not None:
                key = [plt.Line2D([], [], ls="none", label="particle diameter (drawn to scale):")]
                fig.legend(handles=key + plot_spreading.size_handles(sizes, ms=6), loc="lower center", ncol=len(sizes) + 1,
                           frameon=False, title=None, bbox_to_anchor=(0.5, 0.0))
            fig.tight_layout(rect=(0, bottom, 1, 1))
            plot_spreading.fit_markers(fig, scatters)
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
