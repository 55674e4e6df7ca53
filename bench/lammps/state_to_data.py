#!/usr/bin/python3
"""Convert a centridem packing.bin / state.bin into a LAMMPS data file (atom_style sphere, units si).

Input format (scenario/chute.hpp): 8 bytes "CDEMPK02", uint64 n, then n doubles each of
x, y, z, vx, vy, vz, wx, wy, wz, radius, mass, then n uint8 fixed flags (little endian).

Output: box [0, Lx] x [0, top] x [0, Lz]; atom type 1 = flowing, type 2 = fixed base;
Atoms section "id type diameter density x y z" with the density chosen per atom so that
LAMMPS' mass (density * pi d^3 / 6) reproduces centridem's stored mass; Velocities
section "id vx vy vz wx wy wz" (fixed particles written at rest).

The box comes either from --lx/--top/--lz (metres) or from a run's summary.json or
case.toml (--case), as length_x_d * d, top_wall_d * d and length_z_d * d.
Prints one line "flowing N fixed M" on stdout.

Usage: state_to_data.py STATE.bin OUT.data (--case case.toml|summary.json | --lx LX --top TOP --lz LZ)
"""
import argparse
import json
import sys
import tomllib

import numpy as np

MAGIC = b"CDEMPK02"
FIELDS = ("x", "y", "z", "vx", "vy", "vz", "wx", "wy", "wz", "radius", "mass")


def read_state(path):
    raw = open(path, "rb").read()
    if raw[:8] != MAGIC:
        sys.exit(f"{path}: not a centridem packing file (magic {raw[:8]!r})")
    n = int(np.frombuffer(raw, dtype="<u8", count=1, offset=8)[0])
    expected = 16 + 11 * 8 * n + n
    if len(raw) != expected:
        sys.exit(f"{path}: {len(raw)} bytes, expected {expected} for {n} particles")
    cols = np.frombuffer(raw, dtype="<f8", count=11 * n, offset=16).reshape(11, n)
    fixed = np.frombuffer(raw, dtype="u1", count=n, offset=16 + 88 * n).astype(bool)
    return {name: cols[k] for k, name in enumerate(FIELDS)}, fixed


def box_from_case(path):
    """(Lx, top, Lz) in metres from a case.toml or a summary.json (its case_toml)."""
    text = open(path).read()
    if path.endswith(".json"):
        text = json.loads(text)["case_toml"]
    case = tomllib.loads(text)
    d = case.get("material", {}).get("diameter", 1e-4)
    dom = case.get("domain", {})
    return (dom.get("length_x_d", 20.0) * d, dom.get("top_wall_d", 200.0) * d, dom.get("length_z_d", 10.0) * d)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("state")
    ap.add_argument("data")
    ap.add_argument("--case", help="case.toml or summary.json of the run the state belongs to (sets the box)")
    ap.add_argument("--lx", type=float, help="periodic length down the slope, m")
    ap.add_argument("--top", type=float, help="height of the top wall, m")
    ap.add_argument("--lz", type=float, help="periodic length across the slope, m")
    a = ap.parse_args()
    if a.case:
        lx, top, lz = box_from_case(a.case)
    else:
        lx, top, lz = a.lx, a.top, a.lz
    for name, v in (("lx", lx), ("top", top), ("lz", lz)):
        if v is None or not v > 0:
            sys.exit(f"missing or non-positive box length --{name} (or give --case)")

    p, fixed = read_state(a.state)
    n = fixed.size
    x = np.mod(p["x"], lx)
    z = np.mod(p["z"], lz)
    x[x >= lx] = 0.0  # np.mod can round a tiny negative up to exactly L
    z[z >= lz] = 0.0
    y = p["y"]
    if np.any(y < 0) or np.any(y > top):
        sys.exit(f"{a.state}: particles outside 0 <= y <= top = {top}")
    diam = 2.0 * p["radius"]
    density = p["mass"] / (np.pi * diam**3 / 6.0)
    atype = np.where(fixed, 2, 1)
    still = fixed[:, None]
    vel = np.stack([p[k] for k in ("vx", "vy", "vz", "wx", "wy", "wz")], axis=1)
    vel = np.where(still, 0.0, vel)
    ids = np.arange(1, n + 1)

    with open(a.data, "w") as f:
        f.write(f"LAMMPS data file from centridem state {a.state} ({n - fixed.sum()} flowing, {fixed.sum()} fixed)\n\n")
        f.write(f"{n} atoms\n2 atom types\n\n")
        f.write(f"0 {lx:.17g} xlo xhi\n0 {top:.17g} ylo yhi\n0 {lz:.17g} zlo zhi\n\n")
        f.write("Atoms # sphere\n\n")
        for i in range(n):
            f.write(f"{ids[i]} {atype[i]} {diam[i]:.17g} {density[i]:.17g} {x[i]:.17g} {y[i]:.17g} {z[i]:.17g}\n")
        f.write("\nVelocities\n\n")
        for i in range(n):
            v = vel[i]
            f.write(f"{ids[i]} " + " ".join(f"{c:.17g}" for c in v) + "\n")
    print(f"flowing {n - int(fixed.sum())} fixed {int(fixed.sum())}")


if __name__ == "__main__":
    main()
