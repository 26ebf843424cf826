#!/usr/bin/env python3
"""The hopper example's wall: a bin of radius 0.05 m on a conical bottom at 30 degrees from the
horizontal down to a circular orifice at y = 0, open at the top and at the orifice, 96 segments.
Usage: python3 make_hopper.py [--orifice 0.024] [--top 0.4] [--out hopper.stl]"""
import argparse, math

R_BIN, N = 0.05, 96

def ring(r, y):
    return [(r * math.cos(2 * math.pi * k / N), y, r * math.sin(2 * math.pi * k / N)) for k in range(N)]

def band(lo, hi):
    tris = []
    for k in range(N):
        a, b, c, d = lo[k], lo[(k + 1) % N], hi[(k + 1) % N], hi[k]
        tris += [(a, b, c), (a, c, d)]
    return tris

if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("--orifice", type=float, default=0.024, help="orifice diameter [m]")
    ap.add_argument("--top", type=float, default=0.4, help="height of the bin's rim [m]")
    ap.add_argument("--out", default="hopper.stl")
    a = ap.parse_args()
    r_orifice = 0.5 * a.orifice
    y_cone = (R_BIN - r_orifice) * math.tan(math.radians(30.0))
    tris = band(ring(r_orifice, 0.0), ring(R_BIN, y_cone)) + band(ring(R_BIN, y_cone), ring(R_BIN, a.top))
    with open(a.out, "w") as f:
        f.write("solid hopper\n")
        for t in tris:
            f.write("  facet normal 0 0 0\n    outer loop\n")
            for v in t:
                f.write("      vertex %.9g %.9g %.9g\n" % v)
            f.write("    endloop\n  endfacet\n")
        f.write("endsolid hopper\n")
    print(len(tris), "triangles; orifice %.4f m; the cone meets the bin at y = %.4f m" % (a.orifice, y_cone))
