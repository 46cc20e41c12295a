#!/usr/bin/python3
"""Convergence study of the paper presets of the virtual experiments (issue 4).

    /usr/bin/python3 calibration/scripts/convergence_study.py [--out results/convergence]
        [--jobs 2] [--binary build/powderbed] [--only repose|slip] [--table-only]

Runs `powderbed repose|slip data/paper/*.yaml` at the paper's parameter set with one setting
changed at a time (base diameter, cloud size, rest threshold and window, seed; layer thickness,
plate size, hold time, tilt rate, bisection tolerance, seed), each case in OUT/CASE/ (skipped if
its summary.json exists, so a rerun continues), JOBS cases at a time on one thread each. Then
prints the tables of docs/virtual-experiments.md and writes OUT/convergence.json.
"""
import argparse
import json
import os
import statistics
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

# (experiment, varied setting, shown value, overrides); the preset itself is the empty override.
REPOSE = [("preset", "", [])] + [("seed", str(s), ["seed=%d" % s]) for s in (2, 3)] + [
    ("base diameter (mm)", "0.4", ["base.diameter=0.4e-3"]),
    ("base diameter (mm)", "0.5", ["base.diameter=0.5e-3"]),
    ("base diameter (mm)", "0.8", ["base.diameter=0.8e-3"]),
    ("base diameter (mm)", "1.0", ["base.diameter=1.0e-3"]),
    ("cloud cone angle (deg)", "65", ["cloud.angle_deg=65"]),
    ("cloud cone angle (deg)", "45", ["cloud.angle_deg=45"]),
    ("rest energy (J/particle)", "1e-17", ["settle.rest_energy_per_particle=1.0e-17"]),
    ("rest window (ms)", "2", ["settle.rest_window=2.0e-3"]),
]
SLIP = [("preset", "", [])] + [("seed", str(s), ["seed=%d" % s]) for s in (2, 3)] + [
    ("layer thickness (d)", "1", ["layer.thickness_diameters=1"]),
    ("layer thickness (d)", "2", ["layer.thickness_diameters=2"]),
    ("layer thickness (d)", "3", ["layer.thickness_diameters=3"]),
    ("layer thickness (d)", "6", ["layer.thickness_diameters=6"]),
    ("plate size (d)", "12", ["layer.length_diameters=12", "layer.width_diameters=12"]),
    ("plate size (d)", "24", ["layer.length_diameters=24", "layer.width_diameters=24"]),
    ("hold time (ms)", "10", ["onset.bisection.hold_time=10.0e-3"]),
    ("tilt to each trial (deg/s)", "10000", ["onset.bisection.trial_rate_deg_per_s=10000"]),
    ("rest energy (J/particle)", "1e-17", ["settle.rest_energy_per_particle=1.0e-17"]),
    ("slip velocity (m/s)", "1e-3", ["onset.slip_velocity=1.0e-3"]),
]


def case_name(experiment, overrides):
    """repose-diameter0.4e-3, slip-thickness_diameters2, ...: the last key and the value."""
    parts = [o.split("=")[0].split(".")[-1] + o.split("=")[1] for o in overrides]
    return experiment + "-" + ("-".join(parts) if parts else "preset")


def run_case(binary, out, experiment, overrides):
    d = os.path.join(out, case_name(experiment, overrides))
    log_path = d + ".log"
    if os.path.exists(os.path.join(d, "summary.json")):
        return d
    if os.path.exists(log_path) and time.time() - os.path.getmtime(log_path) < 120:
        return d  # another driver is running it (its progress line is younger than 2 min)
    cmd = [binary, experiment, os.path.join(ROOT, "data", "paper", experiment + ".yaml"), "--out", d]
    for o in overrides:
        cmd += ["--set", o]
    env = dict(os.environ, OMP_NUM_THREADS="1")
    with open(log_path, "w") as log:
        subprocess.run(cmd, env=env, stdout=log, stderr=subprocess.STDOUT, check=False)
    return d


def row(experiment, out, variable, value, overrides):
    path = os.path.join(out, case_name(experiment, overrides), "summary.json")
    if not os.path.exists(path):
        return None
    s = json.load(open(path))
    r = {"experiment": experiment, "variable": variable, "value": value, "overrides": overrides,
         "angle_deg": s["angle_deg"], "particles": s["particles"], "settled": s["settled"],
         "simulated_time_s": s["simulated_time_s"], "wall_time_s": s["wall_time_s"],
         "threads": s.get("threads", 1)}
    if experiment == "repose":
        r["spread_deg"] = s.get("angle_spread_deg")
        r["height_angle_deg"] = s.get("height_angle_deg")
        r["settle_time_s"] = s.get("settle_time_s", s["simulated_time_s"])
        r["particles_inserted"] = s.get("particles_inserted")
        r["apex_height_m"] = s.get("apex_height_m")
    else:
        r["bracket_deg"] = s.get("bracket_deg")
        r["settle_time_s"] = s.get("settle_time_s")
    return r


def table(rows, experiment):
    print("\n%s (paper set; preset %s)\n" % (experiment, "data/paper/%s.yaml" % experiment))
    if experiment == "repose":
        print("| varied | value | angle (deg) | spread of 4 directions | height angle | apex (um) | particles left of cloud | settled after (s) | wall (s, 1 thread) |")
        print("|---|---|---|---|---|---|---|---|---|")
        for r in rows:
            print("| %s | %s | %.2f | %s | %s | %.0f | %d of %d | %.3f%s | %.0f |" % (
                r["variable"], r["value"], r["angle_deg"],
                "%.2f" % r["spread_deg"] if r["spread_deg"] is not None else "-",
                "%.2f" % r["height_angle_deg"] if r["height_angle_deg"] is not None else "-",
                (r["apex_height_m"] or 0.0) * 1e6, r["particles"], r["particles_inserted"] or 0,
                r["settle_time_s"], "" if r["settled"] else " (not settled)", r["wall_time_s"]))
    else:
        print("| varied | value | angle (deg) | bracket | particles | settled after (s) | wall (s, 1 thread) |")
        print("|---|---|---|---|---|---|---|")
        for r in rows:
            b = r["bracket_deg"] or [float("nan")] * 2
            print("| %s | %s | %.2f | %.2f-%.2f | %d | %.4f%s | %.0f |" % (
                r["variable"], r["value"], r["angle_deg"], b[0], b[1], r["particles"],
                r["settle_time_s"] or 0.0, "" if r["settled"] else " (not settled)", r["wall_time_s"]))
    seeds = [r["angle_deg"] for r in rows if r["variable"] in ("preset", "seed")]
    if len(seeds) >= 2:
        print("\nseeds 1-%d: %.2f +- %.2f deg (mean +- sample std)" % (len(seeds), statistics.mean(seeds), statistics.stdev(seeds)))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", default=os.path.join(ROOT, "results", "convergence"))
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--binary", default=os.path.join(ROOT, "build", "powderbed"))
    ap.add_argument("--only", choices=["repose", "slip"])
    ap.add_argument("--table-only", action="store_true")
    args = ap.parse_args()
    os.makedirs(args.out, exist_ok=True)
    plan = [(e, c) for e, cases in (("repose", REPOSE), ("slip", SLIP)) if args.only in (None, e) for c in cases]
    # Cheap cases first, so that a partial study already has the presets and their seeds; the
    # big bases (cost ~ diameter^3) last.
    cost = {"0.8": 3, "1.0": 4, "24": 2}
    order = sorted(range(len(plan)), key=lambda i: (cost.get(plan[i][1][1], 1 if plan[i][1][0] != "preset" else 0), i))
    plan = [plan[i] for i in order]
    if not args.table_only:
        with ThreadPoolExecutor(args.jobs) as pool:
            list(pool.map(lambda p: run_case(args.binary, args.out, p[0], p[1][2]), plan))
    result = {}
    for experiment in ("repose", "slip"):
        rows = [r for e, c in plan if e == experiment for r in [row(e, args.out, *c)] if r]
        if rows:
            table(rows, experiment)
            result[experiment] = rows
    json.dump(result, open(os.path.join(args.out, "convergence.json"), "w"), indent=1)


if __name__ == "__main__":
    sys.exit(main())
