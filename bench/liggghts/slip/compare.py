#!/usr/bin/python3
"""Cross-check of `powderbed slip` with LIGGGHTS 3.8.0 on the identical settled layer.

    /usr/bin/python3 bench/liggghts/slip/compare.py RESULT_DIR [--angles 20,25,30] [--work DIR]

RESULT_DIR is the output of `powderbed slip` (summary.json, settled.h5). For each angle (default:
the angles powderbed tried), LIGGGHTS holds the same settled layer (positions, sizes, velocities,
spins; LIGGGHTS starts with empty tangential histories, powderbed with the ones left by settling)
at that tilt for the same hold, and the slip criterion of calibration/slip.hpp is applied to its
dump: slipped if the median down-slope displacement passes slip_distance at any check, or if over
the hold's second half it is at least that over the first half and above slip_velocity x time.
Prints one row per angle: both codes' median displacement at half and end of the hold and verdict.
"""
import argparse
import json
import math
import os
import subprocess
import sys

import h5py
import numpy as np
import yaml

HERE = os.path.dirname(os.path.abspath(__file__))


def write_inputs(result_dir, work):
    summary = json.load(open(os.path.join(result_dir, "summary.json")))
    config = yaml.safe_load(summary["config"])
    powder = config["powder"]
    # PyYAML reads YAML 1.1, where 0.2e9 is a string: numbers are converted here.
    numbers = lambda m: {k: float(v) for k, v in m.items() if k != "cohesion_model" and not isinstance(v, bool)}
    mat = numbers(config["materials"][powder["material"]])
    plate = numbers(config["materials"][config.get("plate", {}).get("material", powder["material"])])
    d = np.asarray([float(x) for x in powder["diameters"]])
    f = np.asarray([float(x) for x in powder["number_fractions"]])
    mean_d = float((d * f).sum() / f.sum())
    layer = config["layer"]
    lx, ly = float(layer["length_diameters"]) * mean_d, float(layer["width_diameters"]) * mean_d
    with h5py.File(os.path.join(result_dir, "settled.h5"), "r") as h:
        p = h["particles"]
        ids, x, v, w, dia = (p["id"][:], p["position"][:], p["velocity"][:], p["angular_velocity"][:],
                             p["diameter"][:])
    x[:, 0] %= lx
    x[:, 1] %= ly
    ztop = float((x[:, 2] + dia / 2).max()) + 20 * float(d.max())
    with open(os.path.join(work, "layer.data"), "w") as out:
        out.write("settled layer from %s\n\n%d atoms\n2 atom types\n\n" % (result_dir, len(ids)))
        out.write("0 %.17g xlo xhi\n0 %.17g ylo yhi\n%.17g %.17g zlo zhi\n\nAtoms\n\n" % (lx, ly, -2 * d.max(), ztop))
        for k in range(len(ids)):
            out.write("%d 1 %.17g %.17g %.17g %.17g %.17g\n" % (ids[k] + 1, dia[k], mat["density"], *x[k]))
        out.write("\nVelocities\n\n")
        for k in range(len(ids)):
            out.write("%d %.17g %.17g %.17g %.17g %.17g %.17g\n" % (ids[k] + 1, *v[k], *w[k]))
    # Type 1 the powder, type 2 the plate (the wall's material).
    lines = [
        "fix m1 all property/global youngsModulus peratomtype %g %g" % (mat["youngs_modulus"], plate["youngs_modulus"]),
        "fix m2 all property/global poissonsRatio peratomtype %g %g" % (mat["poisson_ratio"], plate["poisson_ratio"]),
    ]
    for name, key in [("coefficientRestitution", "restitution"), ("coefficientFriction", "sliding_friction"),
                      ("coefficientRollingFriction", "rolling_friction"),
                      ("cohesionEnergyDensity", "cohesion_energy_density")]:
        # powder-powder, powder-plate, plate-powder, plate-plate (the plate's value for the wall pair)
        lines.append("fix m_%s all property/global %s peratomtypepair 2 %g %g %g %g" %
                     (key, name, mat[key], plate[key], plate[key], plate[key]))
    open(os.path.join(work, "material.in"), "w").write("\n".join(lines) + "\n")
    return summary, config, mean_d


def median_displacements(dump, n_particles):
    """Median down-slope (-x) displacement at every dump frame."""
    frames, first = [], None
    with open(dump) as fh:
        lines = fh.read().split("\n")
    i = 0
    while i < len(lines):
        if lines[i].startswith("ITEM: NUMBER OF ATOMS"):
            n = int(lines[i + 1])
            j = i + 1
            while not lines[j].startswith("ITEM: ATOMS"):
                j += 1
            a = np.array([list(map(float, l.split())) for l in lines[j + 1:j + 1 + n]])
            a = a[np.argsort(a[:, 0])]
            if first is None:
                first = a
            frames.append(float(np.median(-(a[:, 1] - first[:, 1]))))
            i = j + 1 + n
        else:
            i += 1
    return frames


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("result_dir")
    ap.add_argument("--angles", default="")
    ap.add_argument("--work", default="")
    args = ap.parse_args()
    work = os.path.abspath(args.work or os.path.join(args.result_dir, "liggghts"))
    os.makedirs(work, exist_ok=True)
    summary, config, mean_d = write_inputs(args.result_dir, work)
    onset = config.get("onset", {})
    bis = onset.get("bisection", {})
    dt = summary["timestep_s"]
    check = int(round(float(onset.get("check_interval", 2e-5)) / dt))
    hold = float(bis.get("hold_time", 5e-3))
    steps = int(math.ceil(hold / (check * dt) - 1e-9)) * check
    slip_distance = float(onset.get("slip_distance_diameters", 0.5)) * mean_d
    slip_velocity = float(onset.get("slip_velocity", 1e-4))
    ours = {round(t["angle_deg"], 6): t for t in summary["trials"]}
    angles = [float(a) for a in args.angles.split(",")] if args.angles else sorted(ours)
    coh = config["materials"][config["powder"]["material"]].get("cohesion_model", "sjkr")
    print("angle_deg  powderbed: half_um end_um verdict   liggghts: half_um end_um verdict")
    rows = []
    for angle in angles:
        out = os.path.join(work, "trial-%g" % angle)
        subprocess.run(["liggghts", "-in", os.path.join(HERE, "slip_trial.in"), "-var", "angle", repr(angle),
                        "-var", "steps", str(steps), "-var", "check", str(check), "-var", "dt", repr(dt),
                        "-var", "coh", coh, "-var", "out", out, "-log", out + ".log", "-screen", "none"],
                       cwd=work, check=True)
        med = median_displacements(out + ".dump", summary["particles"])
        c_mid, c_end = (len(med) - 1) // 2, len(med) - 1
        plain = any(m > slip_distance for m in med)
        first, second = med[c_mid] - med[0], med[c_end] - med[c_mid]
        slipped = plain or (second >= first and second >= slip_velocity * (c_end - c_mid) * check * dt)
        t = ours.get(round(angle, 6))
        mine = ("%8.3f %8.3f %-8s" % (t["first_half_m"] * 1e6, (t["first_half_m"] + t["second_half_m"]) * 1e6,
                                      "slipped" if t["slipped"] else "held")) if t else "   (not tried)          "
        print("%8.3f   %s   %8.3f %8.3f %s" % (angle, mine, first * 1e6, med[c_end] * 1e6,
                                              "slipped" if slipped else "held"))
        rows.append({"angle_deg": angle, "liggghts_median_m": med, "liggghts_slipped": slipped,
                     "powderbed_slipped": t["slipped"] if t else None})
    json.dump({"result_dir": args.result_dir, "rows": rows}, open(os.path.join(work, "compare.json"), "w"), indent=1)


if __name__ == "__main__":
    sys.exit(main())
