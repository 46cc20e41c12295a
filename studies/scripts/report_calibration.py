"""The calibration part of `powderbed report` (report.py): from a `powderbed calibrate` folder
(DIR/summary.json and DIR/evaluations/NNNN.json) a short verdict with the calibration's notes, the
response surfaces of both angles over the two free parameters with the evaluated points, the targets
and the optimum (as the paper's Fig. 3), or the family of solutions when there are more free
parameters than targets, the convergence of the search, and the tables of the fitted set.

An angle that no seed could measure (a repose pile too flat for the fit, say) is null in the files:
it is "not measurable" here, left out of that angle's surface and drawn as a black x.
"""
import glob
import itertools
import json
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import matplotlib.tri as mtri  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.transforms import Bbox  # noqa: E402

ANGLES = ("repose", "slip")
# Axis labels and display scales (files are SI; k reads better in kJ/m³).
LABELS = {"sliding_friction": ("sliding friction $\\mu_\\mathrm{s}$", 1.0),
          "rolling_friction": ("rolling friction $\\mu_\\mathrm{r}$", 1.0),
          "cohesion_energy_density": ("cohesion energy density k [kJ/m³]", 1e-3),
          "restitution": ("restitution e", 1.0),
          "youngs_modulus": ("Young's modulus [GPa]", 1e-9)}
# The tables' and the verdict's units: those of the axes.
UNITS = {"cohesion_energy_density": ("kJ/m³", 1e-3), "youngs_modulus": ("GPa", 1e-9), "density": ("kg/m³", 1.0)}
PHASE_MARKERS = {"design": "s", "grid": "s", "start": "P", "newton": "D", "surrogate": "o", "nlopt": "^"}
OTHER_PHASE_MARKER = "v"  # a phase this script does not know yet
NOT_MEASURABLE = "not measurable"
DEFAULT_TOLERANCE_REL = 0.04  # search.tolerance_rel when the config does not set it (calibrate.hpp)
# No text under 9 pt in the figures.
RC = {"font.size": 10, "axes.titlesize": 10, "axes.labelsize": 10, "xtick.labelsize": 9, "ytick.labelsize": 9,
      "legend.fontsize": 9, "figure.titlesize": 11}
LABEL_PT = 9  # the point labels


def label_of(name):
    return LABELS.get(name, (name, 1.0))


class InputError(Exception):
    """A results file the report cannot use. str() is one line, `PATH: expected ..., got ...` or
    `PATH: KEY: expected ..., got ...`, as the commands' bad-input errors (io/input_error.hpp);
    report.py prints it after "powderbed: error: " and exits with 2 (bad input)."""

    def __init__(self, path, expected, got, key=""):
        text = f"{path}: " + (f"{key}: " if key else "") + f"expected {expected}, got {got}"
        super().__init__(" ".join(text.splitlines()))


def json_kind(v):
    """What a JSON value is, for a message."""
    if isinstance(v, dict):
        return "a JSON object"
    if isinstance(v, list):
        return "a JSON list"
    if isinstance(v, str):
        return "a JSON string"
    if isinstance(v, bool):
        return f"{'true' if v else 'false'}"
    if v is None:
        return "null"
    return f"the number {v!r}"


def read_json_object(path, what):
    """The JSON object in the file at path; InputError naming path when the file cannot be read or
    is not one. `what` says what the file should hold, e.g. "the calibration's summary"."""
    expected = f"{what} (a JSON object)"
    if os.path.isdir(path):
        raise InputError(path, expected, "a directory")
    try:
        with open(path, encoding="utf-8") as fh:
            text = fh.read()
    except UnicodeDecodeError:
        raise InputError(path, expected, "a file that is not UTF-8 text") from None
    except OSError as e:
        raise InputError(path, expected, f"a file that cannot be read ({e.strerror or 'error ' + str(e.errno)})") from None
    if not text.strip():
        raise InputError(path, expected, "an empty file")
    try:
        value = json.loads(text)
    except json.JSONDecodeError as e:
        raise InputError(path, expected, f"text that is not JSON ({e.msg} at line {e.lineno}, column {e.colno})") from None
    except (ValueError, RecursionError):
        raise InputError(path, expected, "text that is not JSON (nested too deep, or a number out of range)") from None
    if not isinstance(value, dict):
        raise InputError(path, expected, json_kind(value))
    return value


def is_calibration_dir(d):
    """True when d holds summary.json and evaluations/*.json, the summary one of a calibration; an
    InputError when that summary.json is not a JSON object."""
    path = os.path.join(d, "summary.json")
    if not os.path.isfile(path) or not glob.glob(os.path.join(d, "evaluations", "*.json")):
        return False
    summary = read_json_object(path, "a calibration's summary")
    return "parameters" in summary and "targets" in summary


def is_number(v):
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def require(path, record, key, expected, ok, where=""):
    """InputError at path, naming where + key, unless record[key] is there and ok(value)."""
    if key not in record:
        raise InputError(path, expected, "nothing", where + key)
    if not ok(record[key]):
        raise InputError(path, expected, json_kind(record[key]), where + key)
    return record[key]


def check_summary(path, summary):
    """InputError naming the key when the summary lacks what the report reads (as calibrate writes
    it: calibration/calibrate_report.cpp)."""
    is_object = lambda v: isinstance(v, dict)  # noqa: E731
    require(path, summary, "parameters", "a JSON object of the fitted parameters", is_object)
    for name, p in summary["parameters"].items():
        require(path, summary["parameters"], name, "a JSON object of the parameter's value and bounds", is_object,
                "parameters.")
        for key in ("value", "lower", "upper"):
            require(path, p, key, "a number", is_number, f"parameters.{name}.")
    require(path, summary, "targets", "a JSON object of the target angles", is_object)
    require(path, summary, "predicted", "a JSON object of the predicted angles", is_object)
    for a in ANGLES:
        t = require(path, summary["targets"], a, "a JSON object", is_object, "targets.")
        require(path, t, "angle_deg", "a target angle in degrees (a number > 0)", lambda v: is_number(v) and v > 0,
                f"targets.{a}.")
        require(path, t, "uncertainty_deg", "a number", is_number, f"targets.{a}.")
        require(path, summary["predicted"], a, "a JSON object", is_object, "predicted.")
    require(path, summary, "strategy", "the search strategy (a string)", lambda v: isinstance(v, str))
    require(path, summary, "seeds", "a JSON list of seeds", lambda v: isinstance(v, list))
    for key in ("evaluations", "evaluations_computed", "evaluations_reused"):
        require(path, summary, key, "a count (a number)", is_number)


def check_evaluation(path, e):
    """InputError naming the key when an evaluation of this calibration lacks what the report reads
    (as calibrate writes it: calibration/calibrate_store.cpp)."""
    require(path, e, "index", "the evaluation's number (an integer)",
            lambda v: isinstance(v, int) and not isinstance(v, bool))
    names = require(path, e, "parameter_names", "a JSON list of the parameters' names", lambda v: isinstance(v, list))
    require(path, e, "parameters", f"a JSON list of {len(names)} numbers",
            lambda v: isinstance(v, list) and len(v) == len(names) and all(is_number(x) for x in v))


def load(d):
    """The summary and this calibration's evaluations in file order (evaluations of another
    experiment config or other seeds, left in the folder by an earlier run, are left out, as the
    search itself leaves them out). Every file is read and checked first: an InputError names the
    first one that is not what `powderbed calibrate` writes."""
    summary_path = os.path.join(d, "summary.json")
    summary = read_json_object(summary_path, "a calibration's summary")
    files = [(path, read_json_object(path, "an evaluation of the calibration"))
             for path in sorted(glob.glob(os.path.join(d, "evaluations", "*.json")))]
    evals = []
    for path, e in files:
        if e.get("experiment_hash") == summary.get("experiment_hash") and e.get("seeds") == summary.get("seeds"):
            check_evaluation(path, e)
            evals.append(e)
    check_summary(summary_path, summary)
    evals.sort(key=lambda e: e["index"])
    return summary, evals


def number(v):
    """v as a float; None for null (not measurable), a missing value or NaN."""
    try:
        f = float(v)
    except (TypeError, ValueError):
        return None
    return f if np.isfinite(f) else None


def angle(e, a):
    """The evaluation's mean angle a in deg, None when no seed could measure it."""
    return number(e.get(f"{a}_angle_deg"))


def relative_error(summary, a, value):
    t = summary["targets"][a]["angle_deg"]
    return None if value is None else (value - t) / t


def relative_errors(summary, e):
    return [relative_error(summary, a, angle(e, a)) for a in ANGLES]


def free_names(summary, evals):
    return summary.get("parameter_names") or (evals[0]["parameter_names"] if evals else list(summary["parameters"]))


def phase_markers(evals):
    """[(phase, marker)] of the phases present, in the order of PHASE_MARKERS, then any other."""
    present = []
    for e in evals:
        if e.get("phase", "") not in present:
            present.append(e.get("phase", ""))
    known = [p for p in PHASE_MARKERS if p in present]
    return [(p, PHASE_MARKERS[p]) for p in known] + [(p, OTHER_PHASE_MARKER) for p in present if p not in known]


def phase_label(phase):
    return {"start": "start point", "": "evaluations"}.get(phase, f"{phase} evaluations")


def solution_family(summary):
    """The family of solutions as an array (points x parameters), or None when absent or empty."""
    fam = summary.get("solution_family")
    if not fam:
        return None
    try:
        arr = np.array(fam, dtype=float)
    except (TypeError, ValueError):
        return None
    return arr if arr.ndim == 2 and len(arr) > 0 else None


def legend_below(fig, axes, ncol_max=4, order=()):
    """One legend under the figure with the entries of all panels (each label once), those named in
    order first and in that order."""
    seen = {}
    for ax in np.ravel(axes):
        for h, lab in zip(*ax.get_legend_handles_labels()):
            seen.setdefault(lab, h)
    labels = [lab for lab in order if lab in seen] + [lab for lab in seen if lab not in order]
    if labels:
        fig.legend([seen[lab] for lab in labels], labels, loc="lower center", ncol=min(len(labels), ncol_max))
    return len(labels)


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
    if not keys:
        return np.zeros(0), np.zeros(0), np.zeros(0)
    pts = np.array(list(keys.keys()))
    return pts[:, 0], pts[:, 1], np.array([np.mean(vals) for vals in keys.values()])


def surrogate_surface(u, v, y, gu, gv):
    """The surrogate search's response surface (calibration/surrogate.cpp) on the grid: least squares
    over every evaluation that measured the angle (repeats included) in the normalised parameters,
    quadratic with at least 6 of them, linear with 3 to 5. Returns (kind, values), or None."""
    if len(y) < 3:
        return None
    terms = surface_terms(6 if len(y) >= 6 else 3)[1]
    coef, *_ = np.linalg.lstsq(np.stack(terms(u, v), axis=1), y, rcond=None)
    return ("quadratic" if len(y) >= 6 else "linear"), sum(c * t for c, t in zip(coef, terms(gu, gv)))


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


def surfaces(data, gu, gv, strategy=""):
    """data: {angle: (u, v, y)} of the evaluations that measured that angle. Returns (description,
    short title, {angle: values on the grid, or None when fewer than 3 distinct points measured it}).
    The surrogate strategy: the surrogate's own surfaces, the ones its search minimised. Any other
    strategy (grid, newton, nlopt) fits no surface: a linear interpolation between the evaluations,
    said to be one; a least-squares plane where the evaluations span no triangle."""
    grids = {a: None for a in data}
    ok = {a: d for a, d in data.items() if len(unique_points(*d)[2]) >= 3}
    if not ok:
        return "no surface", "no surface: fewer than three evaluations measured each angle", grids
    if strategy == "surrogate":
        fits = {a: surrogate_surface(*d, gu, gv) for a, d in ok.items()}
        grids.update({a: f[1] for a, f in fits.items()})
        kinds = sorted({f[0] for f in fits.values()})
        n = ", ".join(f"{a}: {len(d[2])}" for a, d in ok.items())
        return (f"surrogate's response surface (least-squares {' / '.join(kinds)} in the normalised parameters over "
                f"every evaluation that measured the angle, {n}; the surface the search minimised, refitted with "
                "its last evaluation)",
                f"Filled: the surrogate's {' / '.join(kinds)} response surface (the model the search used)", grids)
    interp = {a: interpolated_surface(*d, gu, gv) for a, d in ok.items()}
    grids.update({a: z for a, z in interp.items() if z is not None})
    flat = [a for a, z in interp.items() if z is None]
    for a in flat:  # collinear points: the plane through them
        _, f = fit_surface(*unique_points(*ok[a]))
        grids[a] = f(gu, gv)
    what = ("linear interpolation between the evaluations (Delaunay triangles, blank outside them): a guide to "
            f"the eye, not a model the {strategy or 'search'} search used")
    title = "Filled: linear interpolation between the evaluations (a guide to the eye, not the search's model)"
    if flat:
        what += "; " + " and ".join(flat) + ": a least-squares plane, the evaluations span no triangle"
    return what, title, grids


def target_contours(ax, gx, gy, z, target, color, width):
    """The target level (solid) and +- its uncertainty (dashed), where the surface reaches them."""
    t, dt = target["angle_deg"], target["uncertainty_deg"]
    for level, style, w in ((t, "-", width), (t - dt, "--", 0.7), (t + dt, "--", 0.7)):
        if np.ma.min(z) < level < np.ma.max(z):
            ax.contour(gx, gy, z, levels=[level], colors=color, linestyles=style, linewidths=w)


def place_labels(ax, labels, obstacles):
    """Annotates [(x, y, text)] (data coordinates) next to their points, each at the first of a few
    offsets that overlaps least the labels already placed, the obstacles [(x, y, radius in px)]
    (markers, the optimum's star) and the outside of the axes. Call after the layout is final."""
    fig = ax.figure
    renderer = fig.canvas.get_renderer()
    frame = ax.get_window_extent(renderer)
    boxes = [Bbox.from_bounds(px - r, py - r, 2 * r, 2 * r)
             for px, py, r in ((*ax.transData.transform((x, y)), r) for x, y, r in obstacles)]
    offsets = [(6, 4, "left", "bottom"), (6, -4, "left", "top"), (-6, 4, "right", "bottom"),
               (-6, -4, "right", "top"), (0, 8, "center", "bottom"), (0, -8, "center", "top"),
               (12, 8, "left", "bottom"), (12, -8, "left", "top"), (-12, 8, "right", "bottom"),
               (-12, -8, "right", "top"), (0, 16, "center", "bottom"), (0, -16, "center", "top")]

    def overlap(a, b):
        w = min(a.x1, b.x1) - max(a.x0, b.x0)
        h = min(a.y1, b.y1) - max(a.y0, b.y0)
        return w * h if w > 0 and h > 0 else 0.0

    for x, y, text in labels:
        best = None
        for k, (dx, dy, ha, va) in enumerate(offsets):
            ann = ax.annotate(text, (x, y), textcoords="offset points", xytext=(dx, dy), ha=ha, va=va,
                              fontsize=LABEL_PT, annotation_clip=False, zorder=6)
            bb = ann.get_window_extent(renderer).expanded(1.05, 1.1)
            outside = bb.width * bb.height - overlap(bb, frame)
            score = sum(overlap(bb, o) for o in boxes) + 3 * outside + 0.5 * k  # prefer the first offsets
            ann.remove()
            if best is None or score < best[0]:
                best = (score, dx, dy, ha, va, bb)
            if score < 1:
                break
        _, dx, dy, ha, va, bb = best
        ann = ax.annotate(text, (x, y), textcoords="offset points", xytext=(dx, dy), ha=ha, va=va,
                          fontsize=LABEL_PT, annotation_clip=False, zorder=6)
        ann.set_bbox(dict(boxstyle="square,pad=0.05", fc="white", ec="none", alpha=0.55))
        boxes.append(bb)


def point_labels(evals, u, v, a):
    """One label per cluster of evaluations closer than 3 % of the box: "i,j: angle(s)", "—" for
    an angle that none of them could measure."""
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
        values = [angle(e, a) for e in es if angle(e, a) is not None]
        if not values:
            text = "—"
        elif max(values) - min(values) < 0.05:
            text = f"{min(values):.1f}"
        else:
            text = f"{min(values):.1f}-{max(values):.1f}"
        out.append((ui, vi, ",".join(str(e["index"]) for e in es) + ": " + text))
    return out


def draw_surfaces(summary, evals, out_png):
    """Filled contours of the fitted angle over the two free parameters (from the evaluations that
    measured it), its target as a black contour (dashed: +- its uncertainty), the other angle's
    target in green (where both meet is the solution), the evaluations numbered, those that could
    not measure the angle as black x, the optimum as a red star. Returns (method, [angles without
    a surface], whether the family of solutions is drawn)."""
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
    measured = {a: np.array([angle(e, a) is not None for e in evals]) for a in ANGLES}
    data = {a: (u[measured[a]], v[measured[a]], np.array([angle(e, a) for e in evals if angle(e, a) is not None]))
            for a in ANGLES}
    method, title, grids = surfaces(data, gu, gv, summary.get("strategy", ""))
    family = solution_family(summary)
    if family is not None and family.shape[1] != 2:
        family = None
    with plt.rc_context(RC):
        fig, axes = plt.subplots(1, 2, figsize=(13, 6.2))
        pending = []  # (axes, labels, obstacles), placed once the layout is final
        for ax, a in zip(axes, ANGLES):
            other = ANGLES[1 - ANGLES.index(a)]
            z = grids[a]
            if z is not None:
                cf = ax.contourf(gx, gy, z, levels=15, cmap="coolwarm")
                fig.colorbar(cf, ax=ax, label=f"angle of {a} [deg]")
                target_contours(ax, gx, gy, z, summary["targets"][a], "k", 1.8)
            else:  # the colour bar's room kept, so that both panels have the same size
                fig.colorbar(plt.cm.ScalarMappable(cmap="coolwarm"), ax=ax).ax.set_visible(False)
            if grids[other] is not None:
                target_contours(ax, gx, gy, grids[other], summary["targets"][other], "limegreen", 1.4)
            if family is not None:
                ax.plot(family[:, 0] * s0, family[:, 1] * s1, "-", color="magenta", lw=2, zorder=2,
                        label="family of solutions (model)")
            obstacles = []
            for phase, marker in phase_markers(evals):
                sel = [i for i, e in enumerate(evals) if e.get("phase", "") == phase and measured[a][i]]
                if sel:
                    ax.scatter(x[sel, 0] * s0, x[sel, 1] * s1, c="w", edgecolors="k", marker=marker, s=40,
                               label=phase_label(phase), zorder=3, clip_on=False)
            lost = np.flatnonzero(~measured[a])
            if len(lost):
                ax.scatter(x[lost, 0] * s0, x[lost, 1] * s1, c="k", marker="x", s=60, linewidths=2,
                           label="angle not measurable", zorder=3, clip_on=False)
            obstacles += [(xi * s0, yi * s1, 5) for xi, yi in x]
            ax.scatter([best[0] * s0], [best[1] * s1], marker="*", s=260, c="red", edgecolors="k", zorder=4,
                       label="optimum (best evaluation)", clip_on=False)
            obstacles.append((best[0] * s0, best[1] * s1, 12))
            ax.set(xlabel=l0, ylabel=l1, xlim=(gx.min() - pad_x, gx.max() + pad_x),
                   ylim=(gy.min() - pad_y, gy.max() + pad_y))
            t, o = summary["targets"][a], summary["targets"][other]
            ax.set_title(f"Angle of {a}: target {t['angle_deg']:g} ± {t['uncertainty_deg']:g} deg (black);\n"
                         f"green: target of the {other} angle, {o['angle_deg']:g} deg" +
                         ("" if z is not None else f"\nno surface: fewer than three evaluations measured the {a} angle"))
            labels = [((bounds[0][0] + ui * (bounds[0][1] - bounds[0][0])) * s0,
                       (bounds[1][0] + vi * (bounds[1][1] - bounds[1][0])) * s1, text)
                      for ui, vi, text in point_labels(evals, u, v, a)]
            # The labels nearest the optimum first: they get the free places around the star, the
            # others make way for them.
            bu, bv = [(best[k] - bounds[k][0]) / (bounds[k][1] - bounds[k][0]) for k in (0, 1)]
            labels.sort(key=lambda lab: ((lab[0] / s0 - bounds[0][0]) / (bounds[0][1] - bounds[0][0]) - bu) ** 2 +
                        ((lab[1] / s1 - bounds[1][0]) / (bounds[1][1] - bounds[1][0]) - bv) ** 2)
            pending.append((ax, labels, obstacles))
        order = [phase_label(p) for p, _ in phase_markers(evals)] + [
            "family of solutions (model)", "angle not measurable", "optimum (best evaluation)"]
        n = legend_below(fig, axes, ncol_max=6, order=order)
        fig.suptitle(title)
        fig.tight_layout(rect=(0, 0.05 if n <= 6 else 0.09, 1, 1))
        for ax, labels, obstacles in pending:  # after the layout: overlaps measured where they are drawn
            place_labels(ax, labels, obstacles)
        fig.savefig(out_png, dpi=100)
        plt.close(fig)
    return method, [a for a in ANGLES if grids[a] is None], family is not None


def draw_curves(summary, evals, out_png):
    """One free parameter: both angles against it, with the targets and the optimum; evaluations
    that could not measure an angle as black x on the bottom of its panel."""
    name = evals[0]["parameter_names"][0]
    label, scale = label_of(name)
    x = np.array([e["parameters"][0] for e in evals]) * scale
    with plt.rc_context(RC):
        fig, axes = plt.subplots(1, 2, figsize=(12, 4.4))
        for ax, a in zip(axes, ANGLES):
            y = np.array([np.nan if angle(e, a) is None else angle(e, a) for e in evals])
            m = np.isfinite(y)
            order = np.argsort(x[m])
            ax.plot(x[m][order], y[m][order], "o-", color="C0", label="evaluations")
            if (~m).any():
                ax.plot(x[~m], np.full((~m).sum(), 0.03), "x", color="k", ms=8, mew=2, clip_on=False,
                        transform=ax.get_xaxis_transform(), label="angle not measurable")
            ax.axhline(summary["targets"][a]["angle_deg"], color="k", label="target")
            ax.axvline(summary["parameters"][name]["value"] * scale, color="red", ls="--", label="optimum")
            ax.set(xlabel=label, ylabel=f"angle of {a} [deg]", title=f"Angle of {a}")
            ax.legend()
        fig.tight_layout()
        fig.savefig(out_png, dpi=100)
        plt.close(fig)
    return ["evaluations"]


def draw_family(summary, evals, out_png):
    """More free parameters than targets: the family of solutions (the parameter sets where the
    model meets both targets) as a line in every pairwise projection, the evaluations as points,
    the best point as a red star."""
    names = free_names(summary, evals)
    family = solution_family(summary)
    x = np.array([e["parameters"] for e in evals], dtype=float)
    best = [summary["parameters"][n]["value"] for n in names]
    lost = np.array([any(angle(e, a) is None for a in ANGLES) for e in evals])
    pairs = list(itertools.combinations(range(len(names)), 2))
    cols = min(3, len(pairs))
    rows = (len(pairs) + cols - 1) // cols
    with plt.rc_context(RC):
        fig, axes = plt.subplots(rows, cols, figsize=(5.2 * cols, 4.8 * rows + 0.6), squeeze=False)
        for ax, (i, j) in zip(axes.flat, pairs):
            (li, si), (lj, sj) = label_of(names[i]), label_of(names[j])
            ax.plot(family[:, i] * si, family[:, j] * sj, "-", color="magenta", lw=2.2, zorder=2,
                    label="family of solutions (model meets both targets)")
            ax.plot(family[[0, -1], i] * si, family[[0, -1], j] * sj, "o", color="magenta", ms=4, zorder=2)
            for phase, marker in phase_markers(evals):
                sel = [k for k, e in enumerate(evals) if e.get("phase", "") == phase and not lost[k]]
                if sel:
                    ax.scatter(x[sel, i] * si, x[sel, j] * sj, c="w", edgecolors="k", marker=marker, s=40,
                               label=phase_label(phase), zorder=3, clip_on=False)
            if lost.any():
                ax.scatter(x[lost, i] * si, x[lost, j] * sj, c="k", marker="x", s=60, linewidths=2,
                           label="an angle not measurable", zorder=3, clip_on=False)
            ax.scatter([best[i] * si], [best[j] * sj], marker="*", s=260, c="red", edgecolors="k", zorder=4,
                       label="optimum (best evaluation)", clip_on=False)
            (lo_i, hi_i), (lo_j, hi_j) = [(summary["parameters"][names[k]]["lower"] * s,
                                           summary["parameters"][names[k]]["upper"] * s)
                                          for k, s in ((i, si), (j, sj))]
            pi, pj = 0.04 * (hi_i - lo_i), 0.04 * (hi_j - lo_j)
            ax.set(xlabel=li, ylabel=lj, xlim=(lo_i - pi, hi_i + pi), ylim=(lo_j - pj, hi_j + pj))
            ax.grid(color="0.9", lw=0.6)
        for ax in axes.flat[len(pairs):]:
            ax.set_visible(False)
        model = summary.get("jacobian_source") or "the model"
        fig.suptitle(f"Family of solutions: the parameter values that meet both targets according to the {model}, "
                     "in pairwise projections")
        n = legend_below(fig, axes, ncol_max=3, order=["family of solutions (model meets both targets)"] + [
            phase_label(p) for p, _ in phase_markers(evals)] + ["an angle not measurable", "optimum (best evaluation)"])
        fig.tight_layout(rect=(0, 0.06 if n <= 3 else 0.11, 1, 1))
        fig.savefig(out_png, dpi=100)
        plt.close(fig)


# ---------------------------------------------------------------- convergence

def tolerance_rel(summary):
    """search.tolerance_rel of the calibration's config, DEFAULT_TOLERANCE_REL when it sets none
    (or python3-yaml is missing)."""
    try:
        import yaml
        return float(yaml.safe_load(summary["config"])["search"]["tolerance_rel"])
    except Exception:
        return DEFAULT_TOLERANCE_REL


def draw_convergence(summary, evals, out_png):
    n = np.array([e["index"] for e in evals])
    obj = np.array([np.nan if number(e.get("objective")) is None else number(e.get("objective")) for e in evals])
    err = np.array([[np.nan if r is None else r for r in relative_errors(summary, e)] for e in evals]) * 100
    with plt.rc_context(RC):
        fig, (ax0, ax1) = plt.subplots(1, 2, figsize=(12, 5.2))
        ax0.semilogy(n, np.maximum(obj, 1e-12), "o", color="C0", label="objective of the evaluation")
        ax0.semilogy(n, np.maximum(np.fmin.accumulate(obj), 1e-12), "-", color="C3", label="best so far")
        ax0.set(xlabel="evaluation number", ylabel="objective\n(weighted sum of squared relative errors)",
                title="Convergence of the search")
        any_measured = False
        for k, (a, color) in enumerate(zip(ANGLES, ("C0", "C1"))):
            m = np.isfinite(err[:, k])
            if m.any():
                any_measured = True
                ax1.plot(n[m], np.maximum(np.abs(err[m, k]), 1e-3), "o-", color=color, label=f"|relative error| of {a}")
            if (~m).any():  # on the top edge: no error to plot
                ax1.plot(n[~m], np.full((~m).sum(), 0.96 - 0.05 * k), "x", color=color, ms=8, mew=2,
                         transform=ax1.get_xaxis_transform(), clip_on=False, label=f"{a} {NOT_MEASURABLE}")
        tol = tolerance_rel(summary)
        ax1.axhline(tol * 100, color="k", ls="--", lw=0.8, label=f"tolerance {tol * 100:g} %")
        ax1.set(xlabel="evaluation number", ylabel="|angle - target| / target [%]", title="Relative errors")
        if any_measured:
            ax1.set_yscale("log")
            if np.isnan(err).any():  # a band on top, free of data, for the x of the unmeasurable angles
                lo, hi = ax1.get_ylim()
                ax1.set_ylim(lo, hi * (hi / lo) ** 0.2)
        best = summary.get("best_evaluation")
        for ax in (ax0, ax1):
            for phase_change in [e["index"] for p, e in zip(evals, evals[1:]) if p.get("phase") != e.get("phase")]:
                ax.axvline(phase_change - 0.5, color="0.7", lw=0.8)
            if best is not None:
                ax.axvline(best, color="red", ls=":", lw=1, label="best evaluation")
            ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.16), ncol=3, frameon=False)  # off the data
        fig.tight_layout()
        fig.savefig(out_png, dpi=100)
        plt.close(fig)


# ---------------------------------------------------------------- verdict and tables

def fmt(v, f="%.4g", none="n/a"):
    v = number(v) if v is not None else None
    return none if v is None else f % v


def unit_of(name):
    """(unit, scale) of a parameter in the tables and verdict, the same as in the figures' axes."""
    return UNITS.get(name, ("", 1.0))


def value_text(name, v, f="%.4g", none="n/a"):
    """A parameter's value in its display unit (kJ/m³ for k, as on the figures' axes)."""
    v = number(v)
    return none if v is None else f % (v * unit_of(name)[1])


def with_unit(text, name):
    unit = unit_of(name)[0]
    return f"{text} {unit}" if unit else text


SLIP_CHECK_INTERVAL_S, SLIP_RATE_DEG_PER_S = 2e-5, 125.0  # calibration/config.hpp's defaults


def slip_resolution(summary):
    """(step in deg, how it is made) of the slipping angle's reading: the slow ramp's tilt between
    two checks (onset.check_interval x onset.uniform_slip.rate_deg_per_s of the slip experiment's
    resolved config), the defaults where the config sets none; None without python3-yaml."""
    try:
        import yaml
    except ImportError:
        return None
    text = ((summary.get("experiments") or {}).get("slip") or {}).get("config")
    try:
        onset = (yaml.safe_load(text) or {}).get("onset") or {} if text else {}
    except Exception:
        onset = {}
    dt = number(onset.get("check_interval")) or SLIP_CHECK_INTERVAL_S
    rate = number((onset.get("uniform_slip") or {}).get("rate_deg_per_s")) or SLIP_RATE_DEG_PER_S
    how = f"the ramp's tilt between two checks: {rate:g} deg/s × {dt * 1e6:g} µs"
    if not text:
        how += "; the defaults: the slip experiment's config is not in summary.json"
    return rate * dt, how


def seed_spread(summary, evals, k, a):
    """(std over the seeds of the fitted set's angle a, number of seeds that measured it, the seeds'
    own values); the std is None with fewer than two (one seed has no spread: "n/a", not 0)."""
    best = next((e for e in evals if e["index"] == summary.get("best_evaluation")), None)
    n = len(summary.get("seeds") or [])
    values = []
    if best is not None:
        if best.get("seeds_measured"):
            n = best["seeds_measured"][k]
        values = [number(row[k]) for row in best.get("angles_per_seed_deg") or [] if len(row) > k]
        values = [v for v in values if v is not None]
    return (number(summary["predicted"][a].get("replicate_std_deg")) if n >= 2 else None), n, values


def spread_text(std, n, values=()):
    if std is None:
        return "n/a (one seed)" if n == 1 else f"n/a ({n} seeds)"
    return f"{std:.2f} deg over {n} seeds" + (f" (seeds: {', '.join(f'{v:.2f}' for v in values)})"
                                               if 2 <= len(values) <= 6 else "")


def determined_by(p):
    if "determined_by" not in p:
        return "n/a"
    return " + ".join(p["determined_by"]) if p["determined_by"] else "not determined"


def angle_cell(e, k, a):
    """An evaluation's angle: the mean, the seeds that measured it when not all did, or "not measurable"."""
    value = angle(e, a)
    if value is None:
        return NOT_MEASURABLE
    measured, seeds = (e.get("seeds_measured") or [None, None])[k], len(e.get("seeds") or [])
    return f"{value:.2f}" + (f" ({measured}/{seeds} seeds)" if measured is not None and measured < seeds else "")


def predicted_error(summary, a):
    """(predicted angle, relative error) of the fitted set, None where not measurable."""
    pred = number(summary["predicted"][a].get("angle_deg"))
    err = number((summary.get("relative_error") or {}).get(a))
    if err is None and pred is not None:
        err = relative_error(summary, a, pred)
    return pred, err


def bound_warnings(summary):
    """A fitted value within 1 % of the range from a bound that the calibration's notes do not
    mention (an older summary): said here."""
    out = []
    for name, p in summary["parameters"].items():
        lo, hi, v = number(p.get("lower")), number(p.get("upper")), number(p.get("value"))
        if None in (lo, hi, v) or hi <= lo:
            continue
        which = "lower" if v - lo <= 0.01 * (hi - lo) else "upper" if hi - v <= 0.01 * (hi - lo) else None
        if which and not any(name in n and "bound" in n for n in summary.get("notes") or []):
            out.append(with_unit(f"{name} ended at its {which} bound ({value_text(name, v)} in "
                                 f"[{value_text(name, lo, '%g')}, {value_text(name, hi, '%g')}]", name) +
                       "): the targets may want a value beyond it")
    return out


def verdict(summary, evals):
    """The few lines at the top of the section: what was fitted, how well, and whether the search converged."""
    lines = []
    parts = []
    for name, p in summary["parameters"].items():
        std = number(p.get("std"))
        parts.append(with_unit(f"{name} = {value_text(name, p['value'])}" +
                               (f" ± {value_text(name, std, '%.2g')}" if std is not None else ""), name)
                     + ("" if std is not None else " (std not determined)"))
    lines.append("Fitted: " + "; ".join(parts) + ".")
    tol = tolerance_rel(summary)
    resolution = slip_resolution(summary)
    for k, a in enumerate(ANGLES):
        t = summary["targets"][a]
        pred, err = predicted_error(summary, a)
        if pred is None:
            lines.append(f"Angle of {a}: {NOT_MEASURABLE} at the fitted values "
                         f"(target {t['angle_deg']:.2f} ± {t['uncertainty_deg']:.2f} deg).")
            continue
        within = "within" if abs(err) <= tol else "outside"
        line = (f"Angle of {a}: {pred:.2f} deg against the target {t['angle_deg']:.2f} ± "
                f"{t['uncertainty_deg']:.2f} deg, error {err * 100:+.2f} % ({within} the tolerance of "
                f"±{tol * 100:g} %); spread over the seeds {spread_text(*seed_spread(summary, evals, k, a))}")
        if a == "slip" and resolution is not None:
            line += f"; read to {resolution[0]:.2g} deg ({resolution[1]})"
        lines.append(line + ".")
    stop = summary.get("stop_reason", "")
    if summary.get("converged"):
        lines.append("The search converged" + (f" ({stop})." if stop else "."))
    else:
        lines.append("The search did not converge" + (f" ({stop})." if stop else "."))
    if len(free_names(summary, evals)) > len(ANGLES) and not any("family" in n for n in summary.get("notes") or []):
        lines.append(f"{len(free_names(summary, evals))} free parameters and {len(ANGLES)} targets: the targets do "
                     "not determine one point but a family of solutions; the values above are one member of it.")
    return lines


def tables(summary, evals):
    params = [[name, unit_of(name)[0], value_text(name, p["value"]), value_text(name, p.get("std"), "%.3g", "not determined"),
               f"[{value_text(name, p['lower'], '%g')}, {value_text(name, p['upper'], '%g')}]", determined_by(p)]
              for name, p in summary["parameters"].items()]
    params += [[name, unit_of(name)[0], value_text(name, v), "fixed", "", ""]
               for name, v in summary.get("fixed_parameters", {}).items()]
    tol = tolerance_rel(summary)
    angles = []
    for k, a in enumerate(ANGLES):
        t = summary["targets"][a]
        pred, err = predicted_error(summary, a)
        std, n, values = seed_spread(summary, evals, k, a)
        angles.append([a, NOT_MEASURABLE if pred is None else f"{pred:.2f}",
                       "" if pred is None else spread_text(std, n, values),
                       f"{t['angle_deg']:.2f} ± {t['uncertainty_deg']:.2f}",
                       NOT_MEASURABLE if err is None else f"{err * 100:+.2f} %",
                       "" if err is None else ("yes" if abs(err) <= tol else "no")])
    strategy = summary["strategy"] + (f" ({summary['nlopt_algorithm']})" if summary.get("nlopt_algorithm") else "")
    info = [["strategy", strategy], ["seeds", ", ".join(str(s) for s in summary["seeds"])],
            ["evaluations", f"{summary['evaluations']} ({summary['evaluations_computed']} computed, "
                            f"{summary['evaluations_reused']} reused)"],
            ["objective", fmt(summary.get("objective"))], ["best evaluation", str(summary.get("best_evaluation"))],
            ["uncertainty from", summary.get("jacobian_source") or "n/a"],
            ["condition number", fmt(summary.get("condition_number"), "%.3g", "not finite (a flat direction)")]]
    if "parameters_determined" in summary:
        info.append(["parameters determined", "yes" if summary["parameters_determined"] else "no"])
    if len(free_names(summary, evals)) > len(ANGLES) or summary.get("solution_family"):
        fam = summary.get("solution_family")
        info.append(["family of solutions", "absent" if fam is None else f"{len(fam)} parameter sets"])
    resolution = slip_resolution(summary)
    if resolution is not None:
        info.append(["slip angle resolution", f"{resolution[0]:.2g} deg ({resolution[1]})"])
    info += [["tolerance", f"{tol * 100:g} % relative error"],
             ["converged", "yes" if summary.get("converged") else "no"], ["stop reason", summary.get("stop_reason", "")]]
    if number(summary.get("wall_time_s")) is not None:
        info.append(["wall time", f"{summary['wall_time_s'] / 3600:.2f} h"])
    names = evals[0]["parameter_names"] if evals else []
    rows = [[str(e["index"]), e.get("phase", "")] + [value_text(n, v) for n, v in zip(names, e["parameters"])] +
            [angle_cell(e, k, a) for k, a in enumerate(ANGLES)] + [fmt(e.get("objective")),
                                                                   f"{number(e.get('wall_time_s')) or 0:.0f}"]
            for e in evals]
    source = summary.get("jacobian_source") or "response surface"
    return [(f"Fitted parameters (std from the Jacobian of the {source}, with the replicate and measurement noise; "
             "determined by: the targets that pin the parameter)",
             ["parameter", "unit", "value", "std", "bounds", "determined by"], params),
            ("Predicted against target angles", ["angle", "predicted (deg)", "std over the seeds", "target (deg)",
                                                 "relative error", f"within ±{tol * 100:g} %"], angles),
            ("Search", ["", ""], info),
            ("Evaluations", ["#", "phase"] + [f"{n} ({unit_of(n)[0]})" if unit_of(n)[0] else n for n in names] +
             [f"{a} (deg{', mean of the seeds' if len(summary.get('seeds') or []) > 1 else ''})" for a in ANGLES] +
             ["objective", "wall (s)"], rows)]


def section(d, out_dir, prefix, loaded=None):
    """Draws the figures into out_dir; returns the section for report_html.page. `loaded`: what
    load(d) returned, when the caller has read (and so checked) the files already."""
    summary, evals = loaded if loaded is not None else load(d)
    figures, notes = [], []
    n_free = len(evals[0]["parameter_names"]) if evals else 0
    surf = f"{prefix}surfaces.png"
    if n_free == 2 and len(evals) >= 3:
        method, bare, family = draw_surfaces(summary, evals, os.path.join(out_dir, surf))
        caption = ("Response surfaces of the angle of repose (left) and the slipping angle (right) over the two free "
                   f"parameters. Filled contours: the {method}, in the normalised parameters, each angle from the "
                   "evaluations that measured it")
        caption += (" (black x: evaluations where the angle was not measurable, left out of its surface)."
                    if any(angle(e, a) is None for e in evals for a in ANGLES) else ".")
        if bare:
            caption += " No surface of the " + " and ".join(bare) + " angle: fewer than three evaluations measured it."
        if summary.get("strategy") != "surrogate" and summary.get("jacobian_source"):
            caption += f" The fitted parameters' std comes from another model: the {summary['jacobian_source']}."
        caption += (" The evaluations are numbered (coincident ones together) with the evaluated angle (—: not "
                    "measurable); the target is the black contour (dashed: ± its uncertainty), the other angle's target "
                    "the green one (the two targets meet at the solution), the optimum the red star.")
        if family:
            caption += (" Magenta: the family of solutions, the parameter values that meet both targets according to "
                        "the model, so the two targets do not determine one point.")
        figures.append((surf, caption))
    elif n_free == 1:
        draw_curves(summary, evals, os.path.join(out_dir, surf))
        figures.append((surf, "Both angles against the free parameter, with the targets and the optimum"
                              + ("; black x: evaluations where that angle was not measurable."
                                 if any(angle(e, a) is None for e in evals for a in ANGLES) else ".")))
    elif n_free > 2:
        fam = f"{prefix}solution_family.png"
        if solution_family(summary) is not None:
            draw_family(summary, evals, os.path.join(out_dir, fam))
            source = summary.get("jacobian_source") or "the response surfaces"
            figures.append((fam, f"The family of solutions (magenta line, {len(summary['solution_family'])} parameter "
                                 f"sets): the set of parameter values that meet both targets according to the "
                                 f"{source}, so with {n_free} free parameters the two targets do not determine "
                                 "one point. Shown in the pairwise projections of the free parameters, over their "
                                 "bounds (magenta dots: the ends of the family); the evaluations as white markers by "
                                 "phase (black x: an angle was not measurable), the best evaluation as the red star."))
        else:
            why = ("solution_family in summary.json is empty: the model gave no parameter set inside the bounds "
                   "that meets both targets" if summary.get("solution_family") is not None else
                   "summary.json has no solution_family (written before the calibration reported one)")
            notes.append(f"No figure of the family of solutions ({n_free} free parameters, {len(ANGLES)} targets): "
                         f"{why}.")
    if evals:
        conv = f"{prefix}convergence.png"
        draw_convergence(summary, evals, os.path.join(out_dir, conv))
        figures.append((conv, "Convergence: the objective of every evaluation and the best so far (left), the "
                              "relative errors of both angles (right; x on the top edge: that angle was not "
                              "measurable in that evaluation); grey lines separate the phases of the search "
                              "(design or grid, start point, newton, surrogate or nlopt steps), the red dotted line "
                              "marks the best evaluation."))
    else:
        notes.append("No evaluation of this calibration (same experiment and seeds) in evaluations/: no figures.")
    return {"title": "Calibration", "source": d, "verdict": verdict(summary, evals),
            "warnings": list(summary.get("notes") or []) + bound_warnings(summary), "notes": notes, "figures": figures,
            "tables": tables(summary, evals)}
