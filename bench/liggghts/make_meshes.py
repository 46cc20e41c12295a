#!/usr/bin/env python3
"""Writes the walls of the paper's spreading geometry for the LIGGGHTS side of `powderbed bench`:
STL meshes and walls.in, the LIGGGHTS commands that load them (included by bench.in).

usage: make_meshes.py OUTDIR [--blade-facets N]

The geometry is the layout of studies/spreading_geometry.cpp with its defaults, as geometry.py
copies it. In PowderBed the tables and the build plate are solid boxes with edges rounded by
fillet_radius (10 um), the blade a box with edges rounded by blade_fillet_radius (2 um), its lower
edge blade_clearance (42 um) above the tables (z = 292 um) and the build plate one layer gap
below that (z = 192 um); the floor z = 0 and the rear wall x = 0 are planes. Here:

* the planes are LIGGGHTS primitive walls (zplane 0, xplane 0);
* the flat faces of the tables and of the build plate that the powder can reach are STL meshes
  (rear_table, middle_table, build_plate, far_table), each face ending where its rounded edge
  begins;
* the tables' rounded edges, which run along the periodic y, are LIGGGHTS primitive ycylinder
  walls of the fillet radius about the fillet's axis (edge_rear, edge_mid_in,
  edge_mid_out, edge_far). Over the quarter turn that the box shows, the cylinder
  is the box's surface exactly; the rest of the cylinder lies inside the block. The build plate's
  own edges lie under the tables and are never reached;
* the blade moves (fix move/mesh), so it is one mesh: rear face, rounded lower edges made of N
  flat facets per quarter circle (default 32), lower face, front face. The facets' corners lie on
  the true circle, so the mesh lies inside the rounded box by at most the chord error
  R (1 - cos(pi / 4N)) = 0.60 nm, and no particle overlaps it more than the exact box.

Faces span exactly the periodic width y in [0, L_y], like the blocks seen through the periodic
boundary, cut into equal strips along y where needed so that no triangle is thinner than LIGGGHTS
accepts (smallest angle 1e-3 rad; we keep 1.2e-3). Faces that are always hidden (inside another
block, below the floor, beyond the domain) are left out or cut at the domain. Coordinates are in
metres (units si).

What LIGGGHTS does differently: it sums one contact per wall and per touching triangle, where
PowderBed has one contact per particle and rounded box. A particle within a few hundred nm of the
line where a table's flat face meets its rounded edge touches both the mesh and the cylinder
(two contacts where PowderBed has one, the second shallower); a particle on the blade's 2 um edge
touches up to 2-3 of its facets (the contact patch, ~0.1-0.3 um across, is wider than a facet,
0.1 um). contacts.py counts contacts per particle and box, like PowderBed, and reports the extra
entries.
"""
import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import geometry  # noqa: E402

SIDE_FOOT = -10e-6  # side faces reaching the floor start this far below it (inside the box)
HIDDEN = 10e-6      # faces reach this far into a neighbouring block
CEILING_GAP = 5e-6  # the blade is cut this far below the domain top
BLADE_FACETS = 32
MIN_ANGLE = 1.2e-3  # rad, smallest angle of a triangle (LIGGGHTS refuses below 1e-3)
# Angle (degrees) below which LIGGGHTS treats neighbouring triangles as coplanar (and lets only
# one of them touch a particle). It must stay below the angle between the blade's facets
# (90 / N degrees) and below the triangles' smallest angle; 0.01 degrees catches the triangles of
# a flat face (coplanar to rounding).
CURVATURE_DEG = 0.01

# The meshes in the order walls.in passes them to fix wall/gran; compute wall/gran/local numbers
# them 0, 1, ... in this order.
MESHES = ("rear_table", "middle_table", "build_plate", "far_table", "blade")
# The primitive walls: (LIGGGHTS fix id, PowderBed wall it belongs to).
PRIMITIVES = (("floor", "reservoir_floor"), ("rear", "rear_wall"),
              ("edge_rear", "rear_table"), ("edge_mid_in", "middle_table"),
              ("edge_mid_out", "middle_table"), ("edge_far", "far_table"))


def arc(cx, cz, radius, a0, a1, n):
    """n + 1 points of the circle of `radius` about (cx, cz) from angle a0 to a1 (degrees)."""
    return [(cx + radius * math.cos(math.radians(a0 + (a1 - a0) * k / n)),
             cz + radius * math.sin(math.radians(a0 + (a1 - a0) * k / n))) for k in range(n + 1)]


def blade_profile(box, ceiling, n):
    """Down the blade's rear face, under its rounded lower edges, up its front face."""
    (x0, _, bottom), (x1, _, _) = box.lo, box.hi
    f = box.fillet
    pts = [(x0, ceiling)]
    pts += arc(x0 + f, bottom + f, f, 180, 270, n)
    pts += arc(x1 - f, bottom + f, f, 270, 360, n)
    pts.append((x1, ceiling))
    return pts


def walls(lay, blade_facets=BLADE_FACETS):
    """The meshes as lists of (x, z) polylines (each swept over y) and the primitive walls as
    (fix id, LIGGGHTS primitive arguments)."""
    w = lay.wall
    lx, top, plate = lay.domain_max[0], lay.table_height, lay.build_plate_height
    rear, mid, far = w("rear_table"), w("middle_table"), w("far_table")
    f_r, f_m, f_f = rear.fillet, mid.fillet, far.fillet
    r_x1, m_x0, m_x1, f_x0 = rear.hi[0], mid.lo[0], mid.hi[0], far.lo[0]
    meshes = {
        # top from the rear wall (its own rear edge lies beyond the domain), the reservoir's
        # near wall down to below the floor.
        "rear_table": [[(0.0, top), (r_x1 - f_r, top)], [(r_x1, top - f_r), (r_x1, SIDE_FOOT)]],
        # the reservoir's far wall, the top, the pocket's near wall down into the build plate.
        "middle_table": [[(m_x0, SIDE_FOOT), (m_x0, top - f_m)],
                         [(m_x0 + f_m, top), (m_x1 - f_m, top)],
                         [(m_x1, top - f_m), (m_x1, plate - HIDDEN)]],
        # the build plate runs under both neighbouring tables: only its top face shows.
        "build_plate": [[(lay.deposition_begin - HIDDEN, plate), (lay.deposition_end + HIDDEN, plate)]],
        # the pocket's far wall (from inside the plate), the top up to the domain's end.
        "far_table": [[(f_x0, plate - HIDDEN), (f_x0, top - f_f)], [(f_x0 + f_f, top), (lx, top)]],
        "blade": [blade_profile(w("blade"), lay.domain_max[2] - CEILING_GAP, blade_facets)],
    }
    # ycylinder R zc xc (LIGGGHTS' Cylinder<1>: the second and third arguments are z and x)
    primitives = {
        "floor": "zplane 0.0",
        "rear": "xplane 0.0",
        "edge_rear": f"ycylinder {f_r:.17g} {top - f_r:.17g} {r_x1 - f_r:.17g}",
        "edge_mid_in": f"ycylinder {f_m:.17g} {top - f_m:.17g} {m_x0 + f_m:.17g}",
        "edge_mid_out": f"ycylinder {f_m:.17g} {top - f_m:.17g} {m_x1 - f_m:.17g}",
        "edge_far": f"ycylinder {f_f:.17g} {top - f_f:.17g} {f_x0 + f_f:.17g}",
    }
    assert tuple(primitives) == tuple(p for p, _ in PRIMITIVES) and tuple(meshes) == MESHES
    return meshes, primitives


def extrude(polylines, ly):
    """Triangles of the polylines swept over y in [0, ly], in as many equal strips as the shortest
    segment needs to keep every triangle's smallest angle above MIN_ANGLE (the same strips for
    every segment, so that neighbouring triangles share their edges)."""
    edges = [(a, b) for line in polylines for a, b in zip(line, line[1:]) if math.dist(a, b) > 1e-15]
    shortest = min(math.dist(a, b) for a, b in edges)
    strips = max(1, math.ceil(ly * math.tan(MIN_ANGLE) / shortest))
    ys = [ly * k / strips for k in range(strips + 1)]
    tris = []
    for (xa, za), (xb, zb) in edges:
        for y0, y1 in zip(ys, ys[1:]):
            a0, b0, a1, b1 = (xa, y0, za), (xb, y0, zb), (xa, y1, za), (xb, y1, zb)
            tris += [(a0, b0, b1), (a0, b1, a1)]
    return tris, strips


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
                f.write("      vertex %.17g %.17g %.17g\n" % p)
            f.write("    endloop\n  endfacet\n")
        f.write(f"endsolid {name}\n")


def walls_in(primitives, blade_facets):
    """LIGGGHTS commands for the walls; ${wallmodel} and ${store} are set by bench.in."""
    lines = ["# Walls of the paper's spreading geometry (studies/spreading_geometry.cpp), written by",
             "# bench/liggghts/make_meshes.py (geometry fingerprint " + geometry.fingerprint() + "):",
             "# the planes and the tables' rounded edges as primitive walls, the flat faces and the",
             f"# blade ({blade_facets} facets per rounded edge) as meshes."]
    for fid, args in primitives.items():
        lines.append(f"fix {fid} all wall/gran ${{wallmodel}} primitive type 1 {args} ${{store}}")
    for name in MESHES:
        lines.append(f"fix {name} all mesh/surface file {name}.stl type 1 curvature {CURVATURE_DEG}")
    lines.append(f"fix blocks all wall/gran ${{wallmodel}} mesh n_meshes {len(MESHES)} meshes "
                 + " ".join(MESHES))
    return "\n".join(lines) + "\n"


def main():
    args = sys.argv[1:]
    n = BLADE_FACETS
    if "--blade-facets" in args:
        k = args.index("--blade-facets")
        n = int(args[k + 1])
        del args[k:k + 2]
    if len(args) != 1:
        sys.exit(__doc__)
    out = args[0]
    os.makedirs(out, exist_ok=True)
    lay = geometry.Layout()
    meshes, primitives = walls(lay, n)
    for name, polylines in meshes.items():
        tris, strips = extrude(polylines, lay.width_y)
        write_stl(os.path.join(out, name + ".stl"), name, tris)
        note = ""
        if name == "blade":
            radius = lay.wall("blade").fillet
            note = (f", {n} facets per rounded edge (chord error "
                    f"{radius * (1.0 - math.cos(math.pi / 4 / n)) * 1e9:.3f} nm)")
        print(f"{name}: {len(tris)} triangles in {strips} strip(s) along y{note}")
    with open(os.path.join(out, "walls.in"), "w") as f:
        f.write(walls_in(primitives, n))
    for fid, a in primitives.items():
        print(f"{fid}: {a}")


if __name__ == "__main__":
    main()
