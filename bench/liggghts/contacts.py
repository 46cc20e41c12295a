#!/usr/bin/env python3
"""Counts the touching contacts of a bench state with PowderBed's exact geometry, and compares them
with those LIGGGHTS reports.

usage: contacts.py STATE [--blade-dx DX] [--json]
       contacts.py --run DIR [--blade-speed V] [--dt 4e-8] [--json]

STATE is a LIGGGHTS data file (export_settled.py) or a LIGGGHTS custom dump with the columns
id x y z radius (bench.in writes atoms.dump; the last snapshot is used). Contacts are counted like
PowderBed's Simulation::contact_count and wall_contact_count: a pair touches when the centre
distance (periodic in y) is below the sum of the radii, a particle touches a wall when its distance
to it is below its radius (one contact per particle and wall). The walls are those of
studies/spreading_geometry.cpp (geometry.py): the planes z = 0 and x = 0 and the boxes with rounded
edges (Minkowski rounding, as core/walls.cpp), the blade shifted by DX metres along +x (default 0).
Prints pairs, the contacts and the deepest overlap of every wall and contacts per particle =
(2 pairs + walls) / n, the figure `powderbed bench` reports.

--run DIR compares, for every snapshot of a LIGGGHTS run folder of bench.in (atoms.dump,
pairs.local, mesh.local; the first snapshot is step 0), the contacts LIGGGHTS reports with the
exact count on LIGGGHTS' own particle positions (the blade shifted by V x dt x step): its touching
pairs (compute pair/gran/local), its mesh contacts (compute wall/gran/local, one entry per touching
triangle; the depth recovered from the contact area it reports, pi (r^2 - d^2) for a centre at
distance d) and its primitive-wall contacts (the walls' stored force on each particle is nonzero;
the depth is the particle's distance to that plane or cylinder). A PowderBed wall is made of
several LIGGGHTS walls (make_meshes.py: a table's flat faces are a mesh, its rounded edges
cylinders): its LIGGGHTS count is the number of particles touching any of them, like PowderBed's
one contact per particle and wall; "extra" counts the further contacts LIGGGHTS applies forces for
(a particle touching two triangles, or a face and a rounded edge, of the same PowderBed wall).
"""
import json
import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import geometry  # noqa: E402
from make_meshes import MESHES, PRIMITIVES, walls  # noqa: E402

LAYOUT = geometry.Layout()
LY = LAYOUT.width_y
PRIMITIVE_WALL = dict(PRIMITIVES)  # LIGGGHTS fix id -> PowderBed wall


def primitive_distance(args, p):
    """Distance from point p to a LIGGGHTS primitive wall (make_meshes.walls' arguments)."""
    kind, *v = args.split()
    v = [float(a) for a in v]
    if kind == "zplane":
        return abs(p[2] - v[0])
    if kind == "xplane":
        return abs(p[0] - v[0])
    if kind == "ycylinder":  # radius, z and x of the axis
        return abs(math.hypot(p[2] - v[1], p[0] - v[2]) - v[0])
    raise ValueError(kind)


PRIMITIVE_ARGS = walls(LAYOUT)[1]


def read_snapshots(path, with_walls=False):
    """[(step, [(id, x, y, z, r)])] of a LIGGGHTS custom dump; with_walls adds to each atom the
    set of primitive walls (fix ids) whose stored force on it (f_force_ID[1-3]) is nonzero."""
    lines = open(path).read().splitlines()
    out = []
    starts = [k for k, l in enumerate(lines) if l.startswith("ITEM: TIMESTEP")]
    for k in starts:
        step = int(lines[k + 1])
        n = int(lines[k + 3])
        cols = lines[k + 8].split()[2:]
        ii, ix, iy, iz, ir = (cols.index(c) for c in ("id", "x", "y", "z", "radius"))
        force_cols = {}
        for c, name in enumerate(cols):
            if name.startswith("f_force_"):
                force_cols.setdefault(name[len("f_force_"):name.index("[")], []).append(c)
        atoms = []
        for a in range(n):
            r = lines[k + 9 + a].split()
            atom = (int(r[ii]), float(r[ix]), float(r[iy]), float(r[iz]), float(r[ir]))
            if with_walls:
                atom += ({fid for fid, cs in force_cols.items() if any(float(r[c]) != 0.0 for c in cs)},)
            atoms.append(atom)
        out.append((step, atoms))
    return out


def read_state(path):
    """[(x, y, z, r)] from a data file or the last snapshot of a custom dump."""
    first = open(path).readline()
    if first.startswith("ITEM:"):
        return [s[1:] for s in read_snapshots(path)[-1][1]]
    out, section = [], None
    for line in open(path).read().splitlines():
        s = line.split("#")[0].strip()
        if s in ("Atoms", "Velocities"):
            section = s
            continue
        if section == "Atoms" and s:
            f = s.split()
            out.append((float(f[4]), float(f[5]), float(f[6]), 0.5 * float(f[2])))
    return out


def count(state, blade_dx=0.0):
    """PowderBed's contact counts of a state [(x, y, z, r)], the blade shifted by blade_dx."""
    n = len(state)
    walls = {w.name: 0 for w in LAYOUT.walls}
    deepest = {w.name: 0.0 for w in LAYOUT.walls}
    for (x, y, z, r) in state:
        for w in LAYOUT.walls:
            p = (x - blade_dx, y, z) if w.name == "blade" else (x, y, z)
            overlap = r - w.distance(p)
            if overlap > 0.0:
                walls[w.name] += 1
                deepest[w.name] = max(deepest[w.name], overlap)
    # pairs on a cell grid, periodic in y
    rmax = max(s[3] for s in state)
    cell = 2.0 * rmax
    ny = max(1, int(LY // cell))
    cy = LY / ny
    grid = {}
    for i, (x, y, z, r) in enumerate(state):
        key = (math.floor(x / cell), int((y % LY) // cy) % ny, math.floor(z / cell))
        grid.setdefault(key, []).append(i)
    pairs, deepest_pair = 0, 0.0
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
                            d2 = (xi - xj) ** 2 + ddy ** 2 + (zi - zj) ** 2
                            if d2 < (ri + rj) ** 2:
                                pairs += 1
                                deepest_pair = max(deepest_pair, ri + rj - math.sqrt(d2))
    total_walls = sum(walls.values())
    return {"particles": n, "pairs": pairs, "walls": walls, "wall_contacts": total_walls,
            "contacts_per_particle": (2.0 * pairs + total_walls) / max(1, n),
            "deepest_wall_overlap_m": deepest, "deepest_pair_overlap_m": deepest_pair}


def read_local(path):
    """[(step, [[values]])] of a LIGGGHTS local dump."""
    lines = open(path).read().splitlines()
    out = []
    for k, line in enumerate(lines):
        if line.startswith("ITEM: TIMESTEP"):
            step = int(lines[k + 1])
            n = int(lines[k + 3])
            out.append((step, [[float(v) for v in lines[k + 9 + a].split()] for a in range(n)]))
    return out


def liggghts_snapshot(atoms, pairs, mesh, blade_dx=0.0):
    """LIGGGHTS' contacts at one step: atoms [(id, x, y, z, r, primitive walls touched)], the rows
    of pairs.local and of mesh.local (mesh index, triangle id, atom id, contact area)."""
    by_id = {a[0]: a for a in atoms}
    touching = {w.name: set() for w in LAYOUT.walls}
    deepest = {w.name: 0.0 for w in LAYOUT.walls}
    entries = {w.name: 0 for w in LAYOUT.walls}
    # the deepest excess of a LIGGGHTS overlap over the exact one of the same particle and wall
    excess = {w.name: -math.inf for w in LAYOUT.walls}

    def add(name, tag, overlap):
        touching[name].add(tag)
        entries[name] += 1
        deepest[name] = max(deepest[name], overlap)
        _, x, y, z, r = by_id[tag][:5]
        p = (x - blade_dx, y, z) if name == "blade" else (x, y, z)
        excess[name] = max(excess[name], overlap - (r - LAYOUT.wall(name).distance(p)))

    for row in mesh:
        tag = int(row[2])
        r = by_id[tag][4]
        add(MESHES[int(row[0])], tag, r - math.sqrt(max(0.0, r * r - row[3] / math.pi)))
    for (tag, x, y, z, r, prims) in atoms:
        for fid in prims:
            add(PRIMITIVE_WALL[fid], tag, r - primitive_distance(PRIMITIVE_ARGS[fid], (x, y, z)))
    walls_count = {name: len(v) for name, v in touching.items()}
    return {"pairs": len(pairs), "walls": walls_count,
            "extra_wall_entries": {n: entries[n] - walls_count[n] for n in entries},
            "deepest_wall_overlap_m": deepest,
            "max_overlap_excess_over_exact_m": {n: (v if v > -math.inf else None)
                                                for n, v in excess.items()}}


def compare_run(folder, blade_speed=0.0, dt=4e-8):
    """Per snapshot: LIGGGHTS' contacts and PowderBed's exact count on the same positions."""
    snaps = read_snapshots(os.path.join(folder, "atoms.dump"), with_walls=True)
    pairs = dict(read_local(os.path.join(folder, "pairs.local")))
    mesh = dict(read_local(os.path.join(folder, "mesh.local")))
    out = []
    for step, atoms in snaps:
        dx = blade_speed * dt * step
        exact = count([a[1:5] for a in atoms], dx)
        lig = liggghts_snapshot(atoms, pairs.get(step, []), mesh.get(step, []), dx)
        lig["wall_contacts"] = sum(lig["walls"].values())
        n = len(atoms)
        lig["contacts_per_particle"] = (2.0 * lig["pairs"] + lig["wall_contacts"]) / max(1, n)
        out.append({"step": step, "particles": n, "liggghts": lig, "exact": exact})
    return out


def print_comparison(rows):
    for r in rows:
        lig, ex = r["liggghts"], r["exact"]
        print(f"step {r['step']}: {r['particles']} particles")
        print(f"  {'':16} {'LIGGGHTS':>9} {'exact':>9} {'extra':>6}   deepest overlap nm "
              "(LIGGGHTS / exact), largest LIGGGHTS - exact of one particle")
        print(f"  {'pairs':16} {lig['pairs']:9d} {ex['pairs']:9d} {'':6}   "
              f"- / {ex['deepest_pair_overlap_m'] * 1e9:.4f}")
        for w in LAYOUT.walls:
            name = w.name
            print(f"  {name:16} {lig['walls'][name]:9d} {ex['walls'][name]:9d} "
                  f"{lig['extra_wall_entries'][name]:6d}   "
                  f"{lig['deepest_wall_overlap_m'][name] * 1e9:.4f} / "
                  f"{ex['deepest_wall_overlap_m'][name] * 1e9:.4f}"
                  + (f", {e * 1e9:+.2e}" if (e := lig['max_overlap_excess_over_exact_m'][name])
                     is not None else ""))
        print(f"  {'contacts/p':16} {lig['contacts_per_particle']:9.4f} "
              f"{ex['contacts_per_particle']:9.4f}")


def main():
    args = sys.argv[1:]
    opts = {"--blade-dx": 0.0, "--blade-speed": 0.0, "--dt": 4e-8}
    run, as_json = None, False
    if "--json" in args:
        args.remove("--json")
        as_json = True
    if "--run" in args:
        k = args.index("--run")
        run = args[k + 1]
        del args[k:k + 2]
    for key in opts:
        if key in args:
            k = args.index(key)
            opts[key] = float(args[k + 1])
            del args[k:k + 2]
    if run is not None:
        if args:
            sys.exit(__doc__)
        rows = compare_run(run, opts["--blade-speed"], opts["--dt"])
        if as_json:
            print(json.dumps(rows))
        else:
            print_comparison(rows)
        return
    if len(args) != 1:
        sys.exit(__doc__)
    c = count(read_state(args[0]), opts["--blade-dx"])
    if as_json:
        print(json.dumps(c))
        return
    print(f"particles {c['particles']}, pair contacts {c['pairs']}, wall contacts {c['wall_contacts']}")
    for name, k in c["walls"].items():
        print(f"  {name}: {k} (deepest {c['deepest_wall_overlap_m'][name] * 1e9:.4f} nm)")
    print(f"contacts per particle {c['contacts_per_particle']:.3f}")


if __name__ == "__main__":
    main()
