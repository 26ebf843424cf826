#!/usr/bin/env python3
"""The hopper example's wall: hopper.stl, a bin of radius 0.05 m (y from 0.02 m to 0.25 m) on a
conical bottom at 30 degrees from the horizontal down to a circular orifice of diameter 24 mm
at y = 0, open at the top and at the orifice, 96 segments. Usage: python3 make_hopper.py"""
import math

R_BIN, R_ORIFICE, TOP, N = 0.05, 0.012, 0.25, 96
Y_CONE = (R_BIN - R_ORIFICE) * math.tan(math.radians(30.0))

def ring(r, y):
    return [(r * math.cos(2 * math.pi * k / N), y, r * math.sin(2 * math.pi * k / N)) for k in range(N)]

def band(lo, hi):
    tris = []
    for k in range(N):
        a, b, c, d = lo[k], lo[(k + 1) % N], hi[(k + 1) % N], hi[k]
        tris += [(a, b, c), (a, c, d)]
    return tris

tris = band(ring(R_ORIFICE, 0.0), ring(R_BIN, Y_CONE)) + band(ring(R_BIN, Y_CONE), ring(R_BIN, TOP))
with open("hopper.stl", "w") as f:
    f.write("solid hopper\n")
    for t in tris:
        f.write("  facet normal 0 0 0\n    outer loop\n")
        for v in t:
            f.write("      vertex %.9g %.9g %.9g\n" % v)
        f.write("    endloop\n  endfacet\n")
    f.write("endsolid hopper\n")
print(len(tris), "triangles; the cone meets the bin at y = %.4f m" % Y_CONE)
