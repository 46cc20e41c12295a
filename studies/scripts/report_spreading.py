"""The spreading part of `powderbed report` (report.py): from a `powderbed spread` folder
(DIR/summary.json, DIR/cases/*/result.json and result.h5) the bed profiles along x (paper Fig.
8c-e), side views of the final bed and reservoir coloured by diameter (Fig. 6, 8a-b), the heap
angle over time (Fig. 5) with snapshots of the heap and its five-point fit, and the tables.
The drawing is plot_spreading's, plot_heap's and spreading_table's.
"""
import json
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

import plot_heap  # noqa: E402
import plot_spreading  # noqa: E402
import spreading_table  # noqa: E402


def is_spreading_dir(d):
    path = os.path.join(d, "summary.json")
    if not os.path.isfile(path) or not os.path.isdir(os.path.join(d, "cases")):
        return False
    with open(path) as fh:
        return json.load(fh).get("study") == "spreading"


def first_case_dir(d, group):
    """The folder of the first seed of a (speed, gap) point, if it finished."""
    if not group["seeds"]:
        return None
    case = os.path.join(d, "cases", f"{group['name']}-seed{group['seeds'][0]}")
    ok = os.path.isfile(os.path.join(case, "result.h5")) and os.path.isfile(os.path.join(case, "result.json"))
    return case if ok else None


def draw_profiles(groups, out_png):
    fig, axes = plt.subplots(2, 2, figsize=(12, 8))
    plot_spreading.draw_profiles([axes[0, 0], axes[0, 1], axes[1, 0]], groups)
    plot_spreading.draw_reservoir(axes[1, 1], groups)
    fig.tight_layout()
    fig.savefig(out_png, dpi=100)
    plt.close(fig)


def draw_side_views(d, groups, results, out_png):
    cases = [(g, first_case_dir(d, g)) for g in groups]
    cases = [(g, c) for g, c in cases if c]
    if not cases:
        return False
    fig, axes = plt.subplots(len(cases), 1, figsize=(13, 3.4 * len(cases) + 0.4), squeeze=False,
                             layout="constrained")
    scatters = []
    for ax, (g, case) in zip(axes[:, 0], cases):
        name = os.path.basename(case)
        layout = results[name]["layout"] if name in results else None
        scatters.append(plot_spreading.draw_state(
            fig, ax, os.path.join(case, "result.h5"), f"{name}: final state (reservoir left, deposited bed right)",
            layout))
    # One scale for all cases, so that the beds can be compared by eye.
    lims = [(ax.get_xlim(), ax.get_ylim()) for ax in axes[:, 0]]
    for ax in axes[:, 0]:
        ax.set_xlim(min(x[0] for x, _ in lims), max(x[1] for x, _ in lims))
        ax.set_ylim(min(y[0] for _, y in lims), max(y[1] for _, y in lims))
    fig.colorbar(scatters[0], ax=list(axes[:, 0]), label="diameter [um]", shrink=0.8, pad=0.01)
    plot_spreading.fit_markers(fig, scatters)
    fig.savefig(out_png, dpi=100)
    plt.close(fig)
    return True


def draw_heap_angle(groups, results, out_png):
    fig, (ax0, ax1) = plt.subplots(1, 2, figsize=(12, 4.2))
    plot_spreading.draw_heap(ax0, ax1, groups, results, versus="t")
    fig.tight_layout()
    fig.savefig(out_png, dpi=100)
    plt.close(fig)


def tables(summary, rows):
    f = spreading_table.fmt
    per_case = [[c["case"], f(c["angle"]), f(c["chord"]), f"{c['res_frac'] * 100:.1f}",
                 f(c["pocket_frac"] and c["pocket_frac"] * 100), f"{c['d_before']:.2f}", f"{c['d_after']:.2f}", f(c["d_bed"], "%.2f"),
                 f"{c['t_start']:.0f} / {c['t_end']:.0f}", f"{c['rho_start']:.2f} / {c['rho_mid']:.2f} / {c['rho_end']:.2f}",
                 str(c["bed_particles"]), str(c["crushed"]), f"{c['wall'] / 60:.1f}"] for c in rows]
    per_point = []
    for (u, gap), cs in spreading_table.group_cases(rows).items():
        ms = lambda key, scale=1.0: spreading_table.mean_std_text(cs, key, scale)  # noqa: E731
        per_point.append([f"{u * 1e3:g}", f"{gap * 1e6:g}", str(len(cs)), ms("angle"), ms("chord"), ms("res_frac", 100),
                          ms("d_before"), ms("d_after"), ms("d_bed"), f"{ms('t_start')} / {ms('t_end')}"])
    return [("Per (speed, gap): mean +- sample std over the seeds",
             ["speed (mm/s)", "gap (um)", "seeds", "steady heap angle, fit (deg)", "steady chord angle (deg)",
              "reservoir mass left (% of feedstock)",
              "mean D before (um)", "reservoir mean D after (um)", "bed mean D (um)",
              "bed thickness first / last 3 sub-regions (um)"],
             per_point),
            ("Per case", ["case", "steady heap angle, fit (deg)", "steady chord angle (deg)",
                          "reservoir mass left (% of feedstock)",
                          "(% of pocket)", "mean D of the feedstock (um)", "reservoir mean D after (um)", "bed mean D (um)",
                          "bed thickness first / last 3 (um)", "rel. density first 3 / middle / last 3",
                          "bed particles", "crushed", "wall (min)"], per_case)]


def calibrated_values(summary):
    """"name = value, ..." of the calibrated powder parameters, read from the resolved config."""
    keys = summary.get("calibration_parameters", [])
    try:
        import yaml
        powder = yaml.safe_load(summary["config"])["materials"]["powder"]
        return ", ".join(f"{k} = {powder[k]:.4g}" for k in keys)
    except Exception:  # no python3-yaml: the names alone
        return ", ".join(keys)


def section(d, out_dir, prefix):
    summary, results = plot_spreading.load(d)
    groups = summary["cases"]
    figures = []
    prof = f"{prefix}profiles.png"
    draw_profiles(groups, os.path.join(out_dir, prof))
    figures.append((prof, "Bed along x, per sub-region of the deposition zone (paper Fig. 8c-e): relative "
                          "density, effective layer thickness (dashed: the layer gap) and mean diameter, mean "
                          "with error bars of the sample std over the seeds, one line per (speed, gap); and the "
                          "mass left in the reservoir."))
    side = f"{prefix}side_views.png"
    if draw_side_views(d, groups, results, os.path.join(out_dir, side)):
        figures.append((side, "Side views (x-z, all y) of the final state of the first seed of every (speed, "
                              "gap), markers to scale and coloured by diameter (paper Fig. 6, 8a-b); grey: the "
                              "tables, the reservoir floor and the build plate."))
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
        fig.savefig(os.path.join(out_dir, png), dpi=80)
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
    return {"title": "Spreading study", "source": d, "warnings": list(summary.get("calibration_warnings") or []),
            "figures": figures, "notes": notes,
            "tables": tables(summary, spreading_table.case_rows(d))}
