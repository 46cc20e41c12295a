#!/usr/bin/python3
"""The slipping-angle study of docs/virtual-experiments.md: what the paper leaves open, and the
convergence of the preset's criterion.

    /usr/bin/python3 calibration/scripts/slip_study.py [--out results/slip-study] [--jobs 2]
        [--binary build/powderbed] [--part setup|convergence] [--table-only]

Runs `powderbed slip data/paper/slip.yaml` with one choice changed at a time, each case in
OUT/CASE/ (skipped when its summary.json exists, so a rerun continues), JOBS cases at a time on one
thread each, then prints the tables and writes OUT/slip_study.json.

  setup:        the plate's surface (smooth, a plate of its own material, a glued layer of the
                powder) and the layer thickness; each at mu_s 0.4, 0.7 and 1.0 (k 9e4 J/m3), so
                that the table gives the angle at the paper's set and its change with mu_s.
  convergence:  at the preset: the ramp rate (halved and doubled, seeds 1-3), one ramp from 0
                without the approach, the criterion's velocity threshold and window, the
                approach margin, the plate size, seeds 1-3.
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
PRESET = os.path.join(ROOT, "data", "paper", "slip.yaml")

# A plate of its own material: softened as the powder is, a steel-like friction and rolling friction
# (mu_s 0.5, mu_r 0.05) and the paper's cohesion, fixed while the powder's parameters vary.
STEEL = ["materials.steel=" + json.dumps({
    "density": 7850, "youngs_modulus": 0.2e9, "poisson_ratio": 0.3, "restitution": 0.7, "sliding_friction": 0.5,
    "rolling_friction": 0.05, "cohesion_energy_density": 9.0e4, "cohesion_model": "sjkr"}), "plate.material=steel"]
SMOOTH = ["plate.surface=smooth"]
GLUED = ["plate.surface=glued_layer"]
MU = (0.4, 0.7, 1.0)

# (varied choice, shown value, overrides); every choice is run at the three values of mu_s.
SETUP = [
    ("plate", "smooth, powder's material", SMOOTH),
    ("plate", "smooth, its own material (steel-like)", SMOOTH + STEEL),
    ("plate", "glued layer of the powder (preset)", GLUED),
    ("layer thickness (d)", "1", ["layer.thickness_diameters=1"]),
    ("layer thickness (d)", "1, smooth plate", ["layer.thickness_diameters=1"] + SMOOTH),
    ("layer thickness (d)", "2", ["layer.thickness_diameters=2"]),
    ("layer thickness (d)", "6", ["layer.thickness_diameters=6"]),
    ("layer thickness (d)", "10", ["layer.thickness_diameters=10"]),
]
CONVERGENCE = [("preset", "", [])] + [("seed", str(s), ["seed=%d" % s]) for s in (2, 3)] + [
    ("ramp rate (deg/s), seed %d" % s, r, ["onset.uniform_slip.rate_deg_per_s=" + r] + (["seed=%d" % s] if s > 1 else []))
    for s in (1, 2, 3) for r in ("250", "62.5")] + [
    ("one ramp from 0 deg, no approach", "125", ["onset.uniform_slip.approach_rate_deg_per_s=0"]),
    ("velocity threshold (m/s)", "0.5e-3", ["onset.uniform_slip.velocity_threshold=0.5e-3"]),
    ("velocity threshold (m/s)", "2e-3", ["onset.uniform_slip.velocity_threshold=2.0e-3"]),
    ("velocity window (ms)", "0.5", ["onset.uniform_slip.velocity_window=0.5e-3"]),
    ("velocity window (ms)", "2", ["onset.uniform_slip.velocity_window=2.0e-3"]),
    ("approach margin (deg)", "10", ["onset.uniform_slip.approach_margin_deg=10"]),
    ("plate size (d)", "12", ["layer.length_diameters=12", "layer.width_diameters=12"]),
    ("plate size (d)", "24", ["layer.length_diameters=24", "layer.width_diameters=24"]),
]


def case_name(overrides):
    parts = []
    for o in overrides:
        key, value = o.split("=", 1)
        if key.startswith("materials.steel"):
            continue
        parts.append(key.split(".")[-1] + value)
    return "-".join(parts) if parts else "preset"


def run_case(binary, out, overrides):
    d = os.path.join(out, case_name(overrides))
    log_path = d + ".log"
    if os.path.exists(os.path.join(d, "summary.json")):
        return d
    if os.path.exists(log_path) and time.time() - os.path.getmtime(log_path) < 300:
        return d  # another driver is running it
    cmd = [binary, "slip", PRESET, "--out", d, "--threads", "1", "--set", "onset.creep_onset.enabled=false"]
    for o in overrides:
        cmd += ["--set", o]
    with open(log_path, "w") as log:
        subprocess.run(cmd, stdout=log, stderr=subprocess.STDOUT, check=False)
    return d


def result(out, overrides):
    path = os.path.join(out, case_name(overrides), "summary.json")
    if not os.path.exists(path):
        return None
    s = json.load(open(path))
    return {"angle_deg": s["angle_deg"] if s["found"] else None, "confirmed_deg": s.get("confirmed_deg"),
            "particles": s["particles"], "glued": s.get("glued_particles", 0),
            "thickness_d": s["layer_thickness_diameters"], "simulated_time_s": s["simulated_time_s"],
            "wall_time_s": s["wall_time_s"], "warnings": s.get("warnings", [])}


def fmt(v, f="%.2f"):
    return "-" if v is None else f % v


def setup_table(out, rows):
    print("\n| choice | value | slip at mu_s 0.4 / 0.7 / 1.0 (deg) | change 0.4 -> 1.0 | particles (glued) | wall at 0.7 (s) |")
    print("|---|---|---|---|---|---|")
    for variable, value, overrides in SETUP:
        r = [result(out, overrides + ["materials.powder.sliding_friction=%g" % mu]) for mu in MU]
        angles = [x["angle_deg"] if x else None for x in r]
        change = angles[2] - angles[0] if None not in (angles[0], angles[2]) else None
        mid = r[1]
        rows.append({"variable": variable, "value": value, "overrides": overrides, "angles_deg": angles})
        print("| %s | %s | %s | %s | %s | %s |" % (variable, value, " / ".join(fmt(a) for a in angles),
              fmt(change, "%+.2f"), "%d (%d)" % (mid["particles"], mid["glued"]) if mid else "-",
              fmt(mid["wall_time_s"] if mid else None, "%.0f")))


def convergence_table(out, rows):
    print("\n| varied | value | slip (deg) | confirmed at (deg) | particles (glued) | simulated (s) | wall (s, 1 thread) |")
    print("|---|---|---|---|---|---|---|")
    for variable, value, overrides in CONVERGENCE:
        r = result(out, overrides)
        if not r:
            continue
        rows.append(dict(variable=variable, value=value, overrides=overrides, **r))
        print("| %s | %s | %s | %s | %d (%d) | %.4f | %.0f |" % (variable, value, fmt(r["angle_deg"]),
              fmt(r["confirmed_deg"]), r["particles"], r["glued"], r["simulated_time_s"], r["wall_time_s"]))
    seeds = [x["angle_deg"] for x in rows if x["variable"] in ("preset", "seed") and x["angle_deg"] is not None]
    if len(seeds) >= 2:
        print("\nseeds 1-%d: %.2f +- %.2f deg (mean +- sample std)" % (len(seeds), statistics.mean(seeds),
                                                                       statistics.stdev(seeds)))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", default=os.path.join(ROOT, "results", "slip-study"))
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--binary", default=os.path.join(ROOT, "build", "powderbed"))
    ap.add_argument("--part", choices=["setup", "convergence"])
    ap.add_argument("--table-only", action="store_true")
    args = ap.parse_args()
    os.makedirs(args.out, exist_ok=True)
    plan = []
    if args.part in (None, "convergence"):
        plan += [c[2] for c in CONVERGENCE]
    if args.part in (None, "setup"):
        plan += [c[2] + ["materials.powder.sliding_friction=%g" % mu] for c in SETUP for mu in MU]
    if not args.table_only:
        with ThreadPoolExecutor(args.jobs) as pool:
            list(pool.map(lambda o: run_case(args.binary, args.out, o), plan))
    rows = {"setup": [], "convergence": []}
    if args.part in (None, "convergence"):
        convergence_table(args.out, rows["convergence"])
    if args.part in (None, "setup"):
        setup_table(args.out, rows["setup"])
    json.dump(rows, open(os.path.join(args.out, "slip_study.json"), "w"), indent=1)


if __name__ == "__main__":
    sys.exit(main())
