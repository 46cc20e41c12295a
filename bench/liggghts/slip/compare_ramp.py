#!/usr/bin/python3
"""Cross-check of the uniform-slip ramp of `powderbed slip` with LIGGGHTS 3.8.0 on the identical layer.

    /usr/bin/python3 bench/liggghts/slip/compare_ramp.py RESULT_DIR [--beyond DEG] [--work DIR]

RESULT_DIR is the output of `powderbed slip` (summary.json, settled.h5). LIGGGHTS gets the same
settled layer (positions, sizes, velocities, spins; the glued particles of a glued_layer plate held
in place; LIGGGHTS starts with empty tangential springs, powderbed with those left by settling) and
the same tilt: at once to the ramp's start angle, then at the ramp's rate, up to `--beyond` degrees
past powderbed's slipping angle. The uniform-slip criterion of calibration/slip.hpp is applied to
its dump and to powderbed's ramp history alike (the free particles' down-slope velocity that half
their mass exceeds, or their mass-mean velocity, from displacements between frames, above the
threshold for the window and until the mass fraction has moved the distance). Prints both codes'
slipping angle by either velocity and the tilts at which their moved fraction first reaches 0.1,
0.5 and 0.9, and writes compare_ramp.json in the work folder. A powderbed run for this check
tilts in one ramp from start_deg at once (onset.uniform_slip.approach_rate_deg_per_s=0) and starts
it with no tangential springs, as LIGGGHTS does (onset.uniform_slip.forget_contact_history=true).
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


def numbers(m):
    # PyYAML reads YAML 1.1, where 0.2e9 is a string: numbers are converted here.
    return {k: float(v) for k, v in m.items() if k != "cohesion_model" and not isinstance(v, bool)}


def write_inputs(result_dir, work):
    summary = json.load(open(os.path.join(result_dir, "summary.json")))
    config = yaml.safe_load(summary["config"])
    powder = config["powder"]
    mat = numbers(config["materials"][powder["material"]])
    plate = numbers(config["materials"][config.get("plate", {}).get("material", powder["material"])])
    d = np.asarray([float(x) for x in powder["diameters"]])
    f = np.asarray([float(x) for x in powder["number_fractions"]])
    mean_d = float((d * f).sum() / f.sum())
    layer = config["layer"]
    lx, ly = float(layer["length_diameters"]) * mean_d, float(layer["width_diameters"]) * mean_d
    with h5py.File(os.path.join(result_dir, "settled.h5"), "r") as h:
        p = h["particles"]
        x, v, w, dia = p["position"][:], p["velocity"][:], p["angular_velocity"][:], p["diameter"][:]
        fixed = p["fixed"][:].astype(bool) if "fixed" in p else np.zeros(len(dia), bool)
    order = np.concatenate([np.flatnonzero(fixed), np.flatnonzero(~fixed)])  # glued first: ids 1..G
    x[:, 0] %= lx
    x[:, 1] %= ly
    ztop = float((x[:, 2] + dia / 2).max()) + 20 * float(d.max())
    with open(os.path.join(work, "layer.data"), "w") as out:
        out.write("settled layer from %s\n\n%d atoms\n2 atom types\n\n" % (result_dir, len(dia)))
        out.write("0 %.17g xlo xhi\n0 %.17g ylo yhi\n%.17g %.17g zlo zhi\n\nAtoms\n\n" % (lx, ly, -2 * d.max(), ztop))
        for n, k in enumerate(order):
            out.write("%d 1 %.17g %.17g %.17g %.17g %.17g\n" % (n + 1, dia[k], mat["density"], *x[k]))
        out.write("\nVelocities\n\n")
        for n, k in enumerate(order):
            out.write("%d %.17g %.17g %.17g %.17g %.17g %.17g\n" % (n + 1, *v[k], *w[k]))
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
    return summary, config, mean_d, int(fixed.sum())


def dump_frames(dump):
    """The frames of a LIGGGHTS text dump, each an array of its atom rows sorted by id (column 0)."""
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
            yield a[np.argsort(a[:, 0])]
            i = j + 1 + n
        else:
            i += 1


def layer_motion(dump, distance, frame):
    """Per frame: the mass-mean and mass-median down-slope (-x) velocity of the dumped (free)
    particles, from their displacements since the frame before, and the mass fraction moved at
    least `distance` since the first frame."""
    mean, median, moved, first, last, mass = [], [], [], None, None, None
    for a in dump_frames(dump):
        if first is None:
            first, last, mass = a, a, a[:, 1]
        v = -(a[:, 2] - last[:, 2]) / frame
        order = np.argsort(-v)
        half = np.searchsorted(np.cumsum(mass[order]), 0.5 * mass.sum())
        mean.append(float((mass * v).sum() / mass.sum()))
        median.append(float(v[order][min(half, len(a) - 1)]))
        moved.append(float(mass[-(a[:, 2] - first[:, 2]) >= distance].sum() / mass.sum()))
        last = a
    return np.array(mean), np.array(median), np.array(moved)


def slipping_angle(angles, times, velocity, moved, threshold, window, fraction):
    """The criterion of calibration/slip.hpp on sampled series; None if it never holds."""
    start = None
    for k in range(len(angles)):
        if velocity[k] <= threshold:
            start = None
            continue
        if start is None:
            start = k
        if times[k] - times[start] >= window - 1e-12 and moved[k] >= fraction:
            return float(angles[start])
    return None


def crossing(angles, fractions, level):
    k = np.flatnonzero(fractions >= level)
    return float(angles[k[0]]) if len(k) else None


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("result_dir")
    ap.add_argument("--beyond", type=float, default=4.0, help="degrees past powderbed's slipping angle")
    ap.add_argument("--work", default="")
    ap.add_argument("--reuse", action="store_true", help="read the dump of an earlier run in the work folder")
    args = ap.parse_args()
    work = os.path.abspath(args.work or os.path.join(args.result_dir, "liggghts-ramp"))
    os.makedirs(work, exist_ok=True)
    summary, config, mean_d, glued = write_inputs(args.result_dir, work)
    uniform = config.get("onset", {}).get("uniform_slip", {})
    start = float(uniform.get("start_deg", 0.0))
    rate = float(uniform.get("rate_deg_per_s", 100.0))
    level = float(uniform.get("moved_fraction", 0.9))
    distance = float(uniform.get("distance_diameters", 1.0)) * mean_d
    dt = summary["timestep_s"]
    check = 1250  # frames every 5e-5 s at the paper's step
    end = min(90.0, summary["confirmed_deg"] + args.beyond)
    steps = int(math.ceil((end - start) / rate / dt / check)) * check
    coh = config["materials"][config["powder"]["material"]].get("cohesion_model", "sjkr")
    out = os.path.join(work, "ramp")
    if not (args.reuse and os.path.exists(out + ".dump")):
        subprocess.run(["liggghts", "-in", os.path.join(HERE, "slip_ramp.in"), "-var", "start", repr(start),
                        "-var", "rate", repr(rate), "-var", "steps", str(steps), "-var", "check", str(check),
                        "-var", "glued", str(glued), "-var", "dt", repr(dt), "-var", "coh", coh, "-var", "out", out,
                        "-log", out + ".log", "-screen", "none"], cwd=work, check=True)
    frame = check * dt
    their_mean, their_median, theirs = layer_motion(out + ".dump", distance, frame)
    their_angles = start + rate * frame * np.arange(len(theirs))
    their_times = frame * np.arange(len(theirs))
    threshold = float(uniform.get("velocity_threshold", 1e-3))
    window = float(uniform.get("velocity_window", 1e-3))
    h = summary["ramp_history"]
    our_angles, our_times, ours = np.array(h["angle_deg"]), np.array(h["time_s"]), np.array(h["moved_fraction"])
    fmt = lambda v: "%8.2f" % v if v is not None else "     -  "
    print("                                   powderbed (deg)   LIGGGHTS (deg)")
    readings = {}
    for name, our_v, their_v in (("median", h["median_velocity_m_per_s"], their_median),
                                 ("mean", h["mean_velocity_m_per_s"], their_mean)):
        a = slipping_angle(our_angles, our_times, np.array(our_v), ours, threshold, window, level)
        b = slipping_angle(their_angles, their_times, their_v, theirs, threshold, window, level)
        readings[name] = {"powderbed_deg": a, "liggghts_deg": b}
        print("slipping angle, %-6s velocity    %s          %s" % (name, fmt(a), fmt(b)))
    rows = []
    for lv in (0.1, 0.5, 0.9):
        a, b = crossing(our_angles, ours, lv), crossing(their_angles, theirs, lv)
        rows.append({"moved_fraction": lv, "powderbed_deg": a, "liggghts_deg": b})
        print("moved fraction %.1f                 %s          %s" % (lv, fmt(a), fmt(b)))
    json.dump({"result_dir": args.result_dir, "glued": glued, "rate_deg_per_s": rate, "start_deg": start,
               "slipping_angle": readings, "rows": rows, "liggghts_angle_deg": their_angles.tolist(),
               "liggghts_moved_fraction": theirs.tolist(), "liggghts_median_velocity_m_per_s": their_median.tolist(),
               "liggghts_mean_velocity_m_per_s": their_mean.tolist()},
              open(os.path.join(work, "compare_ramp.json"), "w"), indent=1)


if __name__ == "__main__":
    sys.exit(main())
