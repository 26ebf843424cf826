#!/usr/bin/env python3
"""Checks a finished pour of mesh grains (and spheres) into a box of planes: the run completed
with nothing lost or non-finite; every grain inside the box (its mesh's vertices, posed as
final.csv says, against the floor and the four side walls); the deepest contact of the run and
of the end (stats.csv's max_overlap, the volumetric depth V°/A_c, or a sphere overlap) against
the grain size; the kinetic energy at the end against its peak; the packing fraction of the bed.

Usage: examples/alumina/check.py RUN_DIR --half-width H --shape NAME=STL [--shape ...]
       [--max-ke-ratio 1e-6] [--max-depth 0.05]
Rows whose shape is not named are spheres (their radius column). No third-party modules."""
import csv, json, math, struct, sys


def arg(name, default=None):
    return sys.argv[sys.argv.index(name) + 1] if name in sys.argv else default


def read_stl(path):
    """The triangles of an ASCII or binary STL file."""
    data = open(path, "rb").read()
    tris = []
    if data[:5] == b"solid" and b"facet" in data[:300]:
        pts = [tuple(float(v) for v in line.split()[1:4]) for line in data.decode().splitlines()
               if line.strip().startswith("vertex")]
        tris = [pts[i:i + 3] for i in range(0, len(pts), 3)]
    else:
        n = struct.unpack("<I", data[80:84])[0]
        for k in range(n):
            v = struct.unpack("<12f", data[84 + 50 * k: 84 + 50 * k + 48])
            tris.append([v[3:6], v[6:9], v[9:12]])
    return tris


def volume_centroid(tris):
    vol, m = 0.0, [0.0, 0.0, 0.0]
    for a, b, c in tris:
        v = (a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0])
             + a[2] * (b[0] * c[1] - b[1] * c[0])) / 6.0
        vol += v
        for i in range(3):
            m[i] += v * (a[i] + b[i] + c[i]) / 4.0
    return vol, [x / vol for x in m]


def rotate(q, v):
    w, x, y, z = q
    # v + 2 u × (u × v + w v), u = (x, y, z)
    ux = (y * v[2] - z * v[1] + w * v[0], z * v[0] - x * v[2] + w * v[1], x * v[1] - y * v[0] + w * v[2])
    return (v[0] + 2 * (y * ux[2] - z * ux[1]), v[1] + 2 * (z * ux[0] - x * ux[2]), v[2] + 2 * (x * ux[1] - y * ux[0]))


run = sys.argv[1]
half = float(arg("--half-width", "0.04"))
max_ke_ratio = float(arg("--max-ke-ratio", "1e-6"))
max_depth = float(arg("--max-depth", "0.05"))
shapes = {}
for k, a in enumerate(sys.argv):
    if a == "--shape":
        name, path = sys.argv[k + 1].split("=", 1)
        tris = read_stl(path)
        vol, c = volume_centroid(tris)
        verts = sorted({p for t in tris for p in t})
        shapes[name] = (vol, c, verts, 2 * (3 * vol / (4 * math.pi)) ** (1 / 3))

summary = json.load(open(f"{run}/summary.json"))
rows = list(csv.DictReader(open(f"{run}/final.csv")))
stats = list(csv.DictReader(open(f"{run}/stats.csv")))
fields = ("x", "y", "z", "vx", "vy", "vz", "qw", "qx", "qy", "qz")
bad = [r["id"] for r in rows if not all(math.isfinite(float(r[k])) for k in fields)]

size = min(s[3] for s in shapes.values()) if shapes else min(2 * float(r["radius"]) for r in rows)
worst_wall, top, solid, grains = 0.0, 0.0, [], 0
for r in rows:
    x = (float(r["x"]), float(r["y"]), float(r["z"]))
    if r["shape"] in shapes:
        vol, c, verts, d = shapes[r["shape"]]
        q = tuple(float(r[k]) for k in ("qw", "qx", "qy", "qz"))
        pts = [tuple(x[i] + p[i] for i in range(3)) for p in (rotate(q, tuple(v[i] - c[i] for i in range(3))) for v in verts)]
        grains += 1
    else:
        rad = float(r["radius"])
        vol, d = 4 / 3 * math.pi * rad ** 3, 2 * rad
        pts = [tuple(x[i] + s * rad * (i == a) for i in range(3)) for a in range(3) for s in (-1, 1)]
    depth = max(max(-p[1], abs(p[0]) - half, abs(p[2]) - half) for p in pts)
    worst_wall = max(worst_wall, depth / d)
    top = max(top, max(p[1] for p in pts))
    solid.append((x, vol, d))

ke = [(float(s["time"]), float(s["kinetic_energy"])) for s in stats]
ke_max = max(k for _, k in ke)
deepest = max(float(s["max_overlap"]) for s in stats)
end_depth = float(stats[-1]["max_overlap"])
# packing fraction: the solid volume whose centres lie in the bed's core (a size from the side
# walls and the floor, 1.5 sizes below the top) over the core's volume
lo, hi, inner = size, top - 1.5 * size, half - size
core = sum(v for (p, v, _) in solid if lo <= p[1] <= hi and abs(p[0]) <= inner and abs(p[2]) <= inner)
phi = core / ((2 * inner) ** 2 * (hi - lo)) if hi > lo else float("nan")

print(f"status {summary['status']}, particles {len(rows)} ({grains} grains), removed {summary['removed']}, non-finite {len(bad)}")
print(f"deepest vertex behind a wall: {worst_wall:.2e} of the grain size (<= {max_depth} required)")
print(f"deepest contact (V/A or sphere overlap): {deepest:.3e} m in the run = {deepest / size:.2e} of the grain size; "
      f"{end_depth:.3e} m = {end_depth / size:.2e} at the end (<= {max_depth} required)")
print(f"kinetic energy: peak {ke_max:.3e} J, final {ke[-1][1]:.3e} J = {ke[-1][1] / ke_max:.1e} of the peak at t = {ke[-1][0]} "
      f"(<= {max_ke_ratio:.0e} required)")
print(f"bed top {top * 1e3:.1f} mm; packing fraction of the core {phi:.3f}")
ok = (summary["status"] == "completed" and not bad and summary["removed"] == 0 and worst_wall <= max_depth
      and deepest <= max_depth * size and ke[-1][1] <= max_ke_ratio * ke_max)
print("OK" if ok else "FAILED")
sys.exit(0 if ok else 1)
