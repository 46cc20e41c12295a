#!/usr/bin/env python3
"""The paper's spreading geometry as `powderbed bench` builds it, for the LIGGGHTS side.

A line-by-line copy of studies/spreading_geometry.hpp (SpreadingGeometry's defaults, in their
order) and of build_spreading_layout (studies/spreading_geometry.cpp), used by make_meshes.py,
export_settled.py and contacts.py. Two checks keep it honest:

* `fingerprint()` is apps/cmd_bench.cpp's bed_fingerprint (FNV-1a over the bytes of
  SpreadingGeometry{} and the powder's material), the hash in the name of the bench cache
  (settled-N-seedS-dtTps-HASH.bin). A cache file of that name was settled by a powderbed whose
  geometry equals this one, field by field; compare.sh refuses to run on any other.
* `check_source(HPP)` compares the defaults with those written in spreading_geometry.hpp.

usage: geometry.py fingerprint
       geometry.py cache-name [--particles 4500] [--seed 1] [--dt 4e-8]
       geometry.py check STUDIES/spreading_geometry.hpp
       geometry.py show
"""
import re
import struct
import sys

# studies/spreading_geometry.hpp, struct SpreadingGeometry: every field, in declaration order,
# with the literal written there (the fingerprint hashes their bytes in this order).
FIELDS = (
    ("length_x", 3250e-6),
    ("width_y", 175e-6),
    ("height_z", 1125e-6),
    ("accumulation_length", 1250e-6),
    ("zone_gap", 150e-6),
    ("deposition_length", 1250e-6),
    ("blade_width", 250e-6),
    ("layer_gap", 100e-6),
    ("reservoir_depth", 250e-6),
    ("accumulation_start", 300e-6),
    ("blade_start_clearance", 25e-6),
    ("fillet_radius", 10e-6),
    ("blade_fillet_radius", 2e-6),
    ("blade_clearance", 42e-6),
    ("blade_overrun", 275e-6),
)

# powder/powder.cpp, paper_powder(), in the order bed_fingerprint mixes them (the order of
# io/material_schema.cpp's table):
# density, youngs_modulus, poisson_ratio, restitution, sliding_friction, rolling_friction,
# cohesion_energy_density.
POWDER = (9187.0, 0.2e9, 0.3, 0.7, 0.7, 0.15, 9e4)


class Geometry:
    def __init__(self, **overrides):
        for name, value in FIELDS:
            setattr(self, name, float(overrides.pop(name, value)))
        if overrides:
            raise TypeError(f"unknown geometry fields {sorted(overrides)}")

    def values(self):
        return [getattr(self, name) for name, _ in FIELDS]


def fingerprint(g=None, powder=POWDER):
    """apps/cmd_bench.cpp bed_fingerprint, as the 16 hex digits of the cache file name."""
    g = g or Geometry()
    h = 1469598103934665603
    data = struct.pack(f"<{len(FIELDS)}d", *g.values()) + struct.pack(f"<{len(powder)}d", *powder)
    for b in data:
        h = ((h ^ b) * 1099511628211) & 0xFFFFFFFFFFFFFFFF
    return f"{h:016x}"


def cache_name(particles=4500, seed=1, dt=4e-8, g=None):
    """apps/cmd_bench.cpp cache_file, without the folder."""
    return f"settled-{particles}-seed{seed}-dt{round(dt * 1e12)}ps-{fingerprint(g)}.bin"


class Box:
    """A solid box with rounded edges (core/walls.cpp: the Minkowski sum of a core box and a
    sphere of the fillet radius)."""
    kind = "box"

    def __init__(self, name, lo, hi, fillet):
        self.name, self.lo, self.hi, self.fillet = name, tuple(lo), tuple(hi), fillet

    def distance(self, p):
        """Signed distance from point p to the surface (negative inside), core/walls.cpp box()."""
        f = self.fillet
        q = [min(max(c, a + f), b - f) for c, a, b in zip(p, self.lo, self.hi)]
        d = sum((c - e) ** 2 for c, e in zip(p, q)) ** 0.5
        if d > 0.0:
            return d - f
        return -min(min(c - a, b - c) for c, a, b in zip(p, self.lo, self.hi))


class Plane:
    kind = "plane"

    def __init__(self, name, point, normal):
        self.name, self.point, self.normal = name, tuple(point), tuple(normal)

    def distance(self, p):
        return sum((c - a) * n for c, a, n in zip(p, self.point, self.normal))


class Layout:
    """build_spreading_layout(g, material): the domain, the walls (in order) and the landmarks."""

    def __init__(self, g=None):
        g = g or Geometry()
        self.geometry = g
        self.width_y = g.width_y
        self.table_height = g.reservoir_depth
        self.build_plate_height = g.reservoir_depth + g.blade_clearance - g.layer_gap
        self.accumulation_begin = g.accumulation_start
        self.accumulation_end = self.accumulation_begin + g.accumulation_length
        self.deposition_begin = self.accumulation_end + g.zone_gap
        self.deposition_end = self.deposition_begin + g.deposition_length
        self.blade_front_start = self.accumulation_begin - g.blade_start_clearance
        self.blade_front_stop = self.deposition_end + g.blade_overrun
        self.blade_bottom = self.table_height + g.blade_clearance

        self.domain_min = (0.0, 0.0, -0.1 * g.reservoir_depth)
        self.domain_max = (g.length_x, g.width_y, g.height_z)
        self.periodic = (False, True, False)

        y_lo, y_hi = -g.width_y, 2.0 * g.width_y
        below = -g.reservoir_depth
        f = g.fillet_radius
        margin = 4.0 * f
        top = self.table_height
        self.margin = margin
        self.walls = [
            Plane("reservoir_floor", (0, 0, 0), (0, 0, 1)),
            Plane("rear_wall", (0, 0, 0), (1, 0, 0)),
            Box("rear_table", (-margin, y_lo, below), (self.accumulation_begin, y_hi, top), f),
            Box("middle_table", (self.accumulation_end, y_lo, below),
                (self.deposition_begin, y_hi, top), f),
            Box("build_plate", (self.deposition_begin - margin, y_lo, below),
                (self.deposition_end + margin, y_hi, self.build_plate_height), f),
            Box("far_table", (self.deposition_end, y_lo, below), (g.length_x + margin, y_hi, top), f),
            Box("blade", (self.blade_front_start - g.blade_width, y_lo, self.blade_bottom),
                (self.blade_front_start, y_hi, g.height_z + margin), g.blade_fillet_radius),
        ]
        self.blade = len(self.walls) - 1

    def wall(self, name):
        return next(w for w in self.walls if w.name == name)


def check_source(path):
    """Differences between FIELDS and the defaults written in spreading_geometry.hpp."""
    text = open(path).read()
    body = text[text.index("struct SpreadingGeometry"):]
    body = body[:body.index("};")]
    found = [(m[1], float(m[2])) for m in
             re.finditer(r"^\s*double\s+(\w+)\s*=\s*([-+0-9.eE]+)\s*;", body, re.M)]
    problems = []
    if [n for n, _ in found] != [n for n, _ in FIELDS]:
        problems.append(f"fields {[n for n, _ in found]} != {[n for n, _ in FIELDS]}")
    for (n, v), (n2, v2) in zip(found, FIELDS):
        if n == n2 and v != v2:
            problems.append(f"{n} = {v!r} in {path}, {v2!r} here")
    return problems


def main():
    args = sys.argv[1:]
    if args[:1] == ["fingerprint"]:
        print(fingerprint())
    elif args[:1] == ["cache-name"]:
        opts = {"--particles": 4500, "--seed": 1, "--dt": 4e-8}
        rest = args[1:]
        while rest:
            if rest[0] not in opts or len(rest) < 2:
                sys.exit(__doc__)
            opts[rest[0]] = type(opts[rest[0]])(rest[1])
            rest = rest[2:]
        print(cache_name(opts["--particles"], opts["--seed"], opts["--dt"]))
    elif args[:1] == ["check"] and len(args) == 2:
        problems = check_source(args[1])
        for p in problems:
            print(f"geometry.py differs from the C++ defaults: {p}", file=sys.stderr)
        sys.exit(1 if problems else 0)
    elif args[:1] == ["show"]:
        lay = Layout()
        for k in ("table_height", "build_plate_height", "accumulation_begin", "accumulation_end",
                  "deposition_begin", "deposition_end", "blade_front_start", "blade_front_stop",
                  "blade_bottom", "domain_min", "domain_max"):
            print(f"{k}: {getattr(lay, k)}")
        for w in lay.walls:
            if w.kind == "box":
                print(f"{w.name}: box {w.lo} .. {w.hi}, fillet {w.fillet}")
            else:
                print(f"{w.name}: plane through {w.point}, normal {w.normal}")
        print(f"fingerprint {fingerprint()}")
    else:
        sys.exit(__doc__)


if __name__ == "__main__":
    main()
