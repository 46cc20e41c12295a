#!/usr/bin/env python3
"""Writes the STL meshes of the paper's spreading geometry for the LIGGGHTS side of
`powderbed bench` (bench/liggghts/bench.in).

usage: make_meshes.py OUTDIR [--fillet-segments N]

The geometry is studies/spreading_geometry.cpp with its defaults (SpreadingGeometry{}): the blocks
rear_table, middle_table, build_plate, far_table and the blade are solid boxes with rounded edges
(fillet 10 um) in PowderBed. Here each block becomes an open surface made of the faces the powder
can reach: flat faces plus the rounded edges approximated by N flat facets per quarter circle
(default 16, chord error 12 nm). The faces span exactly the periodic
width y in [0, 175] um, like the blocks seen through the periodic boundary; faces that are always
hidden (inside another block, below the floor z = 0, beyond the domain) are left out or cut at the
domain. The two planes (floor z = 0, rear wall x = 0) are LIGGGHTS primitive walls in bench.in.
Coordinates are in metres (units si).
"""
import math
import os
import sys

UM = 1e-6

# studies/spreading_geometry.hpp defaults
LX, LY, LZ = 3250 * UM, 175 * UM, 1125 * UM
ACC_START, ACC_LEN, ZONE_GAP, DEP_LEN = 300 * UM, 1250 * UM, 150 * UM, 1250 * UM
BLADE_W, LAYER_GAP, RES_DEPTH, CLEARANCE, FILLET = 250 * UM, 100 * UM, 250 * UM, 25 * UM, 10 * UM

TOP = RES_DEPTH                       # table surface
PLATE = RES_DEPTH - LAYER_GAP         # build plate surface
ACC_END = ACC_START + ACC_LEN
DEP_BEGIN = ACC_END + ZONE_GAP
DEP_END = DEP_BEGIN + DEP_LEN
BLADE_FRONT = ACC_START - CLEARANCE
ZMIN = -0.1 * RES_DEPTH               # domain bottom
SIDE_FOOT = -10 * UM                  # block sides start just below the floor z = 0 (inside the box)
HIDDEN = 10 * UM                      # faces reach this far into a neighbouring block
CEILING = LZ - 5 * UM                 # the blade is cut just below the domain top


def arc(cx, cz, a0, a1, n):
    """Points of a circle of radius FILLET about (cx, cz) from angle a0 to a1 (degrees)."""
    return [(cx + FILLET * math.cos(math.radians(a0 + (a1 - a0) * k / n)),
             cz + FILLET * math.sin(math.radians(a0 + (a1 - a0) * k / n))) for k in range(n + 1)]


def table_profile(x0, x1, top, left_foot, right_foot, n, left=True, right=True):
    """The (x, z) outline of a block seen from -y: up its left face, over the rounded top edges,
    down its right face. `left_foot`/`right_foot` is where each side face starts; a side that is
    None is not there (the block continues past the domain or into another block)."""
    pts = []
    if left:
        pts.append((x0, left_foot))
        pts += arc(x0 + FILLET, top - FILLET, 180, 90, n)
    else:
        pts.append((x0, top))
    if right:
        pts += arc(x1 - FILLET, top - FILLET, 90, 0, n)
        pts.append((x1, right_foot))
    else:
        pts.append((x1, top))
    return pts


def blade_profile(x0, x1, bottom, ceiling, n):
    """Down the blade's rear face, under its rounded lower edges, up its front face."""
    pts = [(x0, ceiling)]
    pts += arc(x0 + FILLET, bottom + FILLET, 180, 270, n)
    pts += arc(x1 - FILLET, bottom + FILLET, 270, 360, n)
    pts.append((x1, ceiling))
    return pts


def extrude(profile):
    """Triangles of the profile swept over y in [0, LY]."""
    tris = []
    for (xa, za), (xb, zb) in zip(profile, profile[1:]):
        if abs(xa - xb) < 1e-12 and abs(za - zb) < 1e-12:
            continue
        a0, b0, a1, b1 = (xa, 0.0, za), (xb, 0.0, zb), (xa, LY, za), (xb, LY, zb)
        tris += [(a0, b0, b1), (a0, b1, a1)]
    return tris


def normal(t):
    (ax, ay, az), (bx, by, bz), (cx, cy, cz) = t
    u, v = (bx - ax, by - ay, bz - az), (cx - ax, cy - ay, cz - az)
    n = (u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0])
    s = math.sqrt(sum(c * c for c in n)) or 1.0
    return tuple(c / s for c in n)


def write_stl(path, name, tris):
    with open(path, "w") as f:
        f.write(f"solid {name}\n")
        for t in tris:
            f.write("  facet normal %.9e %.9e %.9e\n    outer loop\n" % normal(t))
            for p in t:
                f.write("      vertex %.12e %.12e %.12e\n" % p)
            f.write("    endloop\n  endfacet\n")
        f.write(f"endsolid {name}\n")


def meshes(n):
    return {
        # x from the rear wall (x = 0) to the reservoir; its left part is beyond the domain.
        "rear_table": table_profile(0.0, ACC_START, TOP, None, SIDE_FOOT, n, left=False),
        "middle_table": table_profile(ACC_END, DEP_BEGIN, TOP, SIDE_FOOT, PLATE - HIDDEN, n),
        # the build plate runs under both neighbouring tables: only its top face shows.
        "build_plate": [(DEP_BEGIN - HIDDEN, PLATE), (DEP_END + HIDDEN, PLATE)],
        "far_table": table_profile(DEP_END, LX, TOP, PLATE - HIDDEN, None, n, right=False),
        "blade": blade_profile(BLADE_FRONT - BLADE_W, BLADE_FRONT, TOP, CEILING, n),
    }


def main():
    args = sys.argv[1:]
    n = 16
    if "--fillet-segments" in args:
        k = args.index("--fillet-segments")
        n = int(args[k + 1])
        del args[k:k + 2]
    if len(args) != 1:
        sys.exit(__doc__)
    out = args[0]
    os.makedirs(out, exist_ok=True)
    for name, profile in meshes(n).items():
        tris = extrude(profile)
        write_stl(os.path.join(out, name + ".stl"), name, tris)
        print(f"{name}: {len(tris)} triangles")


if __name__ == "__main__":
    main()
