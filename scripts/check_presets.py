#!/usr/bin/python3
"""Drift check of the paper presets: runs them and compares with the values docs record.

    /usr/bin/python3 scripts/check_presets.py [--binary build/powderbed] [--out results/preset-check]
        [--seeds 1] [--only repose|slip] [--jobs 2]

The recorded values are in data/paper/recorded.json (the numbers of docs/virtual-experiments.md,
with the revision they were measured at). For each preset and seed the script runs
`powderbed repose|slip data/paper/*.yaml --set seed=S` (one thread each, JOBS at a time), then
prints recorded against measured:
  identical   the same angle to 0.0005 deg: the same trajectory as the recorded run;
  within      another value, inside the recorded mean +- 2 std of the seeds: the trajectory
              changed (e.g. the order of a floating-point sum), not the physics;
  OUTSIDE     beyond that band: a change of physics or of the experiment, to be explained.
Exit code 0 when nothing is OUTSIDE, 1 otherwise.
"""
import argparse
import json
import os
import statistics
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def run(binary, out, experiment, seed):
    d = os.path.join(out, "%s-seed%d" % (experiment, seed))
    cmd = [binary, experiment, os.path.join(ROOT, "data", "paper", experiment + ".yaml"), "--out", d,
           "--threads", "1", "--quiet", "--set", "seed=%d" % seed]
    if experiment == "slip":
        cmd += ["--set", "onset.creep_onset.enabled=false"]
    with open(d + ".log", "w") as log:
        subprocess.run(cmd, stdout=log, stderr=subprocess.STDOUT, check=False)
    try:
        with open(os.path.join(d, "summary.json")) as fh:
            return json.load(fh)
    except OSError:
        return None


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--binary", default=os.path.join(ROOT, "build", "powderbed"))
    ap.add_argument("--out", default=os.path.join(ROOT, "results", "preset-check"))
    ap.add_argument("--seeds", default="1")
    ap.add_argument("--only", choices=["repose", "slip"])
    ap.add_argument("--jobs", type=int, default=2)
    args = ap.parse_args()
    with open(os.path.join(ROOT, "data", "paper", "recorded.json")) as fh:
        recorded = json.load(fh)
    os.makedirs(args.out, exist_ok=True)
    seeds = [int(s) for s in args.seeds.split(",")]
    plan = [(e, s) for e in ("repose", "slip") if args.only in (None, e) for s in seeds]
    with ThreadPoolExecutor(args.jobs) as pool:
        results = list(pool.map(lambda p: run(args.binary, args.out, *p), plan))
    outside = 0
    print("%-7s %4s %14s %14s   %s" % ("preset", "seed", "recorded (deg)", "now (deg)", "verdict"))
    for (experiment, seed), summary in zip(plan, results):
        rec = recorded[experiment]
        values = [v for v in rec["angle_deg_by_seed"].values()]
        mean, spread = statistics.mean(values), statistics.stdev(values) if len(values) > 1 else 0.0
        was = rec["angle_deg_by_seed"].get(str(seed))
        if summary is None:
            print("%-7s %4d %14s %14s   FAILED (see %s)" % (experiment, seed, was, "-", args.out))
            outside += 1
            continue
        now = summary["angle_deg"]
        if was is not None and abs(now - was) < 0.0005:
            verdict = "identical"
        elif abs(now - mean) <= 2.0 * spread:
            verdict = "within the recorded seeds' mean %.2f +- 2 x %.2f" % (mean, spread)
        else:
            verdict = "OUTSIDE the recorded seeds' mean %.2f +- 2 x %.2f" % (mean, spread)
            outside += 1
        print("%-7s %4d %14s %14.2f   %s" % (experiment, seed, "%.2f" % was if was is not None else "-", now, verdict))
    print("recorded at %s; now %s" % (recorded.get("git_revision", "?"),
                                     next((r.get("git_revision") for r in results if r), "?")))
    return 1 if outside else 0


if __name__ == "__main__":
    sys.exit(main())
