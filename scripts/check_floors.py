#!/usr/bin/env python3
"""The floors of the source tree, checked: each folder includes only from itself and the floors
below it, and the engine (core/) uses no library but Eigen and OpenMP. Run by ctest (floors); exits
1 naming every include that breaks the rule.

  core/         the DEM engine                       Eigen, OpenMP, the C++ library
  io/           files: YAML, HDF5, JSON, XDMF        core
  parallel/     MPI ranks (optional)                 core
  powder/       the powder and the slope fit         core
  calibration/  virtual experiments, the search      core, io, parallel, powder
  studies/      spreading studies                    core, io, parallel, powder
  apps/         the commands                         every floor
"""
import os
import re
import sys

FLOORS = {
    "core": {"core"},
    "io": {"core", "io"},
    "parallel": {"core", "parallel"},
    "powder": {"core", "powder"},
    "calibration": {"core", "io", "parallel", "powder", "calibration"},
    "studies": {"core", "io", "parallel", "powder", "studies"},
    "apps": {"core", "io", "parallel", "powder", "calibration", "studies", "apps"},
}
# What core/ may take from outside the project: the C++ library (no '/' or '.h'), Eigen and OpenMP.
CORE_SYSTEM = re.compile(r"^(Eigen/\w+|omp\.h|[a-z_]+)$")
INCLUDE = re.compile(r'^\s*#\s*include\s*([<"])([^>"]+)[>"]')


def main(root):
    problems = []
    for floor, allowed in FLOORS.items():
        folder = os.path.join(root, floor)
        for name in sorted(os.listdir(folder)) if os.path.isdir(folder) else []:
            if not name.endswith((".hpp", ".cpp", ".h")):
                continue
            path = os.path.join(folder, name)
            with open(path, encoding="utf-8") as fh:
                for number, line in enumerate(fh, 1):
                    m = INCLUDE.match(line)
                    if not m:
                        continue
                    kind, target = m.groups()
                    top = target.split("/")[0] if "/" in target else None
                    where = f"{floor}/{name}:{number}: #include {kind}{target}{'>' if kind == '<' else chr(34)}"
                    if kind == '"' and top in FLOORS and top not in allowed:
                        problems.append(f"{where}: {floor}/ may include only from {', '.join(sorted(allowed))}")
                    if floor == "core" and kind == "<" and not CORE_SYSTEM.match(target):
                        problems.append(f"{where}: core/ depends on Eigen and OpenMP only")
    for p in problems:
        print(p)
    print(f"floors: {len(problems)} include(s) against the rule" if problems else "floors: every include looks down")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1] if len(sys.argv) > 1 else os.path.join(os.path.dirname(__file__), "..")))
