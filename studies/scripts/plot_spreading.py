#!/usr/bin/env python3
"""Plots a spreading study (the output of `powderbed spread ... --out DIR`) like the paper's
Figures 5 and 8: the heap's dynamic angle and mass against the blade's position for every case,
the bed's relative density, effective layer thickness and mean diameter along x (mean and
standard deviation over the seeds), and the final state of the first seed of each point.

    /usr/bin/python3 studies/scripts/plot_spreading.py DIR [OUT.png]

The drawing functions are also used by report.py (`powderbed report`).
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

# Colour range of the diameters (um): the paper's powder, 13 to 42 um.
D_MIN_UM, D_MAX_UM = 13, 42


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


def group_label(g):
    return f"{g['blade_speed_m_s'] * 1e3:g} mm/s, gap {g['layer_gap_m'] * 1e6:g} um"


def group_colors(groups):
    return plt.cm.tab10(np.arange(max(1, len(groups))) % 10)


def results_of(group, results):
    """The per-seed results of one (speed, gap) point."""
    return [r for r in results.values()
            if r["blade_speed_m_s"] == group["blade_speed_m_s"] and r["layer_gap_m"] == group["layer_gap_m"]]


def numbers(series, key):
    """series[key] as floats, None as NaN; None if the result has no such key (an older result)."""
    if key not in series:
        return None
    return np.array([np.nan if v is None else v for v in series[key]], dtype=float)


def rejected_mask(series):
    """The samples that failed a check (older results carry no verdicts: none)."""
    verdicts = series.get("verdict")
    if verdicts is None:
        return np.zeros(len(series["time_s"]), dtype=bool)
    return np.array([v != "valid" for v in verdicts])


def heap_axis_values(r, versus):
    """The samples' abscissa: blade front x [um], or time since the blade started [ms]."""
    s = r["heap"]["series"]
    bx = np.array(s["blade_front_x_m"])
    if versus == "x":
        return bx * 1e6
    t = np.array(s["time_s"])
    if len(bx):  # from the blade's start (it moves at the set speed)
        t = t - (t[0] - (bx[0] - r["layout"]["blade_front_start_x_m"]) / r["blade_speed_m_s"])
    return t * 1e3


def plateau_span(r, versus):
    """The plateau on the plot's abscissa, or None (none found, a result without plateaus, or too
    few samples)."""
    window = r["heap"].get("steady_window_x_m")
    bx = np.array(r["heap"]["series"]["blade_front_x_m"])
    if not r["heap"].get("plateau_found") or not window or len(bx) < 2:
        return None
    if versus == "x":
        return window[0] * 1e6, window[1] * 1e6
    return tuple(np.interp(window, bx, heap_axis_values(r, "t")))


def draw_heap_case(ax_angle, ax_mass, r, color, label, versus):
    """One case: the fit (solid), the chord (dashed), rejected fits (x), the plateau (shaded, with
    the steady angles drawn over it)."""
    s, heap = r["heap"]["series"], r["heap"]
    x = heap_axis_values(r, versus)
    ax_angle.plot(x, numbers(s, "angle_deg"), color=color, lw=0.9, label=label)
    chord = numbers(s, "chord_angle_deg")
    if chord is not None:
        ax_angle.plot(x, chord, color=color, lw=0.9, ls="--")
    unchecked = numbers(s, "unchecked_angle_deg")
    if unchecked is not None:
        bad = rejected_mask(s) & np.isfinite(unchecked)
        ax_angle.plot(x[bad], unchecked[bad], ls="none", marker="x", ms=3, mew=0.7, color=color, alpha=0.6)
    if ax_mass is not None:
        ax_mass.plot(x, np.array(s["mass_kg"]) * 1e9, color=color, lw=0.8)
    span = plateau_span(r, versus)
    if span is None:
        return
    ax_angle.axvspan(*span, color=color, alpha=0.10, zorder=0)
    for key, style in (("steady_angle_deg", "-"), ("steady_chord_angle_deg", "--")):
        if heap.get(key) is not None:
            ax_angle.plot(span, [heap[key]] * 2, color=color, lw=2.2, ls=style, alpha=0.8)


def draw_heap(ax_angle, ax_mass, groups, results, versus="x"):
    """Heap angle and mass of every case against the blade front x (versus="x") or time ("t")."""
    for g, color in zip(groups, group_colors(groups)):
        for r in results_of(g, results):
            first = r["seed"] == (g["seeds"][0] if g["seeds"] else r["seed"])
            draw_heap_case(ax_angle, ax_mass, r, color, group_label(g) if first else None, versus)
    unit = "blade front x [um]" if versus == "x" else "time since the blade started [ms]"
    ax_angle.set(xlabel=unit, ylabel="dynamic angle of repose [deg]",
                 title="Heap in front of the blade (shaded: the plateau of the steady angle)")
    style = [plt.Line2D([], [], color="k", lw=0.9, label="five-point fit"),
             plt.Line2D([], [], color="k", lw=0.9, ls="--", label="chord, crest to toe"),
             plt.Line2D([], [], color="k", ls="none", marker="x", ms=4, label="fit rejected by a check"),
             plt.Line2D([], [], color="k", lw=2.2, label="steady angle over the plateau")]
    handles, _ = ax_angle.get_legend_handles_labels()
    ax_angle.legend(handles=handles + style, fontsize=7)
    if ax_mass is not None:
        ax_mass.set(xlabel=unit, ylabel="heap mass [ug]", title="Heap mass")


PROFILES = (("relative_density", 1.0, "relative density", "Bed: relative density"),
            ("layer_thickness_m", 1e6, "effective layer thickness [um]", "Bed: effective layer thickness"),
            ("mean_diameter_m", 1e6, "mean diameter [um]", "Bed: mean diameter"))


def draw_profiles(axes, groups):
    """The three bed profiles along x (mean and std over the seeds), one line per (speed, gap)."""
    for g, color in zip(groups, group_colors(groups)):
        xc = np.array(g["sub_region_x_centre_m"]) * 1e6
        for ax, (key, scale, _, _) in zip(axes, PROFILES):
            # No seed with a value (an empty sub-region has no mean diameter): a gap, not a 0.
            mean = np.where(np.array(g[key]["n"]) > 0, np.array(g[key]["mean"], dtype=float), np.nan)
            ax.errorbar(xc, mean * scale, yerr=np.array(g[key]["std"]) * scale,
                        color=color, marker="o", ms=3, capsize=2, lw=0.8, label=group_label(g))
    for ax, (_, _, ylabel, title) in zip(axes, PROFILES):
        ax.set(xlabel="x [um]", ylabel=ylabel, title=title)
        ax.legend(fontsize=7)
    if groups:
        axes[1].axhline(groups[0]["layer_gap_m"] * 1e6, color="k", lw=0.5, ls="--")


def draw_reservoir(ax, groups):
    for g, color in zip(groups, group_colors(groups)):
        m = g["reservoir_mass_fraction"]
        if m["mean"] is not None:
            ax.bar(group_label(g), m["mean"] * 100, yerr=m["std"] * 100, color=color, capsize=3)
    ax.set(ylabel="reservoir mass left [% of the feedstock]", title="Reservoir after the pass")
    ax.tick_params(axis="x", labelsize=7)


def draw_tables(ax, layout):
    """The solid outline (tables, reservoir floor, build plate) from a result's `layout`, in um."""
    a0, a1 = (v * 1e6 for v in layout["accumulation_x_m"])
    d0, d1 = (v * 1e6 for v in layout["deposition_x_m"])
    top, plate = layout["table_height_m"] * 1e6, layout["build_plate_height_m"] * 1e6
    lo, hi = a0 - 1e5, d1 + 1e5  # beyond any view (the axes' limits are fixed: it is clipped)
    xs = [lo, a0, a0, a1, a1, d0, d0, d1, d1, hi]
    zs = [top, top, 0.0, 0.0, top, top, plate, plate, top, top]
    ax.plot(xs, zs, color="0.3", lw=1.0)


def draw_state(fig, ax, h5_path, title, layout=None):
    """x-z view of the final state in result.h5 coloured by diameter. Returns the scatter; call
    fit_markers() once the figure's layout is final, to draw the particles to scale."""
    with h5py.File(h5_path, "r") as f:
        p = f["particles/position"][:] * 1e6
        d = f["particles/diameter"][:] * 1e6
    order = np.argsort(p[:, 1])  # far particles first, so the near ones are drawn on top
    top = p[:, 2].max()
    if layout is not None:
        top = max(top, layout["table_height_m"] * 1e6)
    ax.set_xlim(p[:, 0].min() - 50, p[:, 0].max() + 50)
    ax.set_ylim(min(0.0, p[:, 2].min()) - 30, top + 30)
    ax.set_aspect("equal")
    sc = ax.scatter(p[order, 0], p[order, 2], s=4, c=d[order], cmap="viridis",
                    vmin=D_MIN_UM, vmax=D_MAX_UM, linewidths=0)
    sc.diameters_um = d[order]
    if layout is not None:
        draw_tables(ax, layout)
    ax.set(xlabel="x [um]", ylabel="z [um]", title=title)
    return sc


def fit_markers(fig, scatters):
    """Marker areas (points^2) that make every particle as wide as its diameter at its axis'
    final scale (known only after the layout and the equal aspect have been applied)."""
    fig.canvas.draw()
    for sc in scatters:
        ax = sc.axes
        lo, hi = ax.get_xlim()
        points_per_um = ax.get_position().width * fig.get_figwidth() * 72.0 / (hi - lo)
        sc.set_sizes((sc.diameters_um * points_per_um) ** 2)


def plot(out_dir, out_png):
    summary, results = load(out_dir)
    groups = summary["cases"]
    n_state = len(groups) if h5py else 0
    fig = plt.figure(figsize=(13, 10 + 1.6 * n_state))
    rows = 3 + n_state
    ax_angle = fig.add_subplot(rows, 2, 1)
    ax_mass = fig.add_subplot(rows, 2, 2)
    profile_axes = [fig.add_subplot(rows, 2, k) for k in (3, 4, 5)]
    draw_heap(ax_angle, ax_mass, groups, results)
    draw_profiles(profile_axes, groups)
    draw_reservoir(fig.add_subplot(rows, 2, 6), groups)

    # Final state of the first seed of each point: x-z view coloured by diameter.
    scatters = []
    for k, g in enumerate(groups[:n_state]):
        if not g["seeds"]:
            continue
        name = f"{g['name']}-seed{g['seeds'][0]}"
        path = os.path.join(out_dir, "cases", name, "result.h5")
        if not os.path.exists(path):
            continue
        scatters.append(draw_state(fig, fig.add_subplot(rows, 1, 4 + k), path,
                                   f"{name}: final state (colour: diameter {D_MIN_UM}-{D_MAX_UM} um)"))
    fig.tight_layout()
    fit_markers(fig, scatters)
    fig.savefig(out_png, dpi=110)
    print(f"wrote {out_png}")


if __name__ == "__main__":
    if len(sys.argv) not in (2, 3):
        sys.exit(__doc__)
    d = sys.argv[1]
    plot(d, sys.argv[2] if len(sys.argv) == 3 else os.path.join(d, "spreading.png"))
