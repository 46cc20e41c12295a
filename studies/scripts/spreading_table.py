#!/usr/bin/env python3
"""Markdown tables of a spreading study from its per-case results (DIR/cases/*/result.json), so it
works while a study is still running or when only some seeds are in. Per case: the steady dynamic
angle (five-point fit and chord; n/a without a plateau), the reservoir's mass fraction and mean
diameter before/after, the bed's thickness, density and mean diameter at its start and end, the
slope of the mean diameter along the bed, wall time.
Then per point (variant and swept keys, speed, gap): means and standard deviations over the seeds found.

    python3 studies/scripts/spreading_table.py DIR

case_rows() and group_cases() are also used by report.py (`powderbed report`).
"""
import glob
import json
import os
import statistics
import sys


def fit_slope(x, y):
    pts = [(a, b) for a, b in zip(x, y) if b > 0]
    if len(pts) < 2:
        return float("nan")
    mx = sum(a for a, _ in pts) / len(pts)
    my = sum(b for _, b in pts) / len(pts)
    sxx = sum((a - mx) ** 2 for a, _ in pts)
    return sum((a - mx) * (b - my) for a, b in pts) / sxx


def bed_mean_diameter_um(bed):
    """Number mean diameter of the bed's particles (sub-region means weighted by their counts)."""
    n = sum(bed["particles"])
    return sum(d * k for d, k in zip(bed["mean_diameter_m"], bed["particles"])) / n * 1e6 if n else None


def case_row(r):
    bed, res, heap = r["bed"], r["reservoir"], r["heap"]
    t = [v * 1e6 for v in bed["layer_thickness_m"]]
    rho = bed["relative_density"]
    d = [v * 1e6 for v in bed["mean_diameter_m"]]
    x_mm = [v * 1e3 for v in bed["x_centre_m"]]
    return {
        "case": r["case"], "speed": r["blade_speed_m_s"], "gap": r["layer_gap_m"], "seed": r["seed"],
        "point": r.get("point", ""), "point_label": point_label(r),
        "angle": heap.get("steady_angle_deg"), "chord": heap.get("steady_chord_angle_deg"),
        "res_frac": res["mass_fraction"], "pocket_frac": res.get("pocket_mass_fraction"),
        "d_before": res["mean_diameter_before_m"] * 1e6, "d_after": res["mean_diameter_after_m"] * 1e6,
        "t_start": statistics.mean(t[:3]), "t_end": statistics.mean(t[-3:]),
        "rho_start": statistics.mean(rho[:3]), "rho_end": statistics.mean(rho[-3:]), "rho_mid": statistics.mean(rho[3:12]),
        "d_slope": fit_slope(x_mm, d), "bed_particles": bed["total_particles"],
        "d_bed": bed_mean_diameter_um(bed),
        "crushed": r.get("crushed", {}).get("count", 0), "wall": r["wall_time_s"],
    }


def setting_text(key, value):
    """"blade_clearance 21 µm": a swept key's last name and its value (lengths of the geometry in µm)."""
    name = key.split(".")[-1]
    if value is None:
        return f"{name} default"
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        if key.startswith("geometry.") or key.endswith("_m"):
            return f"{name} {value * 1e6:g} µm"
        return f"{name} {value:g}"
    return f"{name} {value}"


def point_label(record):
    """The point of the sweep a result or a summary group belongs to: its variant's name and the
    values of the swept keys ("" for the study file itself)."""
    parts = [record["variant"]] if record.get("variant") else []
    swept = record.get("swept") or {}
    parts += [setting_text(k, swept.get(k)) for k in record.get("sweep_keys") or []]
    return ", ".join(parts)


def fmt(v, f="%.1f"):
    return "n/a" if v is None or v != v else f % v


def case_rows(out_dir):
    """One case_row per finished case under out_dir/cases, in name order."""
    rows = []
    for path in sorted(glob.glob(os.path.join(out_dir, "cases", "*", "result.json"))):
        with open(path) as fh:
            rows.append(case_row(json.load(fh)))
    return rows


def mean_std_text(cs, key, scale=1.0, seeds=None):
    """`mean ± std` over the cases of one point, `value ± n/a` for one value (one seed has no
    spread), "n/a" for none; "(k of n seeds)" when only k of the `seeds` (default: the cases) have a value."""
    v = [c[key] * scale for c in cs if c[key] is not None and c[key] == c[key]]
    if not v:
        return "n/a"
    text = f"{statistics.mean(v):.2f} ± " + (f"{statistics.stdev(v):.2f}" if len(v) > 1 else "n/a")
    seeds = len(cs) if seeds is None else seeds
    return text + (f" ({len(v)} of {seeds} seeds)" if len(v) < seeds else "")


def group_cases(rows):
    """{(point, speed, gap): [rows]} in that order."""
    groups = {}
    for c in rows:
        groups.setdefault((c["point"], c["speed"], c["gap"]), []).append(c)
    return dict(sorted(groups.items()))


def main(out_dir):
    rows = case_rows(out_dir)
    print("| case | steady heap angle (deg) | steady chord angle (deg) | reservoir mass left (of feedstock / of pocket) | reservoir D before -> after (µm) "
          "| bed thickness first/last 3 sub-regions (µm) | rel. density first 3 / middle / last 3 | dD/dx along bed (µm/mm) "
          "| bed particles | crushed | wall (min) |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for c in rows:
        print(f"| {c['case']} | {fmt(c['angle'])} | {fmt(c['chord'])} | {c['res_frac']*100:.1f} % / {fmt(c['pocket_frac'] and c['pocket_frac']*100)} % "
              f"| {c['d_before']:.2f} -> {c['d_after']:.2f} | {c['t_start']:.0f} / {c['t_end']:.0f} "
              f"| {c['rho_start']:.2f} / {c['rho_mid']:.2f} / {c['rho_end']:.2f} | {fmt(c['d_slope'], '%+.2f')} "
              f"| {c['bed_particles']} | {c['crushed']} | {c['wall']/60:.1f} |")
    print()
    print("| point | speed (mm/s) | gap (µm) | seeds | steady heap angle (deg) | steady chord angle (deg) | reservoir mass left (%) "
          "| reservoir D after (µm) | thickness first/last 3 (µm) | dD/dx (µm/mm) |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for (_, u, g), cs in group_cases(rows).items():
        def ms(key, scale=1.0):
            return mean_std_text(cs, key, scale)
        print(f"| {cs[0]['point_label'] or 'the study file'} | {u*1e3:g} | {g*1e6:g} | {len(cs)} | {ms('angle')} | {ms('chord')} | {ms('res_frac', 100)} | {ms('d_after')} "
              f"| {ms('t_start')} / {ms('t_end')} | {ms('d_slope')} |")


if __name__ == "__main__":
    main(sys.argv[1])
