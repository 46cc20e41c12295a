#!/usr/bin/python3
"""Convergence study of the angle-of-repose preset (docs/virtual-experiments.md).

    /usr/bin/python3 calibration/scripts/convergence_study.py [--out results/convergence]
        [--jobs 2] [--binary build/powderbed] [--table-only]

Runs `powderbed repose data/paper/repose.yaml` at the paper's parameter set with one setting
changed at a time (base diameter, cloud size, rest threshold and window, seed), each case in
OUT/CASE/ (skipped if its summary.json exists, so a rerun continues), JOBS cases at a time on one
thread each. Then prints the table of docs/virtual-experiments.md and writes OUT/convergence.json.
The slipping angle's study is calibration/scripts/slip_study.py.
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
def case_name(experiment, overrides):
    """repose-diameter0.4e-3, repose-seed2, ...: the last key and the value."""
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
    r["spread_deg"] = s.get("angle_spread_deg")
    r["height_angle_deg"] = s.get("height_angle_deg")
    r["settle_time_s"] = s.get("settle_time_s", s["simulated_time_s"])
    r["particles_inserted"] = s.get("particles_inserted")
    r["apex_height_m"] = s.get("apex_height_m")
    return r


def table(rows, experiment):
    print("\n%s (paper set; preset %s)\n" % (experiment, "data/paper/%s.yaml" % experiment))
    print("| varied | value | angle (deg) | spread of 4 directions | height angle | apex (um) | particles left of cloud | settled after (s) | wall (s, 1 thread) |")
    print("|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        print("| %s | %s | %.2f | %s | %s | %.0f | %d of %d | %.3f%s | %.0f |" % (
            r["variable"], r["value"], r["angle_deg"],
            "%.2f" % r["spread_deg"] if r["spread_deg"] is not None else "-",
            "%.2f" % r["height_angle_deg"] if r["height_angle_deg"] is not None else "-",
            (r["apex_height_m"] or 0.0) * 1e6, r["particles"], r["particles_inserted"] or 0,
            r["settle_time_s"], "" if r["settled"] else " (not settled)", r["wall_time_s"]))
    seeds = [r["angle_deg"] for r in rows if r["variable"] in ("preset", "seed")]
    if len(seeds) >= 2:
        print("\nseeds 1-%d: %.2f +- %.2f deg (mean +- sample std)" % (len(seeds), statistics.mean(seeds), statistics.stdev(seeds)))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", default=os.path.join(ROOT, "results", "convergence"))
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--binary", default=os.path.join(ROOT, "build", "powderbed"))
    ap.add_argument("--table-only", action="store_true")
    args = ap.parse_args()
    os.makedirs(args.out, exist_ok=True)
    plan = [("repose", c) for c in REPOSE]
    # Cheap cases first, so that a partial study already has the presets and their seeds; the
    # big bases (cost ~ diameter^3) last.
    cost = {"0.8": 3, "1.0": 4, "24": 2}
    order = sorted(range(len(plan)), key=lambda i: (cost.get(plan[i][1][1], 1 if plan[i][1][0] != "preset" else 0), i))
    plan = [plan[i] for i in order]
    if not args.table_only:
        with ThreadPoolExecutor(args.jobs) as pool:
            list(pool.map(lambda p: run_case(args.binary, args.out, p[0], p[1][2]), plan))
    result = {}
    for experiment in ("repose",):
        rows = [r for e, c in plan if e == experiment for r in [row(e, args.out, *c)] if r]
        if rows:
            table(rows, experiment)
            result[experiment] = rows
    json.dump(result, open(os.path.join(args.out, "convergence.json"), "w"), indent=1)


if __name__ == "__main__":
    sys.exit(main())
