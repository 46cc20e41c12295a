#!/usr/bin/python3
"""Cross-check of the creep onset of `powderbed slip` with LIGGGHTS 3.8.0 on the identical layer.

    /usr/bin/python3 bench/liggghts/slip/compare.py RESULT_DIR [--angles 20,25,30] [--work DIR]

RESULT_DIR is the output of `powderbed slip` with the creep onset measured (summary.json,
settled.h5). For each angle (default: the angles powderbed's bisection tried), LIGGGHTS holds the
same settled layer (positions, sizes, velocities, spins, the glued particles of a glued_layer plate
held in place; LIGGGHTS starts with empty tangential histories, powderbed with the ones left by
settling) at that tilt for the same hold, and the creep criterion of calibration/slip.hpp is
applied to its dump: crept on if the median down-slope displacement of the free particles passes
slip_distance at any check, or if over the hold's second half it is at least that over the first
half and above slip_velocity x time. Prints one row per angle: both codes' median displacement at
half and end of the hold and verdict. The slipping angle itself: compare_ramp.py.
"""
import argparse
import json
import math
import os
import subprocess
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
from compare_ramp import dump_frames, write_inputs  # noqa: E402  (the same layer and materials for both checks)


def median_displacements(dump, n_particles):
    """Median down-slope (-x) displacement at every dump frame."""
    frames, first = [], None
    for a in dump_frames(dump):
        if first is None:
            first = a
        frames.append(float(np.median(-(a[:, 1] - first[:, 1]))))
    return frames


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("result_dir")
    ap.add_argument("--angles", default="")
    ap.add_argument("--work", default="")
    args = ap.parse_args()
    work = os.path.abspath(args.work or os.path.join(args.result_dir, "liggghts"))
    os.makedirs(work, exist_ok=True)
    summary, config, mean_d, glued = write_inputs(args.result_dir, work)
    bis = config.get("onset", {}).get("creep_onset", {})
    dt = summary["timestep_s"]
    check = int(round(float(onset.get("check_interval", 2e-5)) / dt))
    hold = float(bis.get("hold_time", 5e-3))
    steps = int(math.ceil(hold / (check * dt) - 1e-9)) * check
    slip_distance = float(bis.get("slip_distance_diameters", 0.5)) * mean_d
    slip_velocity = float(bis.get("slip_velocity", 1e-4))
    ours = {round(t["angle_deg"], 6): t for t in summary.get("creep_trials", [])}
    angles = [float(a) for a in args.angles.split(",")] if args.angles else sorted(ours)
    coh = config["materials"][config["powder"]["material"]].get("cohesion_model", "sjkr")
    print("angle_deg  powderbed: half_um end_um verdict   liggghts: half_um end_um verdict")
    rows = []
    for angle in angles:
        out = os.path.join(work, "trial-%g" % angle)
        subprocess.run(["liggghts", "-in", os.path.join(HERE, "slip_trial.in"), "-var", "angle", repr(angle),
                        "-var", "steps", str(steps), "-var", "check", str(check), "-var", "dt", repr(dt),
                        "-var", "coh", coh, "-var", "glued", str(glued), "-var", "out", out, "-log", out + ".log",
                        "-screen", "none"],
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
