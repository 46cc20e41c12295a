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
import warnings

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import spreading_table  # noqa: E402

try:
    import h5py
except ImportError:  # the state panels are skipped
    h5py = None

# Colour range of the diameters (µm): the paper's powder, 13 to 42 µm.
D_MIN_UM, D_MAX_UM = 13, 42
# One colour per size of the distribution, small to large (dark to light, as the paper's figures).
SIZE_COLORS = ("#3b0f70", "#2c7fb8", "#41ab5d", "#f5b700", "#d7301f", "#7f7f7f", "#17becf", "#bcbd22")
BLADE_WIDTH_M = 250e-6  # geometry.blade_width's default (studies/spreading_geometry.hpp)
# No text under 9 pt in the figures.
RC = {"font.size": 10, "axes.titlesize": 10, "axes.labelsize": 10, "xtick.labelsize": 9, "ytick.labelsize": 9,
      "legend.fontsize": 9, "figure.titlesize": 11}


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
    point = spreading_table.point_label(g)
    return (point + ": " if point else "") + f"{g['blade_speed_m_s'] * 1e3:g} mm/s, gap {g['layer_gap_m'] * 1e6:g} µm"


def study_seeds(g):
    """The number of seeds the study asked for at a (speed, gap) point: found and missing."""
    return len(g.get("seeds") or []) + len(g.get("missing_seeds") or [])


def config_of(record):
    """The resolved config (a result's or the summary's `config`) as a dict; {} without it or python3-yaml."""
    try:
        import yaml
        return yaml.safe_load(record.get("config") or "") or {}
    except Exception:
        return {}


def sizes_um(record):
    """The distribution's diameters in µm (the config's `distribution.diameters`), or None."""
    try:
        return sorted(float(d) * 1e6 for d in config_of(record)["distribution"]["diameters"])
    except (KeyError, TypeError, ValueError):
        return None


def blade_width_um(record):
    try:
        return float((config_of(record).get("geometry") or {}).get("blade_width", BLADE_WIDTH_M)) * 1e6
    except (TypeError, ValueError):
        return BLADE_WIDTH_M * 1e6


def size_classes(d_um, sizes):
    """The index of each particle's size in sizes (the nearest), or None when a diameter is more
    than 2 % from every size (not a discrete distribution: a colour bar then)."""
    if not sizes or len(sizes) > len(SIZE_COLORS) or len(d_um) == 0:
        return None
    sizes = np.asarray(sizes)
    k = np.argmin(np.abs(d_um[:, None] - sizes[None, :]), axis=1)
    return k if np.all(np.abs(d_um - sizes[k]) <= 0.02 * sizes[k]) else None


def size_handles(sizes, ms=8):
    """Legend entries of the discrete diameter colours."""
    return [plt.Line2D([], [], ls="none", marker="o", ms=ms, mec="none", color=SIZE_COLORS[k],
                       label=f"{d:.3g} µm") for k, d in enumerate(sizes)]


def draw_blade(ax, front_um, width_um, bottom_um, top_um=1e5, edge_label=True):
    """The blade as a block from its lower edge up (hatched, grey), its lower edge as a thick line,
    and the edge's height as a dotted line across the view (the level it sweeps at)."""
    ax.add_patch(plt.Rectangle((front_um - width_um, bottom_um), width_um, top_um - bottom_um, facecolor="0.82",
                               edgecolor="0.25", hatch="//", lw=0.8, zorder=4, label="blade"))
    ax.plot([front_um - width_um, front_um], [bottom_um] * 2, color="k", lw=2.2, zorder=5, solid_capstyle="butt",
            label="blade's lower edge")
    ax.axhline(bottom_um, color="k", ls=":", lw=0.9, zorder=1,
               label="height of the lower edge" if edge_label else None)


def group_colors(groups):
    """One colour per group: tab10, or tab20 for more than ten groups."""
    if len(groups) > 10:
        return plt.cm.tab20(np.arange(len(groups)) % 20)
    return plt.cm.tab10(np.arange(max(1, len(groups))) % 10)


def results_of(group, results):
    """The per-seed results of one group of the summary (a point, a speed and a gap)."""
    if "name" in group:
        return [r for r in results.values() if r.get("group") == group["name"]]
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
    """The samples' abscissa: blade front x [µm], or time since the blade started [ms]."""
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


def legend_columns(handles, width_in, max_columns=4):
    """As many legend columns as the longest label lets fit across width_in inches at 9 pt."""
    longest = max((len(h.get_label()) for h in handles), default=1)
    return max(1, min(max_columns, len(handles), int(width_in / (0.075 * longest + 0.7))))


def draw_heap(ax_angle, ax_mass, groups, results, versus="x", legend=True):
    """Heap angle and mass of every case against the blade front x (versus="x") or time ("t").
    Returns the legend's entries (drawn under the angle's panel with legend=True)."""
    for g, color in zip(groups, group_colors(groups)):
        for r in results_of(g, results):
            first = r["seed"] == (g["seeds"][0] if g["seeds"] else r["seed"])
            draw_heap_case(ax_angle, ax_mass, r, color, group_label(g) if first else None, versus)
    unit = "blade front x [µm]" if versus == "x" else "time since the blade started [ms]"
    ax_angle.set(xlabel=unit, ylabel="dynamic angle of repose [deg]",
                 title="Heap in front of the blade (shaded: the plateau of the steady angle)")
    style = [plt.Line2D([], [], color="k", lw=0.9, label="five-point fit"),
             plt.Line2D([], [], color="k", lw=0.9, ls="--", label="chord, crest to toe"),
             plt.Line2D([], [], color="k", ls="none", marker="x", ms=4, label="fit rejected by a check"),
             plt.Line2D([], [], color="k", lw=2.2, label="steady angle over the plateau")]
    handles = ax_angle.get_legend_handles_labels()[0] + style
    if legend:
        ax_angle.legend(handles=handles, fontsize=9, loc="upper center", bbox_to_anchor=(0.5, -0.15), ncol=3,
                        frameon=False)  # off the data
    if ax_mass is not None:
        ax_mass.set(xlabel=unit, ylabel="heap mass [µg]", title="Heap mass")
    return handles


PROFILES = (("relative_density", 1.0, "relative density", "Bed: relative density", (0.0, 1.0)),
            ("layer_thickness_m", 1e6, "effective layer thickness [µm]", "Bed: effective layer thickness",
             (0.0, None)),
            ("mean_diameter_m", 1e6, "mean diameter [µm]", "Bed: mean diameter", (0.0, None)))


def seed_profiles(g, results, key):
    """The seeds' own values of a bed profile (seeds x sub-regions, NaN where a seed has none: no
    particle in the sub-region for the mean diameter), or None without the per-case results."""
    rows = []
    for r in sorted(results_of(g, results or {}), key=lambda r: r["seed"]):
        bed = r.get("bed") or {}
        if key not in bed:
            continue
        v = np.array(bed[key], dtype=float)
        if key == "mean_diameter_m" and "particles" in bed:
            v = np.where(np.array(bed["particles"]) > 0, v, np.nan)
        rows.append(v)
    n = len(g["sub_region_x_centre_m"])
    rows = [r for r in rows if len(r) == n]
    return np.array(rows) if rows else None


def draw_profiles(axes, groups, results=None, legend=True):
    """The three bed profiles along x, one line per (speed, gap): the mean over the seeds (filled
    markers; open where fewer seeds than the study's have a value), each seed's own value (small
    dots) and their min-max range (shaded), which stays within the physical limits. Without the
    per-case results (only summary.json): the mean +- the sample std, clipped at the limits.
    Returns the legend's entries (drawn on the first panel with legend=True)."""
    for g, color in zip(groups, group_colors(groups)):
        xc = np.array(g["sub_region_x_centre_m"]) * 1e6
        seeds = study_seeds(g)
        for ax, (key, scale, _, _, (lo, hi)) in zip(axes, PROFILES):
            n = np.array(g[key]["n"])
            # No seed with a value (an empty sub-region has no mean diameter): a gap, not a 0.
            mean = np.where(n > 0, np.array(g[key]["mean"], dtype=float), np.nan) * scale
            per_seed = seed_profiles(g, results, key)
            if per_seed is not None and len(per_seed) >= 2:
                with warnings.catch_warnings():  # a sub-region where no seed has a value: NaN, a gap
                    warnings.simplefilter("ignore", RuntimeWarning)
                    low, high = np.nanmin(per_seed, axis=0) * scale, np.nanmax(per_seed, axis=0) * scale
                ax.fill_between(xc, low, high, color=color, alpha=0.18, lw=0, step=None)
            elif per_seed is None:  # summary.json only
                std = np.array(g[key]["std"], dtype=float) * scale
                low, high = mean - std, mean + std
                low = np.maximum(low, lo) if lo is not None else low
                high = np.minimum(high, hi) if hi is not None else high
                ax.vlines(xc, low, high, color=color, lw=0.8)
            if per_seed is not None:
                for row in per_seed:
                    ax.plot(xc, row * scale, ls="none", marker=".", ms=4, color=color, alpha=0.8)
            ax.plot(xc, mean, "-", color=color, lw=1.0, label=group_label(g))
            full = n >= seeds
            ax.plot(xc[full], mean[full], "o", color=color, ms=5, ls="none")
            ax.plot(xc[~full], mean[~full], "o", mfc="white", mec=color, mew=1.3, ms=6, ls="none")
    marks = [plt.Line2D([], [], color="0.3", marker="o", ms=5, ls="-", lw=1.0, label="mean over the seeds"),
             plt.Line2D([], [], color="0.3", marker=".", ms=5, ls="none", label="each seed"),
             plt.Rectangle((0, 0), 1, 1, color="0.3", alpha=0.18, lw=0, label="min-max of the seeds"),
             plt.Line2D([], [], mfc="white", mec="0.3", mew=1.3, marker="o", ms=6, ls="none",
                        label="fewer seeds than the study's have a value"),
             plt.Line2D([], [], color="k", lw=0.6, ls="--", label="layer gap")]
    for ax, (key, _, ylabel, title, (lo, hi)) in zip(axes, PROFILES):
        ax.set(xlabel="x [µm]", ylabel=ylabel, title=title)
        bottom, top = ax.get_ylim()
        # Within the physical limits, with a small margin so that a marker on a limit shows whole.
        low = max(bottom, lo - 0.03 * (top - lo)) if lo is not None else bottom
        high = min(top, hi + 0.03 * (hi - low)) if hi is not None else top
        ax.set_ylim(low, high)
    if groups:
        axes[1].axhline(groups[0]["layer_gap_m"] * 1e6, color="k", lw=0.6, ls="--")
    handles = axes[0].get_legend_handles_labels()[0] + marks
    if legend:
        axes[0].legend(handles=handles, fontsize=9)
    return handles


def draw_reservoir(ax, groups, results=None):
    """The mass left in the reservoir per (speed, gap): the mean as a bar, each seed as a dot, the
    seeds' min-max as a bar across (no std reaching past the physical limits)."""
    labels = []
    for k, (g, color) in enumerate(zip(groups, group_colors(groups))):
        m = g["reservoir_mass_fraction"]
        n, of = m.get("n", len(g["seeds"])), study_seeds(g)
        if len(groups) <= 4:
            labels.append(f"{group_label(g)}\n{n} of {of} seeds")
        else:  # many groups: the seed count only where seeds are missing, to keep the turned labels short
            labels.append(group_label(g) + (f", {n} of {of} seeds" if n != of else ""))
        if m["mean"] is None:
            continue
        ax.bar(k, m["mean"] * 100, color=color, alpha=0.55, width=0.6)
        vals = [r["reservoir"]["mass_fraction"] * 100 for r in results_of(g, results or {})]
        if vals:
            ax.plot([k] * len(vals), vals, "o", color="k", ms=4, zorder=3)
            if len(vals) >= 2:
                ax.vlines(k, min(vals), max(vals), color="k", lw=1.2, zorder=3)
    # Many groups: the labels are turned so that they do not run into each other.
    ax.set_xticks(range(len(groups)), labels, rotation=0 if len(groups) <= 4 else 60,
                  ha="center" if len(groups) <= 4 else "right", rotation_mode="anchor")
    ax.set(ylabel="mass left [%]", ylim=(0, 100),
           title="Reservoir after the pass, % of the feedstock\n(bar: mean; dots: the seeds; line: their min-max)")


def layout_of(r):
    """A result's `layout`, with `feed_floor_m` (the z the feedstock rests on) taken from its
    config's geometry.reservoir when the result does not give it; None without a layout."""
    layout = r.get("layout")
    if not layout or "feed_floor_m" in layout:
        return layout
    heap = ((config_of(r).get("geometry") or {}).get("reservoir") or "pocket") == "heap"
    return dict(layout, feed_floor_m=layout["table_height_m"] if heap else 0.0)


def draw_tables(ax, layout):
    """The solid outline (tables, reservoir floor, build plate) from a result's `layout`, in µm.
    Feedstock heaped on the table (feed_floor_m at the table's height) has no pocket."""
    a0, a1 = (v * 1e6 for v in layout["accumulation_x_m"])
    d0, d1 = (v * 1e6 for v in layout["deposition_x_m"])
    top, plate = layout["table_height_m"] * 1e6, layout["build_plate_height_m"] * 1e6
    floor = layout.get("feed_floor_m", 0.0) * 1e6
    lo, hi = a0 - 1e5, d1 + 1e5  # beyond any view (the axes' limits are fixed: it is clipped)
    xs = [lo, a0, a0, a1, a1, d0, d0, d1, d1, hi]
    zs = [top, top, floor, floor, top, top, plate, plate, top, top]
    label = "table, build plate" if floor >= top else "tables, reservoir floor, build plate"
    ax.plot(xs, zs, color="0.3", lw=1.0, label=label)


def draw_state(fig, ax, h5_path, title, layout=None, sizes=None, blade=None):
    """x-z view of the final state in result.h5: one colour per size of the distribution (sizes, µm;
    a continuous colour map when None or when the diameters are not those sizes), the tables'
    outline from layout, and the blade (front x, width, lower edge in µm). Returns the scatter, with
    `sizes` set to the discrete sizes drawn or None; call fit_markers() once the figure's layout is
    final, to draw the particles to scale."""
    with h5py.File(h5_path, "r") as f:
        p = f["particles/position"][:] * 1e6
        d = f["particles/diameter"][:] * 1e6
    order = np.argsort(p[:, 1])  # far particles first, so the near ones are drawn on top
    top = p[:, 2].max()
    if layout is not None:
        top = max(top, layout["table_height_m"] * 1e6)
    if blade is not None:
        top = max(top, blade[2] + 60)
    ax.set_xlim(p[:, 0].min() - 50, p[:, 0].max() + 50)
    ax.set_ylim(min(0.0, p[:, 2].min()) - 30, top + 30)
    ax.set_aspect("equal")
    if not sizes:  # no config (an older result): the sizes found, when there are few
        found = np.unique(np.round(d, 1))
        sizes = list(found) if len(found) <= len(SIZE_COLORS) else None
    classes = size_classes(d, sizes)
    if classes is not None:
        sc = ax.scatter(p[order, 0], p[order, 2], s=4, c=np.array(SIZE_COLORS)[classes[order]], linewidths=0)
    else:
        sc = ax.scatter(p[order, 0], p[order, 2], s=4, c=d[order], cmap="viridis",
                        vmin=D_MIN_UM, vmax=D_MAX_UM, linewidths=0)
    sc.diameters_um = d[order]
    sc.sizes_um = sizes if classes is not None else None
    if layout is not None:
        draw_tables(ax, layout)
    if blade is not None:
        draw_blade(ax, *blade)
    ax.set(xlabel="x [µm]", ylabel="z [µm]", title=title)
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


def final_blade(r):
    """(front x, width, lower edge) in µm of the blade at the end of a case, or None (no layout)."""
    layout = r.get("layout") or {}
    if "blade_bottom_m" not in layout:
        return None
    front = layout.get("blade_front_stop_x_m")
    if front is None:
        travel = ((r.get("stages") or {}).get("spread") or {}).get("blade_travel_m")
        if travel is None or "blade_front_start_x_m" not in layout:
            return None
        front = layout["blade_front_start_x_m"] + travel
    return front * 1e6, blade_width_um(r), layout["blade_bottom_m"] * 1e6


def plot(out_dir, out_png):
    plt.rcParams.update(RC)
    summary, results = load(out_dir)
    groups = summary["cases"]
    n_state = len(groups) if h5py else 0
    fig = plt.figure(figsize=(13, 12 + 2.2 * n_state))
    rows = 3 + n_state
    ax_angle = fig.add_subplot(rows, 2, 1)
    ax_mass = fig.add_subplot(rows, 2, 2)
    profile_axes = [fig.add_subplot(rows, 2, k) for k in (3, 4, 5)]
    draw_heap(ax_angle, ax_mass, groups, results)
    draw_profiles(profile_axes, groups, results)
    draw_reservoir(fig.add_subplot(rows, 2, 6), groups, results)

    # Final state of the first seed of each point: x-z view coloured by diameter.
    scatters = []
    for k, g in enumerate(groups[:n_state]):
        if not g["seeds"]:
            continue
        name = f"{g['name']}-seed{g['seeds'][0]}"
        path = os.path.join(out_dir, "cases", name, "result.h5")
        if not os.path.exists(path):
            continue
        r = results.get(name, {})
        scatters.append(draw_state(fig, fig.add_subplot(rows, 1, 4 + k), path, f"{name}: final state",
                                   layout_of(r), sizes_um(summary), final_blade(r)))
    if scatters and scatters[0].sizes_um is not None:
        scatters[0].axes.legend(handles=size_handles(scatters[0].sizes_um), loc="upper left", bbox_to_anchor=(1.01, 1),
                                title="diameter", frameon=False)
    fig.tight_layout()
    fit_markers(fig, scatters)
    fig.savefig(out_png, dpi=110)
    print(f"wrote {out_png}")


if __name__ == "__main__":
    if len(sys.argv) not in (2, 3):
        sys.exit(__doc__)
    d = sys.argv[1]
    plot(d, sys.argv[2] if len(sys.argv) == 3 else os.path.join(d, "spreading.png"))
