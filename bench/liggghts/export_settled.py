#!/usr/bin/env python3
"""Converts the settled bed cached by `powderbed bench` into a LIGGGHTS data file.

usage: export_settled.py CACHE.bin OUT.data [--density 9187] [--any-geometry]

The cache (apps/cmd_bench.cpp, save_state) is: uint64 n, then n positions, n velocities, n angular
velocities (each 3 little-endian doubles, m, m/s, rad/s) and n diameters (doubles, m). The data file
is atom_style granular (like bench/liggghts/oracle/*.data): the Atoms section is
`id type diameter density x y z`, the Velocities section `id vx vy vz omegax omegay omegaz`.
The box is the bench domain of studies/spreading_geometry.cpp (geometry.py): x [0, 3250] um,
y [0, 175] um (periodic; positions are wrapped into it), z [-25, 1125] um.

The cache's name ends in the fingerprint of the geometry and powder it was settled in
(settled-N-seedS-dtTps-HASH.bin, apps/cmd_bench.cpp). A file whose HASH is not geometry.py's (or
an old cache without one) holds a bed settled in another geometry, which would start overlapping
or hanging above the walls here: it is refused unless --any-geometry is given.
"""
import os
import re
import struct
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import geometry  # noqa: E402

_LAYOUT = geometry.Layout()
X_LO, Y_LO, Z_LO = _LAYOUT.domain_min
X_HI, Y_HI, Z_HI = _LAYOUT.domain_max


def read_cache(path):
    with open(path, "rb") as f:
        raw = f.read()
    (n,) = struct.unpack_from("<Q", raw, 0)
    expected = 8 + n * (3 * 24 + 8)
    if len(raw) != expected:
        sys.exit(f"{path}: {len(raw)} bytes, expected {expected} for {n} particles")
    off = 8

    def vec3s():
        nonlocal off
        vals = struct.unpack_from(f"<{3 * n}d", raw, off)
        off += 24 * n
        return [vals[3 * i:3 * i + 3] for i in range(n)]

    pos, vel, spin = vec3s(), vec3s(), vec3s()
    diam = struct.unpack_from(f"<{n}d", raw, off)
    return pos, vel, spin, diam


def main():
    args = sys.argv[1:]
    density = 9187.0
    if "--density" in args:
        k = args.index("--density")
        density = float(args[k + 1])
        del args[k:k + 2]
    any_geometry = "--any-geometry" in args
    if any_geometry:
        args.remove("--any-geometry")
    if len(args) != 2:
        sys.exit(__doc__)
    m = re.search(r"-([0-9a-f]{16})\.bin$", os.path.basename(args[0]))
    expected = geometry.fingerprint()
    if not any_geometry and (not m or m[1] != expected):
        sys.exit(f"{args[0]}: not a bed settled in this geometry (its name should end in "
                 f"-{expected}.bin, geometry.py's fingerprint; see --any-geometry)")
    pos, vel, spin, diam = read_cache(args[0])
    n = len(pos)
    ly = Y_HI - Y_LO
    lines = [f"PowderBed bench: settled bed of {n} particles exported from {args[0]}", "",
             f"{n} atoms", "1 atom types", "",
             f"{X_LO:.17g} {X_HI:.17g} xlo xhi", f"{Y_LO:.17g} {Y_HI:.17g} ylo yhi",
             f"{Z_LO:.17g} {Z_HI:.17g} zlo zhi", "", "Atoms", ""]
    outside = 0
    for i, ((x, y, z), d) in enumerate(zip(pos, diam), start=1):
        y = Y_LO + (y - Y_LO) % ly
        if y >= Y_HI:
            y -= ly
        if not (X_LO <= x <= X_HI and Z_LO <= z <= Z_HI):
            outside += 1
        lines.append(f"{i} 1 {d:.17g} {density:.17g} {x:.17g} {y:.17g} {z:.17g}")
    lines += ["", "Velocities", ""]
    for i, ((vx, vy, vz), (wx, wy, wz)) in enumerate(zip(vel, spin), start=1):
        lines.append(f"{i} {vx:.17g} {vy:.17g} {vz:.17g} {wx:.17g} {wy:.17g} {wz:.17g}")
    with open(args[1], "w") as f:
        f.write("\n".join(lines) + "\n")
    if outside:
        sys.exit(f"{outside} particles lie outside the box")
    print(f"wrote {args[1]}: {n} particles, d {min(diam) * 1e6:.1f}-{max(diam) * 1e6:.1f} um")


if __name__ == "__main__":
    main()
