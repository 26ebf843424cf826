#!/usr/bin/env python3
"""Checks a finished icosahedra run: finite state, no body whose centre is closer to a wall than
0.9 inradius and no two bodies closer than 1.9 inradii (contacts overlap a little by design —
the settled overlaps are about 2 % of the inradius — so a tenth of the inradius is already a
body passing into another), the kinetic energy history, and the packing fraction of the bed's
core.
Usage: examples/icosahedra/check.py RUN_DIR [--half-width 0.015] [--scale 2.0] [--heap]
--heap: a run without walls on a base of fixed bodies (heap.toml): no wall or packing test."""
import csv, math, sys

run = sys.argv[1]
half = float(sys.argv[sys.argv.index("--half-width") + 1]) if "--half-width" in sys.argv else 0.015
scale = float(sys.argv[sys.argv.index("--scale") + 1]) if "--scale" in sys.argv else 2.0
heap = "--heap" in sys.argv
R = 1e-3 * scale                      # circumradius of shapes/icosahedron.stl (1 mm) times scale
phi = (1 + 5 ** 0.5) / 2
r_in = R * phi * phi / (3 ** 0.5 * (1 + phi * phi) ** 0.5)   # inradius of the regular icosahedron
edge = R / math.sin(2 * math.pi / 5)
vol = 5 * (3 + 5 ** 0.5) / 12 * edge ** 3

rows = list(csv.DictReader(open(f"{run}/final.csv")))
pos = [(float(r["x"]), float(r["y"]), float(r["z"])) for r in rows]
bad = [r["id"] for r in rows if not all(math.isfinite(float(r[k])) for k in ("x", "y", "z", "vx", "vy", "vz", "qw"))]
# vertices: the STL's vertices are not needed for the walls test, the circumsphere bounds them;
# a body whose centre is within r_in of a wall must be overlapping it
lowest = min(p[1] for p in pos)
wall_gap = min(min(p[1], half - abs(p[0]), half - abs(p[2])) for p in pos)
# closest pair of centres (grid search)
cell = 2 * R
grid = {}
for i, p in enumerate(pos):
    grid.setdefault(tuple(int(math.floor(c / cell)) for c in p), []).append(i)
dmin = float("inf")
for i, p in enumerate(pos):
    k = tuple(int(math.floor(c / cell)) for c in p)
    for a in (-1, 0, 1):
        for b in (-1, 0, 1):
            for c in (-1, 0, 1):
                for j in grid.get((k[0] + a, k[1] + b, k[2] + c), ()):
                    if j > i:
                        dmin = min(dmin, math.dist(p, pos[j]))
stats = list(csv.DictReader(open(f"{run}/stats.csv")))
ke = [(float(s["time"]), float(s["kinetic_energy"])) for s in stats]
ke_max = max(k for _, k in ke)
top = max(p[1] for p in pos) + R
# packing fraction in the core: centres more than 2R from the walls and the floor, below top - 3R
lo, hi = 2 * R, top - 3 * R
inner = half - 2 * R
n_core = sum(1 for p in pos if lo <= p[1] <= hi and abs(p[0]) <= inner and abs(p[2]) <= inner)
phi_core = n_core * vol / ((2 * inner) ** 2 * (hi - lo)) if hi > lo else float("nan")
print(f"particles {len(rows)}, non-finite {len(bad)}, removed {stats[-1]['removed']}")
print(f"closest centres {dmin:.4e} m = {dmin / r_in:.3f} inradius (>= 1.9 required)")
if not heap:
    print(f"smallest centre-to-wall distance {wall_gap:.4e} m = {wall_gap / r_in:.3f} inradius (>= 0.9 required)")
print(f"kinetic energy: max {ke_max:.3e} J, final {ke[-1][1]:.3e} J ({ke[-1][1] / ke_max:.1e} of max) at t = {ke[-1][0]}")
if not heap:
    print(f"bed top {top:.4e} m; core packing fraction {phi_core:.3f} ({n_core} particles)")
ok = not bad and dmin >= 1.9 * r_in and (heap or wall_gap >= 0.9 * r_in) and ke[-1][1] < 1e-3 * ke_max
print("OK" if ok else "FAILED")
sys.exit(0 if ok else 1)
