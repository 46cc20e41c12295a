#!/usr/bin/env python3
"""Collects the runs of compare.sh into a table of medians and a JSON file.

usage: summarize.py WORKDIR OUT.json

WORKDIR holds meta.json (written by compare.sh), ours-R-tT.json (`powderbed bench --json` of repeat
R with T threads; only its JSON is read, not the table it prints, whose columns differ between
builds) with ours-R-tT.time (bash `time`: real user sys) and liggghts-CASE-npP-rR/ folders
(screen.txt, time.txt, pairs.local, mesh.local, atoms.dump of one LIGGGHTS run). The contacts of
each LIGGGHTS run at step 0 and at its last step are compared with PowderBed's count on the same
positions (contacts.py). Speeds are particle-steps per wall second; a case's figure is the median over
the repeats; the ratio is ours / LIGGGHTS (above 1: PowderBed is faster). CPU seconds: the whole
process (setup included) of both cases together, per worker count, median over the repeats.
"""
import glob
import json
import os
import re
import statistics
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import contacts  # noqa: E402

LOOP = re.compile(r"Loop time of (\S+) on (\d+) procs for (\d+) steps with (\d+) atoms")


def liggghts_run(folder, blade_speed, dt):
    text = open(os.path.join(folder, "screen.txt")).read()
    m = LOOP.search(text)
    if not m:
        raise SystemExit(f"{folder}: no 'Loop time' line (see {folder}/screen.txt)")
    loop, procs, steps, atoms = float(m[1]), int(m[2]), int(m[3]), int(m[4])
    run = {"wall_s": loop, "procs": procs, "steps": steps, "particles": atoms,
           "particle_steps_per_s": atoms * steps / loop}
    tf = os.path.join(folder, "time.txt")
    if os.path.exists(tf):
        real, user, sys_ = (float(x) for x in open(tf).read().split()[:3])
        run.update({"process_real_s": real, "process_cpu_s": user + sys_})
    lf = os.path.join(folder, "load.txt")
    if os.path.exists(lf):
        run["load_average_1min"] = float(open(lf).read().split()[0])
    # contacts at step 0 and at the last step, LIGGGHTS' and PowderBed's exact count on the same
    # positions (contacts.py --run)
    rows = contacts.compare_run(folder, blade_speed, dt)

    def brief(row):
        lig, ex = row["liggghts"], row["exact"]
        return {"step": row["step"],
                "liggghts": {"pairs": lig["pairs"], "walls": lig["walls"],
                             "extra_wall_entries": sum(lig["extra_wall_entries"].values()),
                             "per_particle": lig["contacts_per_particle"]},
                "exact": {"pairs": ex["pairs"], "walls": ex["walls"],
                          "per_particle": ex["contacts_per_particle"]}}

    run["contacts"] = {"per_particle": rows[-1]["liggghts"]["contacts_per_particle"],
                       "exact_geometry_per_particle": rows[-1]["exact"]["contacts_per_particle"],
                       "start": brief(rows[0]), "end": brief(rows[-1])}
    return run


def median(xs):
    return statistics.median(xs) if xs else None


def main():
    work, out = sys.argv[1:3]
    meta = json.load(open(os.path.join(work, "meta.json")))
    steps, dt, speed = meta["steps"], meta["timestep_s"], meta["blade_speed_m_s"]
    ours = {}  # (case, threads) -> [runs]
    ours_cpu = {}  # threads -> [CPU s of one `powderbed bench --threads T` process, both cases]
    for path in sorted(glob.glob(os.path.join(work, "ours-*.json"))):
        doc = json.load(open(path))
        tf = path[:-len(".json")] + ".time"
        threads = {c["threads"] for c in doc["cases"]}
        if os.path.exists(tf) and len(threads) == 1:
            real, user, sys_ = (float(x) for x in open(tf).read().split()[:3])
            ours_cpu.setdefault(threads.pop(), []).append(user + sys_)
        for c in doc["cases"]:
            # the keys every `powderbed bench --json` writes (newer builds may add others)
            ours.setdefault((c["case"], c["threads"]), []).append(
                {"wall_s": c["wall_s"], "particle_steps_per_s": c["particle_steps_per_s"],
                 "particles": c.get("particles"),
                 "contacts_per_particle": c.get("contacts_per_particle")})
    lig = {}
    for folder in sorted(glob.glob(os.path.join(work, "liggghts-*"))):
        m = re.match(r"liggghts-(\w+)-np(\d+)-r(\d+)$", os.path.basename(folder))
        if not m:
            continue
        case, procs = m[1], int(m[2])
        v = speed if case == "blade_100mm" else 0.0
        lig.setdefault((case, procs), []).append(liggghts_run(folder, v, dt))
        lig[(case, procs)][-1]["repeat"] = int(m[3])
    lig_cpu = {}  # procs -> [CPU s of the bed and the blade processes of one repeat together]
    for procs in meta["workers"]:
        per_repeat = {}
        for case in ("bed_at_rest", "blade_100mm"):
            for run in lig.get((case, procs), []):
                if "process_cpu_s" in run:
                    per_repeat.setdefault(run["repeat"], []).append(run["process_cpu_s"])
        lig_cpu[procs] = [sum(v) for v in per_repeat.values() if len(v) == 2]

    rows = []
    for case in ("bed_at_rest", "blade_100mm"):
        for workers in meta["workers"]:
            o, l = ours.get((case, workers), []), lig.get((case, workers), [])
            row = {"case": case, "workers": workers}
            if o:
                row["powderbed"] = {
                    "threads": workers, "repeats": len(o),
                    "wall_s": median([r["wall_s"] for r in o]),
                    "particle_steps_per_s": median([r["particle_steps_per_s"] for r in o]),
                    "contacts_per_particle": o[-1]["contacts_per_particle"],
                    "particles": o[-1]["particles"], "runs": o}
            if l:
                row["liggghts"] = {
                    "procs": workers, "repeats": len(l),
                    "wall_s": median([r["wall_s"] for r in l]),
                    "particle_steps_per_s": median([r["particle_steps_per_s"] for r in l]),
                    "contacts_per_particle": l[-1]["contacts"]["per_particle"],
                    "particles": l[-1]["particles"], "runs": l}
            if o and l:
                row["ratio_ours_over_liggghts"] = (row["powderbed"]["particle_steps_per_s"] /
                                                   row["liggghts"]["particle_steps_per_s"])
            rows.append(row)

    cpu_rows = []
    for workers in meta["workers"]:
        o, l = ours_cpu.get(workers, []), lig_cpu.get(workers, [])
        row = {"workers": workers, "powderbed_cpu_s_runs": o, "liggghts_cpu_s_runs": l,
               "powderbed_cpu_s": median(o), "liggghts_cpu_s": median(l)}
        if o and l:
            row["ratio_liggghts_over_ours"] = median(l) / median(o)
        cpu_rows.append(row)

    doc = dict(meta)
    doc["table"] = rows
    doc["cpu_seconds_both_cases"] = cpu_rows
    os.makedirs(os.path.dirname(os.path.abspath(out)), exist_ok=True)
    with open(out + ".tmp", "w") as f:
        json.dump(doc, f, indent=2)
        f.write("\n")
    os.replace(out + ".tmp", out)

    def fmt(x, spec):
        return format(x, spec) if x is not None else "-"

    print(f"\nmedians of {meta['repeats']} runs, {steps} steps at dt {dt:g} s, "
          f"{meta.get('particles', '?')} particles; speed in particle-steps/s (wall clock)")
    head = (f"{'case':<12} {'thr/procs':>9} | {'PowderBed':>10} {'wall_s':>8} {'cont/p':>6} | "
            f"{'LIGGGHTS':>10} {'wall_s':>8} {'cont/p':>6} | {'ours/LIG':>8}")
    print(head)
    print("-" * len(head))
    for r in rows:
        o, l = r.get("powderbed", {}), r.get("liggghts", {})
        print(f"{r['case']:<12} {r['workers']:>9} | {fmt(o.get('particle_steps_per_s'), '10.3e')} "
              f"{fmt(o.get('wall_s'), '8.2f')} {fmt(o.get('contacts_per_particle'), '6.2f')} | "
              f"{fmt(l.get('particle_steps_per_s'), '10.3e')} {fmt(l.get('wall_s'), '8.2f')} "
              f"{fmt(l.get('contacts_per_particle'), '6.2f')} | "
              f"{fmt(r.get('ratio_ours_over_liggghts'), '8.2f')}")
    if any(r["powderbed_cpu_s"] is not None and r["liggghts_cpu_s"] is not None for r in cpu_rows):
        print("\nCPU seconds of the whole processes, bed at rest + blade together (setup included), "
              "median; ratio LIGGGHTS/ours (above 1: PowderBed needs less CPU)")
        for r in cpu_rows:
            print(f"  {r['workers']} thread(s)/proc(s): PowderBed {fmt(r['powderbed_cpu_s'], '7.1f')} s, "
                  f"LIGGGHTS {fmt(r['liggghts_cpu_s'], '7.1f')} s, "
                  f"ratio {fmt(r.get('ratio_liggghts_over_ours'), '5.2f')}")
    print("\nLIGGGHTS' contacts (pairs + per wall, once per particle and wall) against PowderBed's exact"
          " count on the same positions, last repeat:")
    for (case, procs), runs in sorted(lig.items()):
        for end in ("start", "end"):
            c = runs[-1]["contacts"][end]
            l, e = c["liggghts"], c["exact"]
            same = l["pairs"] == e["pairs"] and l["walls"] == e["walls"]
            walls = " ".join(f"{k} {l['walls'][k]}/{e['walls'][k]}" for k in e["walls"] if e["walls"][k]
                             or l["walls"][k])
            print(f"  {case:<12} np{procs} step {c['step']:>6}: pairs {l['pairs']}/{e['pairs']}, {walls}"
                  f"{'' if same else '  (differ)'}; extra wall entries {l['extra_wall_entries']}")
    print(f"\nwrote {out}")


if __name__ == "__main__":
    main()
