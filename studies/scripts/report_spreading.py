"""The spreading part of `powderbed report` (report.py): from a `powderbed spread` folder
(DIR/summary.json, DIR/cases/*/result.json and result.h5) the bed profiles along x (paper Fig.
8c-e), side views of the final bed and reservoir coloured by diameter (Fig. 6, 8a-b), the heap
angle over time (Fig. 5) with snapshots of the heap and its five-point fit, and the tables.
The drawing is plot_spreading's, plot_heap's and spreading_table's.
"""
import os
import statistics

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

import plot_heap  # noqa: E402
import plot_spreading  # noqa: E402
import spreading_table  # noqa: E402
from report_calibration import InputError, json_kind, read_json_object  # noqa: E402


def is_spreading_dir(d):
    """True when d holds summary.json and cases/, the summary one of a spreading study; an
    InputError when that summary.json is not a JSON object."""
    path = os.path.join(d, "summary.json")
    if not os.path.isfile(path) or not os.path.isdir(os.path.join(d, "cases")):
        return False
    return read_json_object(path, "a spreading study's summary").get("study") == "spreading"


def load(d):
    """(summary, {case name: result}) as plot_spreading.load reads them, every file read and checked
    first: an InputError names the first one that is not what `powderbed spread` writes."""
    path = os.path.join(d, "summary.json")
    summary = read_json_object(path, "a spreading study's summary")
    cases_dir = os.path.join(d, "cases")
    for name in sorted(os.listdir(cases_dir)) if os.path.isdir(cases_dir) else []:
        result = os.path.join(cases_dir, name, "result.json")
        if os.path.lexists(result):
            read_json_object(result, "a case's result")
    groups = summary.get("cases")
    if not isinstance(groups, list):
        raise InputError(path, "a JSON list of the study's points", json_kind(groups) if "cases" in summary else "nothing",
                         "cases")
    for k, g in enumerate(groups):
        if not isinstance(g, dict):
            raise InputError(path, "a JSON object", json_kind(g), f"cases[{k}]")
        for key in ("name", "blade_speed_m_s", "layer_gap_m", "seeds"):
            if key not in g:
                raise InputError(path, "a value", "nothing", f"cases[{k}].{key}")
    return plot_spreading.load(d)


def first_case_dir(d, group):
    """The folder of the first seed of a (speed, gap) point, if it finished."""
    if not group["seeds"]:
        return None
    case = os.path.join(d, "cases", f"{group['name']}-seed{group['seeds'][0]}")
    ok = os.path.isfile(os.path.join(case, "result.h5")) and os.path.isfile(os.path.join(case, "result.json"))
    return case if ok else None


def draw_profiles(groups, results, out_png):
    with plt.rc_context(plot_spreading.RC):
        fig, axes = plt.subplots(2, 2, figsize=(12, 8.8))
        handles = plot_spreading.draw_profiles([axes[0, 0], axes[0, 1], axes[1, 0]], groups, results, legend=False)
        plot_spreading.draw_reservoir(axes[1, 1], groups, results)
        ncol = plot_spreading.legend_columns(handles, fig.get_figwidth())
        fig.legend(handles=handles, loc="lower center", ncol=ncol, frameon=False)
        rows = (len(handles) + ncol - 1) // ncol
        fig.tight_layout(rect=(0, (0.25 * rows + 0.15) / fig.get_figheight(), 1, 1))
        fig.savefig(out_png, dpi=100, bbox_inches="tight")  # a long legend widens the page, it is not cut
        plt.close(fig)


def draw_side_views(d, summary, groups, results, out_png):
    cases = [(g, first_case_dir(d, g)) for g in groups]
    cases = [(g, c) for g, c in cases if c]
    if not cases:
        return False
    sizes = plot_spreading.sizes_um(summary)
    with plt.rc_context(plot_spreading.RC):
        # The last row holds the legend (a figure legend under constrained layout would overlap).
        fig, all_axes = plt.subplots(len(cases) + 1, 1, figsize=(13, 3.4 * len(cases) + 1.0), squeeze=False,
                                     layout="constrained", gridspec_kw={"height_ratios": [3.4] * len(cases) + [0.55]})
        axes, key_ax = all_axes[:-1], all_axes[-1, 0]
        key_ax.axis("off")
        scatters = []
        for ax, (g, case) in zip(axes[:, 0], cases):
            name = os.path.basename(case)
            r = results.get(name, {})
            scatters.append(plot_spreading.draw_state(
                fig, ax, os.path.join(case, "result.h5"), f"{name}: final state (reservoir left, deposited bed right)",
                plot_spreading.layout_of(r), sizes, plot_spreading.final_blade(r)))
        # One scale for all cases, so that the beds can be compared by eye.
        lims = [(ax.get_xlim(), ax.get_ylim()) for ax in axes[:, 0]]
        for ax in axes[:, 0]:
            ax.set_xlim(min(x[0] for x, _ in lims), max(x[1] for x, _ in lims))
            ax.set_ylim(min(y[0] for _, y in lims), max(y[1] for _, y in lims))
        # Rows as high as the view's aspect asks, so that the views fill the figure's width.
        (x0, x1), (y0, y1) = axes[0, 0].get_xlim(), axes[0, 0].get_ylim()
        row = 11.6 * (y1 - y0) / (x1 - x0) + 0.8
        axes[0, 0].get_gridspec().set_height_ratios([row] * len(cases) + [0.9])
        fig.set_size_inches(13, row * len(cases) + 1.1)
        handles, labels = axes[0, 0].get_legend_handles_labels()
        if scatters[0].sizes_um is not None:  # one colour per size: a legend, not a colour bar
            sizes = key_ax.legend(handles=plot_spreading.size_handles(scatters[0].sizes_um), loc="center left",
                                  bbox_to_anchor=(0.0, 0.5), ncol=len(scatters[0].sizes_um), frameon=False,
                                  title="particle diameter (particles drawn to scale)")
            key_ax.add_artist(sizes)
        else:
            fig.colorbar(scatters[0], ax=list(axes[:, 0]), label="diameter [µm]", shrink=0.8, pad=0.01)
        key_ax.legend(handles, labels, loc="center right", bbox_to_anchor=(1.0, 0.5), ncol=2, frameon=False,
                      handlelength=2.2)
        plot_spreading.fit_markers(fig, scatters)
        fig.savefig(out_png, dpi=100)
        plt.close(fig)
    return True


def draw_heap_angle(groups, results, out_png):
    with plt.rc_context(plot_spreading.RC):
        fig, (ax0, ax1) = plt.subplots(1, 2, figsize=(12, 5.4))
        handles = plot_spreading.draw_heap(ax0, ax1, groups, results, versus="t", legend=False)
        ncol = plot_spreading.legend_columns(handles, fig.get_figwidth())
        fig.legend(handles=handles, loc="lower center", ncol=ncol, frameon=False)
        rows = (len(handles) + ncol - 1) // ncol
        fig.set_size_inches(12, 4.6 + 0.22 * rows)  # the panels keep their height under a long legend
        fig.tight_layout(rect=(0, (0.22 * rows + 0.15) / fig.get_figheight(), 1, 1))
        fig.savefig(out_png, dpi=100, bbox_inches="tight")
        plt.close(fig)


def tables(summary, rows):
    f = spreading_table.fmt
    per_case = [[c["case"], f(c["angle"]), f(c["chord"]), f"{c['res_frac'] * 100:.1f}",
                 f(c["pocket_frac"] and c["pocket_frac"] * 100), f"{c['d_before']:.2f}", f"{c['d_after']:.2f}", f(c["d_bed"], "%.2f"),
                 f"{c['t_start']:.0f} / {c['t_end']:.0f}", f"{c['rho_start']:.2f} / {c['rho_mid']:.2f} / {c['rho_end']:.2f}",
                 str(c["bed_particles"]), str(c["crushed"]), f"{c['wall'] / 60:.1f}"] for c in rows]
    seeds = {(g.get("point", ""), g["blade_speed_m_s"], g["layer_gap_m"]): plot_spreading.study_seeds(g)
             for g in summary["cases"]}
    swept = any(c["point"] for c in rows)
    per_point = []
    for (point, u, gap), cs in spreading_table.group_cases(rows).items():
        n = seeds.get((point, u, gap), len(cs))
        ms = lambda key, scale=1.0: spreading_table.mean_std_text(cs, key, scale, n)  # noqa: E731
        per_point.append(([cs[0]["point_label"] or "the study file"] if swept else []) +
                         [f"{u * 1e3:g}", f"{gap * 1e6:g}", f"{len(cs)} of {n}", ms("angle"), ms("chord"),
                          ms("res_frac", 100), ms("d_before"), ms("d_after"), ms("d_bed"),
                          f"{ms('t_start')} / {ms('t_end')}"])
    return [("Per point of the sweep: mean ± sample std over the seeds (n/a: one value, no spread; \"k of n seeds\": "
             "only k of the finished seeds have a value)",
             (["point"] if swept else []) + ["speed (mm/s)", "gap (µm)", "seeds finished", "steady heap angle, fit (deg)", "steady chord angle (deg)",
              "reservoir mass left (% of feedstock)",
              "mean D before (µm)", "reservoir mean D after (µm)", "bed mean D (µm)",
              "bed thickness first / last 3 sub-regions (µm)"],
             per_point),
            ("Per case", ["case", "steady heap angle, fit (deg)", "steady chord angle (deg)",
                          "reservoir mass left (% of feedstock)",
                          "(% of pocket)", "mean D of the feedstock (µm)", "reservoir mean D after (µm)", "bed mean D (µm)",
                          "bed thickness first / last 3 (µm)", "rel. density first 3 / middle / last 3",
                          "bed particles", "crushed", "wall (min)"], per_case)]


# The calibrated parameters in the calibration section's units.
UNITS = {"cohesion_energy_density": ("kJ/m³", 1e-3), "youngs_modulus": ("GPa", 1e-9)}


def calibrated_values(summary):
    """"name = value, ..." of the calibrated powder parameters, read from the resolved config."""
    keys = summary.get("calibration_parameters", [])
    powder = (plot_spreading.config_of(summary).get("materials") or {}).get("powder") or {}
    out = []
    for k in keys:
        if k not in powder:
            out.append(k)
            continue
        unit, scale = UNITS.get(k, ("", 1.0))
        out.append(f"{k} = {float(powder[k]) * scale:.4g}" + (f" {unit}" if unit else ""))
    return ", ".join(out)


def stat_text(values, n_study, fmt="%.2f", unit=""):
    """"mean ± std unit" of the seeds' values, "± n/a" for one, and "(k of n seeds)" when fewer than
    the study's seeds have one."""
    v = [x for x in values if x is not None and x == x]
    if not v:
        return "n/a"
    text = (fmt % statistics.mean(v)) + " ± " + ((fmt % statistics.stdev(v)) if len(v) > 1 else "n/a") + unit
    return text + (f" ({len(v)} of {n_study} seeds)" if len(v) < n_study else "")


def verdict(summary, results):
    """One line per (speed, gap): the steady heap angle, the bed's density and thickness, the mass
    left in the reservoir, each as mean ± std over the seeds (n/a with one)."""
    lines = []
    for g in summary["cases"]:
        rs = plot_spreading.results_of(g, results)
        n = plot_spreading.study_seeds(g)
        if not rs:
            lines.append(f"{plot_spreading.group_label(g)}: no finished seed.")
            continue
        angle = stat_text([r["heap"].get("steady_angle_deg") for r in rs], n, "%.1f", " deg")
        rows = [spreading_table.case_row(r) for r in rs]
        density = stat_text([statistics.mean(r["bed"]["relative_density"]) for r in rs], n)
        thick = stat_text([statistics.mean(r["bed"]["layer_thickness_m"]) * 1e6 for r in rs], n, "%.0f", " µm")
        res = stat_text([c["res_frac"] * 100 for c in rows], n, "%.1f", " %")
        lines.append(f"{plot_spreading.group_label(g)} ({len(rs)} of {n} seeds finished): steady heap angle {angle}; "
                     f"bed relative density {density}, effective thickness {thick} (means over the sub-regions); "
                     f"reservoir mass left {res}.")
    no_plateau = [r["case"] for r in results.values() if r["heap"].get("steady_angle_deg") is None]
    if no_plateau:
        lines.append(f"No steady heap angle (no plateau in its series): {', '.join(sorted(no_plateau))}.")
    return lines


def section(d, out_dir, prefix, loaded=None):
    """Draws the figures into out_dir; returns the section for report_html.page. `loaded`: what
    load(d) returned, when the caller has read (and so checked) the files already."""
    summary, results = loaded if loaded is not None else load(d)
    groups = summary["cases"]
    figures = []
    prof = f"{prefix}profiles.png"
    draw_profiles(groups, results, os.path.join(out_dir, prof))
    figures.append((prof, "Bed along x, per sub-region of the deposition zone (paper Fig. 8c-e): relative "
                          "density, effective layer thickness (dashed: the layer gap) and mean diameter, one line "
                          "per (speed, gap): the mean over the seeds, each seed's own value (small dots) and the "
                          "seeds' min-max range (shaded), which stays within the physical limits (density 0-1, "
                          "thickness and diameter from 0). An open marker: fewer seeds than the study's have a "
                          "value there (an empty sub-region has no mean diameter; an unfinished seed none at "
                          "all). Bottom right: the mass left in the reservoir, the mean as a bar and the seeds as "
                          "dots."))
    side = f"{prefix}side_views.png"
    if draw_side_views(d, summary, groups, results, os.path.join(out_dir, side)):
        figures.append((side, "Side views (x-z, all y) of the final state of the first seed of every (speed, "
                              "gap), particles to scale, one colour per size of the distribution (paper Fig. 6, "
                              "8a-b); grey line: the tables, the reservoir floor and the build plate; hatched: the "
                              "blade where it stopped, its lower edge in black and that edge's height dotted "
                              "across the view (the level the blade swept the bed at)."))
    heap = f"{prefix}heap_angle.png"
    draw_heap_angle(groups, results, os.path.join(out_dir, heap))
    figures.append((heap, "The heap in front of the blade over time (paper Fig. 5): its dynamic angle of repose "
                          "and its mass against the time since the blade started, every case. Solid: the "
                          "five-point fit of its surface; dashed: the chord from its crest to its toe; x: a fit "
                          "rejected by a check (heap too small, points on the blade's face, residual too large), "
                          "not an angle. Shaded in the colour of the case: the plateau found in the series, with "
                          "the steady angles (fit and chord) over it; a case without a plateau has no steady "
                          "angle."))
    for g in groups:
        case = first_case_dir(d, g)
        fig = plot_heap.draw(case, 3) if case else None
        if fig is None:
            continue
        png = f"{prefix}heap_{g['name']}.png"
        fig.savefig(os.path.join(out_dir, png), dpi=100)
        plt.close(fig)
        figures.append((png, f"{os.path.basename(case)}: snapshots of the heap during the pass with the five "
                             "points the angle was fitted to (red; grey with the reason when the sample failed a "
                             "check) and the chord from the crest to the toe (orange)."))
    notes = []
    if summary.get("calibration"):
        notes.append(f"Powder parameters from the calibration {summary['calibration']}: "
                     f"{calibrated_values(summary)}.")
    missing = [f"{g['name']}: seeds {g['missing_seeds']}" for g in groups if g.get("missing_seeds")]
    if missing:
        notes.append("Not finished: " + "; ".join(missing) + ".")
    # A study run with a fitted set carries the calibration's warnings: shown at the top, as there.
    return {"title": "Spreading study", "source": d, "verdict": verdict(summary, results),
            "warnings": list(summary.get("calibration_warnings") or []),
            "figures": figures, "notes": notes,
            "tables": tables(summary, spreading_table.case_rows(d))}
