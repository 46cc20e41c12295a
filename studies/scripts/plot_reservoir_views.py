#!/usr/bin/env python3
"""Side views of the reservoir after the pass, one row per point of a study's sweep and one
column per blade speed (like the paper's Figure 6): the final state of each group's first seed
between the start of the reservoir and the start of the deposition pocket, particles to scale
and coloured by size, with the tables' outline and the reservoir's mass and mean diameter left.

    /usr/bin/python3 studies/scripts/plot_reservoir_views.py DIR OUT.png [POINT ...]

POINT: the points to draw (e.g. pocket heap); default: every point of DIR/summary.json.
"""
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import plot_spreading  # noqa: E402
import spreading_table  # noqa: E402


def grid(summary, points):
    """{point: {speed: group}} for the chosen points, in the summary's order."""
    rows = {}
    for g in summary["cases"]:
        point = g.get("point", "")
        if points and point not in points:
            continue
        rows.setdefault(point, {})[g["blade_speed_m_s"]] = g
    return rows


def draw_view(fig, ax, out_dir, g, results, sizes):
    if not g["seeds"]:
        ax.set_axis_off()
        return None
    name = f"{g['name']}-seed{g['seeds'][0]}"
    r = results.get(name, {})
    layout = plot_spreading.layout_of(r)
    res = r["reservoir"]
    title = (f"{spreading_table.point_label(g) or 'the study file'}, {g['blade_speed_m_s'] * 1e3:g} mm/s: "
             f"{res['mass_fraction'] * 100:.1f} % left, D {res['mean_diameter_after_m'] * 1e6:.2f} µm")
    sc = plot_spreading.draw_state(fig, ax, os.path.join(out_dir, "cases", name, "result.h5"), title, layout, sizes)
    a0 = layout["accumulation_x_m"][0] * 1e6
    d0 = layout["deposition_x_m"][0] * 1e6
    ax.set_xlim(a0 - 60, d0 + 40)
    ax.set_ylim(-20, max(layout["table_height_m"] * 1e6 + 250, 400))
    return sc


def main(out_dir, out_png, points):
    summary, results = plot_spreading.load(out_dir)
    rows = grid(summary, points)
    speeds = sorted({u for row in rows.values() for u in row})
    sizes = plot_spreading.sizes_um(summary)
    with plt.rc_context(plot_spreading.RC):
        # The last row holds the legend (a figure legend under constrained layout would overlap).
        fig, all_axes = plt.subplots(len(rows) + 1, len(speeds), figsize=(6.5 * len(speeds), 2.9 * len(rows) + 0.9),
                                     squeeze=False, layout="constrained",
                                     gridspec_kw={"height_ratios": [2.9] * len(rows) + [0.5]})
        axes = all_axes[:-1]
        for ax in all_axes[-1]:
            ax.axis("off")
        scatters = []
        for i, (point, row) in enumerate(rows.items()):
            for j, u in enumerate(speeds):
                sc = draw_view(fig, axes[i, j], out_dir, row[u], results, sizes) if u in row else None
                if sc is not None:
                    scatters.append(sc)
        if scatters and scatters[0].sizes_um is not None:
            all_axes[-1, 0].legend(handles=plot_spreading.size_handles(scatters[0].sizes_um), loc="center left",
                                   ncol=len(scatters[0].sizes_um), frameon=False, title="particle diameter (to scale)")
        plot_spreading.fit_markers(fig, scatters)
        fig.savefig(out_png, dpi=110)
        plt.close(fig)


if __name__ == "__main__":
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    main(sys.argv[1], sys.argv[2], sys.argv[3:])
