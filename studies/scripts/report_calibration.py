"""The calibration part of `powderbed report` (report.py): from a `powderbed calibrate` folder
(DIR/summary.json and DIR/evaluations/NNNN.json) the response surfaces of both angles over the two
free parameters with the evaluated points, the targets and the optimum (as the paper's Fig. 3),
the convergence of the search, and the tables of the fitted set.
"""
import glob
import json
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import matplotlib.tri as mtri  # noqa: E402
import numpy as np  # noqa: E402

ANGLES = ("repose", "slip")
# Axis labels and display scales (files are SI; k reads better in kJ/m3).
LABELS = {"sliding_friction": ("sliding friction mu_s", 1.0),
          "rolling_friction": ("rolling friction mu_r", 1.0),
          "cohesion_energy_density": ("cohesion energy density k [kJ/m3]", 1e-3),
          "restitution": ("restitution e", 1.0),
          "youngs_modulus": ("Young's modulus [GPa]", 1e-9)}
UNITS = {"cohesion_energy_density": "J/m3", "youngs_modulus": "Pa", "density": "kg/m3"}
PHASE_MARKERS = {"grid": "s", "design": "s", "surrogate": "o", "nlopt": "^"}


def label_of(name):
    return LABELS.get(name, (name, 1.0))


def is_calibration_dir(d):
    path = os.path.join(d, "summary.json")
    if not os.path.isfile(path) or not glob.glob(os.path.join(d, "evaluations", "*.json")):
        return False
    with open(path) as fh:
        summary = json.load(fh)
    return "parameters" in summary and "targets" in summary


def load(d):
    """The summary and this calibration's evaluations in file order (evaluations of another
    experiment config or other seeds, left in the folder by an earlier run, are left out, as the
    search itself leaves them out)."""
    with open(os.path.join(d, "summary.json")) as fh:
        summary = json.load(fh)
    evals = []
    for path in sorted(glob.glob(os.path.join(d, "evaluations", "*.json"))):
        with open(path) as fh:
            e = json.load(fh)
        if e.get("experiment_hash") == summary.get("experiment_hash") and e.get("seeds") == summary.get("seeds"):
            evals.append(e)
    evals.sort(key=lambda e: e["index"])
    return summary, evals


def relative_errors(summary, e):
    return [(e[f"{a}_angle_deg"] - summary["targets"][a]["angle_deg"]) / summary["targets"][a]["angle_deg"]
            for a in ANGLES]


# ---------------------------------------------------------------- response surfaces

def surface_terms(n_points):
    """Terms of the least-squares surface in the normalised parameters (u, v): the quadratic of
    the surrogate search when there are enough points, fewer terms otherwise."""
    if n_points >= 6:
        return "quadratic", lambda u, v: [np.ones_like(u), u, v, u * u, u * v, v * v]
    if n_points >= 4:
        return "bilinear", lambda u, v: [np.ones_like(u), u, v, u * v]
    return "linear", lambda u, v: [np.ones_like(u), u, v]


def fit_surface(u, v, y):
    kind, terms = surface_terms(len(y))
    coef, *_ = np.linalg.lstsq(np.stack(terms(u, v), axis=1), y, rcond=None)
    return kind, lambda uu, vv: sum(c * t for c, t in zip(coef, terms(uu, vv)))


def unique_points(u, v, y):
    """Evaluations at the same point (a rerun, a proposal on a design point) averaged."""
    keys = {}
    for ui, vi, yi in zip(u, v, y):
        keys.setdefault((round(ui, 6), round(vi, 6)), []).append(yi)
    pts = np.array(list(keys.keys()))
    return pts[:, 0], pts[:, 1], np.array([np.mean(vals) for vals in keys.values()])


def quadratic_surface(u, v, y, gu, gv):
    """The least-squares quadratic of the surrogate search on the grid, or None where it cannot be
    trusted: fewer than 9 distinct points (a 3 x 3 design), or an excursion beyond the evaluated
    range by more than 10 % of it (a quadratic through a few clustered points swings far outside
    the angles actually measured)."""
    uu, vv, yy = unique_points(u, v, y)
    if len(yy) < 9:
        return None
    kind, f = fit_surface(uu, vv, yy)
    z = f(gu, gv)
    span = yy.max() - yy.min()
    return z if yy.min() - 0.1 * span <= z.min() and z.max() <= yy.max() + 0.1 * span else None


def interpolated_surface(u, v, y, gu, gv):
    """Linear interpolation on the Delaunay triangles of the evaluations (masked outside their
    hull), or None when they span no triangle."""
    uu, vv, yy = unique_points(u, v, y)
    if len(yy) < 3:
        return None
    try:
        z = mtri.LinearTriInterpolator(mtri.Triangulation(uu, vv), yy)(gu, gv)
    except (RuntimeError, ValueError):  # collinear points
        return None
    return z if np.ma.count(z) > 0 else None


def surfaces(u, v, angles, gu, gv):
    """(description, {angle: values on the grid}), the same method for both angles."""
    quad = {a: quadratic_surface(u, v, y, gu, gv) for a, y in angles.items()}
    if all(z is not None for z in quad.values()):
        return "least-squares quadratic fit to the evaluations", quad
    interp = {a: interpolated_surface(u, v, y, gu, gv) for a, y in angles.items()}
    if all(z is not None for z in interp.values()):
        return "linear interpolation between the evaluations (Delaunay triangles)", interp
    fits = {a: fit_surface(*unique_points(u, v, y)) for a, y in angles.items()}
    return "least-squares fit to the evaluations", {a: f(gu, gv) for a, (_, f) in fits.items()}


def target_contours(ax, gx, gy, z, target, color, width):
    """The target level (solid) and +- its uncertainty (dashed), where the surface reaches them."""
    t, dt = target["angle_deg"], target["uncertainty_deg"]
    for level, style, w in ((t, "-", width), (t - dt, "--", 0.7), (t + dt, "--", 0.7)):
        if np.ma.min(z) < level < np.ma.max(z):
            ax.contour(gx, gy, z, levels=[level], colors=color, linestyles=style, linewidths=w)


def draw_surfaces(summary, evals, out_png):
    """Filled contours of the fitted angle over the two free parameters, its target as a black
    contour (dashed: +- its uncertainty), the other angle's target in green (where both meet is
    the solution), the evaluations numbered, the optimum as a red star."""
    names = evals[0]["parameter_names"]
    bounds = [(summary["parameters"][n]["lower"], summary["parameters"][n]["upper"]) for n in names]
    (l0, s0), (l1, s1) = label_of(names[0]), label_of(names[1])
    x = np.array([e["parameters"] for e in evals], dtype=float)
    u = (x[:, 0] - bounds[0][0]) / (bounds[0][1] - bounds[0][0])
    v = (x[:, 1] - bounds[1][0]) / (bounds[1][1] - bounds[1][0])
    gu, gv = np.meshgrid(np.linspace(0, 1, 120), np.linspace(0, 1, 120))
    gx = (bounds[0][0] + gu * (bounds[0][1] - bounds[0][0])) * s0
    gy = (bounds[1][0] + gv * (bounds[1][1] - bounds[1][0])) * s1
    pad_x, pad_y = 0.04 * (gx.max() - gx.min()), 0.04 * (gy.max() - gy.min())
    best = [summary["parameters"][n]["value"] for n in names]
    method, grids = surfaces(u, v, {a: np.array([e[f"{a}_angle_deg"] for e in evals]) for a in ANGLES}, gu, gv)
    fig, axes = plt.subplots(1, 2, figsize=(13, 5.6))
    for ax, a in zip(axes, ANGLES):
        other = ANGLES[1 - ANGLES.index(a)]
        z = grids[a]
        cf = ax.contourf(gx, gy, z, levels=15, cmap="coolwarm")
        fig.colorbar(cf, ax=ax, label=f"angle of {a} [deg]")
        target_contours(ax, gx, gy, z, summary["targets"][a], "k", 1.8)
        target_contours(ax, gx, gy, grids[other], summary["targets"][other], "limegreen", 1.4)
        for phase, marker in PHASE_MARKERS.items():
            sel = [i for i, e in enumerate(evals) if e.get("phase") == phase]
            if sel:
                ax.scatter(x[sel, 0] * s0, x[sel, 1] * s1, c="w", edgecolors="k", marker=marker, s=40,
                           label=f"{phase} evaluations", zorder=3, clip_on=False)
        for ui, vi, text in point_labels(evals, u, v, a):
            right = ui > 0.85  # labels of points on the right edge go to their left
            xi = (bounds[0][0] + ui * (bounds[0][1] - bounds[0][0])) * s0
            yi = (bounds[1][0] + vi * (bounds[1][1] - bounds[1][0])) * s1
            ax.annotate(text, (xi, yi), textcoords="offset points", xytext=(-5 if right else 5, -10 if vi > 0.9 else 4),
                        ha="right" if right else "left", fontsize=7, annotation_clip=False, zorder=5)
        ax.scatter([best[0] * s0], [best[1] * s1], marker="*", s=260, c="red", edgecolors="k", zorder=4,
                   label="optimum (best evaluation)", clip_on=False)
        ax.set(xlabel=l0, ylabel=l1, xlim=(gx.min() - pad_x, gx.max() + pad_x),
               ylim=(gy.min() - pad_y, gy.max() + pad_y))
        t, o = summary["targets"][a], summary["targets"][other]
        ax.set_title(f"Angle of {a}: target {t['angle_deg']:g} +- {t['uncertainty_deg']:g} deg (black);\n"
                     f"green: target of the {other} angle, {o['angle_deg']:g} deg", fontsize=10)
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=len(labels), fontsize=8)
    fig.tight_layout(rect=(0, 0.06, 1, 1))
    fig.savefig(out_png, dpi=100)
    plt.close(fig)
    return method


def point_labels(evals, u, v, angle):
    """One label per cluster of evaluations closer than 3 % of the box: "i,j: angle(s)"."""
    clusters = []
    for e, ui, vi in zip(evals, u, v):
        for c in clusters:
            if abs(c[0] - ui) < 0.03 and abs(c[1] - vi) < 0.03:
                c[2].append(e)
                break
        else:
            clusters.append((ui, vi, [e]))
    out = []
    for ui, vi, es in clusters:
        values = [e[f"{angle}_angle_deg"] for e in es]
        text = f"{min(values):.1f}" if max(values) - min(values) < 0.05 else f"{min(values):.1f}-{max(values):.1f}"
        out.append((ui, vi, ",".join(str(e["index"]) for e in es) + ": " + text))
    return out


def draw_curves(summary, evals, out_png):
    """One free parameter: both angles against it, with the targets and the optimum."""
    name = evals[0]["parameter_names"][0]
    label, scale = label_of(name)
    x = np.array([e["parameters"][0] for e in evals]) * scale
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.2))
    for ax, a in zip(axes, ANGLES):
        y = np.array([e[f"{a}_angle_deg"] for e in evals])
        order = np.argsort(x)
        ax.plot(x[order], y[order], "o-", color="C0", label="evaluations")
        ax.axhline(summary["targets"][a]["angle_deg"], color="k", label="target")
        ax.axvline(summary["parameters"][name]["value"] * scale, color="red", ls="--", label="optimum")
        ax.set(xlabel=label, ylabel=f"angle of {a} [deg]", title=f"Angle of {a}")
        ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out_png, dpi=100)
    plt.close(fig)
    return ["evaluations"]


# ---------------------------------------------------------------- convergence

def tolerance_rel(summary):
    try:
        import yaml
        return float(yaml.safe_load(summary["config"])["search"]["tolerance_rel"])
    except Exception:  # no python3-yaml, or the config has no such key: no line drawn
        return None


def draw_convergence(summary, evals, out_png):
    n = np.array([e["index"] for e in evals])
    obj = np.array([e["objective"] for e in evals])
    err = np.array([relative_errors(summary, e) for e in evals]) * 100
    fig, (ax0, ax1) = plt.subplots(1, 2, figsize=(12, 4.2))
    ax0.semilogy(n, np.maximum(obj, 1e-12), "o", color="C0", label="objective of the evaluation")
    ax0.semilogy(n, np.maximum(np.minimum.accumulate(obj), 1e-12), "-", color="C3", label="best so far")
    ax0.set(xlabel="evaluation number", ylabel="objective (weighted sum of squared relative errors)",
            title="Convergence of the search")
    for a, color in zip(ANGLES, ("C0", "C1")):
        k = ANGLES.index(a)
        ax1.plot(n, np.abs(err[:, k]), "o-", color=color, label=f"|relative error| of {a}")
    tol = tolerance_rel(summary)
    if tol is not None:
        ax1.axhline(tol * 100, color="k", ls="--", lw=0.8, label=f"tolerance {tol * 100:g} %")
    ax1.set(xlabel="evaluation number", ylabel="|angle - target| / target [%]", title="Relative errors")
    ax1.set_yscale("log")
    best = summary.get("best_evaluation")
    for ax in (ax0, ax1):
        for phase_change in [e["index"] for p, e in zip(evals, evals[1:]) if p.get("phase") != e.get("phase")]:
            ax.axvline(phase_change - 0.5, color="0.7", lw=0.8)
        if best is not None:
            ax.axvline(best, color="red", ls=":", lw=1, label="best evaluation")
        ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out_png, dpi=100)
    plt.close(fig)


# ---------------------------------------------------------------- tables

def fmt(v, f="%.4g"):
    return "n/a" if v is None else f % v


def tables(summary, evals):
    params = [[name, UNITS.get(name, ""), fmt(p["value"]), fmt(p["std"], "%.3g"), f"[{p['lower']:g}, {p['upper']:g}]"]
              for name, p in summary["parameters"].items()]
    params += [[name, UNITS.get(name, ""), fmt(v), "fixed", ""] for name, v in summary.get("fixed_parameters", {}).items()]
    angles = []
    for a in ANGLES:
        p, t = summary["predicted"][a], summary["targets"][a]
        angles.append([a, f"{p['angle_deg']:.2f} +- {p['replicate_std_deg']:.2f}",
                       f"{t['angle_deg']:.2f} +- {t['uncertainty_deg']:.2f}",
                       f"{summary['relative_error'][a] * 100:+.2f} %"])
    info = [["strategy", summary["strategy"]], ["seeds", ", ".join(str(s) for s in summary["seeds"])],
            ["evaluations", f"{summary['evaluations']} ({summary['evaluations_computed']} computed, "
                            f"{summary['evaluations_reused']} reused)"],
            ["objective", fmt(summary["objective"])], ["best evaluation", str(summary["best_evaluation"])],
            ["condition number", fmt(summary.get("condition_number"), "%.3g")],
            ["converged", str(summary["converged"])], ["stop reason", summary["stop_reason"]]]
    info += [["note", n] for n in summary.get("notes", [])]
    names = evals[0]["parameter_names"] if evals else []
    rows = [[str(e["index"]), e.get("phase", "")] + [fmt(v) for v in e["parameters"]] +
            [f"{e['repose_angle_deg']:.2f}", f"{e['slip_angle_deg']:.2f}", fmt(e["objective"]),
             f"{e.get('wall_time_s', 0):.0f}"] for e in evals]
    return [("Fitted parameters (std from the Jacobian of the response surface, replicate and measurement noise)",
             ["parameter", "unit", "value", "std", "bounds"], params),
            ("Predicted against target angles", ["angle", "predicted (deg) +- replicate std", "target (deg)",
                                                 "relative error"], angles),
            ("Search", ["", ""], info),
            ("Evaluations", ["#", "phase"] + names + ["repose (deg)", "slip (deg)", "objective", "wall (s)"], rows)]


def section(d, out_dir, prefix):
    """Draws the figures into out_dir; returns the section for report_html.page."""
    summary, evals = load(d)
    figures = []
    n_free = len(evals[0]["parameter_names"]) if evals else 0
    surf = f"{prefix}surfaces.png"
    if n_free == 2 and len(evals) >= 3:
        method = draw_surfaces(summary, evals, os.path.join(out_dir, surf))
        figures.append((surf, "Response surfaces of the angle of repose (left) and the slipping angle (right) "
                              f"over the free parameters: filled contours of the {method}, in the normalised "
                              "parameters; the evaluations numbered (coincident ones together), with the ""evaluated angle; the "
                              "target as the black contour (dashed: +- its uncertainty), the other angle's target in "
                              "green (the two targets meet at the solution), the optimum as the red star."))
    elif n_free == 1:
        draw_curves(summary, evals, os.path.join(out_dir, surf))
        figures.append((surf, "Both angles against the free parameter, with the targets and the optimum."))
    conv = f"{prefix}convergence.png"
    draw_convergence(summary, evals, os.path.join(out_dir, conv))
    figures.append((conv, "Convergence: the objective of every evaluation and the best so far (left), the "
                          "relative errors of both angles (right); grey lines separate the phases of the search "
                          "(grid, start point, surrogate steps), the red dotted line marks the best evaluation."))
    return {"title": "Calibration", "source": d, "figures": figures, "tables": tables(summary, evals)}
