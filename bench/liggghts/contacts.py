#!/usr/bin/env python3
"""Counts the touching contacts of a bench state with PowderBed's exact geometry.

usage: contacts.py STATE [--blade-dx DX] [--json]

STATE is a LIGGGHTS data file (export_settled.py) or a LIGGGHTS custom dump with the columns
id x y z radius (bench.in writes atoms.dump; the last snapshot is used). Contacts are counted like
PowderBed's Simulation::contact_count and wall_contact_count: a pair touches when the centre
distance (periodic in y) is below the sum of the radii, a particle touches a wall when its distance
to it is below its radius. The walls are those of studies/spreading_geometry.cpp: the planes z = 0
and x = 0 and the boxes with rounded edges (fillet 10 um, Minkowski rounding, as core/walls.cpp),
the blade shifted by DX metres along +x (default 0).
Prints pairs, the contacts of every wall and contacts per particle = (2 pairs + walls) / n, the
figure `powderbed bench` reports.
"""
import json
import math
import sys

UM = 1e-6
LY = 175 * UM
F = 10 * UM
M = 4 * F
# studies/spreading_geometry.cpp, build_spreading_layout(SpreadingGeometry{})
BOXES = {
    "rear_table": ((-M, -LY, -250 * UM), (300 * UM, 2 * LY, 250 * UM)),
    "middle_table": ((1550 * UM, -LY, -250 * UM), (1700 * UM, 2 * LY, 250 * UM)),
    "build_plate": ((1700 * UM - M, -LY, -250 * UM), (2950 * UM + M, 2 * LY, 150 * UM)),
    "far_table": ((2950 * UM, -LY, -250 * UM), (3250 * UM + M, 2 * LY, 250 * UM)),
    "blade": ((25 * UM, -LY, 250 * UM), (275 * UM, 2 * LY, 1125 * UM + M)),
}


def read_state(path):
    """[(x, y, z, r)] from a data file or the last snapshot of a custom dump."""
    lines = open(path).read().splitlines()
    if lines and lines[0].startswith("ITEM:"):
        starts = [k for k, l in enumerate(lines) if l.startswith("ITEM: TIMESTEP")]
        k = starts[-1]
        n = int(lines[k + 3])
        cols = lines[k + 8].split()[2:]
        ix, iy, iz, ir = (cols.index(c) for c in ("x", "y", "z", "radius"))
        rows = [lines[k + 9 + a].split() for a in range(n)]
        return [(float(r[ix]), float(r[iy]), float(r[iz]), float(r[ir])) for r in rows]
    out, section = [], None
    for line in lines:
        s = line.split("#")[0].strip()
        if s in ("Atoms", "Velocities"):
            section = s
            continue
        if section == "Atoms" and s:
            f = s.split()
            out.append((float(f[4]), float(f[5]), float(f[6]), 0.5 * float(f[2])))
    return out


def box_distance(lo, hi, p):
    core_lo = [a + F for a in lo]
    core_hi = [b - F for b in hi]
    q = [min(max(c, a), b) for c, a, b in zip(p, core_lo, core_hi)]
    d = math.dist(p, q)
    if d > 0.0:
        return d - F
    return -min(min(c - a, b - c) for c, a, b in zip(p, lo, hi))


def count(state, blade_dx=0.0):
    n = len(state)
    walls = {"reservoir_floor": 0, "rear_wall": 0}
    walls.update({k: 0 for k in BOXES})
    for (x, y, z, r) in state:
        walls["reservoir_floor"] += z < r
        walls["rear_wall"] += x < r
        for name, (lo, hi) in BOXES.items():
            p = (x - blade_dx, y, z) if name == "blade" else (x, y, z)
            walls[name] += box_distance(lo, hi, p) < r
    # pairs on a cell grid, periodic in y
    rmax = max(s[3] for s in state)
    cell = 2.0 * rmax
    ny = max(1, int(LY // cell))
    cy = LY / ny
    grid = {}
    for i, (x, y, z, r) in enumerate(state):
        key = (math.floor(x / cell), int((y % LY) // cy) % ny, math.floor(z / cell))
        grid.setdefault(key, []).append(i)
    pairs = 0
    for (gx, gy, gz), members in grid.items():
        for dx in (-1, 0, 1):
            for dyc in sorted({(gy + d) % ny for d in (-1, 0, 1)}):
                for dz in (-1, 0, 1):
                    other = grid.get((gx + dx, dyc, gz + dz))
                    if not other:
                        continue
                    for i in members:
                        xi, yi, zi, ri = state[i]
                        for j in other:
                            if j <= i:
                                continue
                            xj, yj, zj, rj = state[j]
                            ddy = (yi - yj + 0.5 * LY) % LY - 0.5 * LY
                            if (xi - xj) ** 2 + ddy ** 2 + (zi - zj) ** 2 < (ri + rj) ** 2:
                                pairs += 1
    total_walls = sum(walls.values())
    return {"particles": n, "pairs": pairs, "walls": walls, "wall_contacts": total_walls,
            "contacts_per_particle": (2.0 * pairs + total_walls) / max(1, n)}


def main():
    args = sys.argv[1:]
    dx, as_json = 0.0, False
    if "--blade-dx" in args:
        k = args.index("--blade-dx")
        dx = float(args[k + 1])
        del args[k:k + 2]
    if "--json" in args:
        args.remove("--json")
        as_json = True
    if len(args) != 1:
        sys.exit(__doc__)
    c = count(read_state(args[0]), dx)
    if as_json:
        print(json.dumps(c))
        return
    print(f"particles {c['particles']}, pair contacts {c['pairs']}, wall contacts {c['wall_contacts']}")
    for name, k in c["walls"].items():
        print(f"  {name}: {k}")
    print(f"contacts per particle {c['contacts_per_particle']:.3f}")


if __name__ == "__main__":
    main()
