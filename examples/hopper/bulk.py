#!/usr/bin/env python3
"""The settled bed's solid fraction, which Beverloo's rho_b = phi rho needs: the spheres whose
centres lie in a cylinder about the bin's axis (radius 0.04 m, clear of the wall's ordered layer)
between y = 0.035 m (above the cone) and two diameters below the bed's top, their volume over
the cylinder's (the count of centres is an unbiased estimate in a uniform bed).
Usage: python3 bulk.py RUN_DIR [--radius 0.04] [--bottom 0.035]"""
import argparse, csv, math

ap = argparse.ArgumentParser()
ap.add_argument("run")
ap.add_argument("--radius", type=float, default=0.04)
ap.add_argument("--bottom", type=float, default=0.035)
a = ap.parse_args()
rows = list(csv.DictReader(open(f"{a.run}/final.csv")))
pts = [(float(r["x"]), float(r["y"]), float(r["z"]), float(r["radius"])) for r in rows]
d = 2.0 * max(p[3] for p in pts)
top = sorted(p[1] for p in pts)[-50] - 2.0 * d
inside = [p for p in pts if math.hypot(p[0], p[2]) < a.radius and a.bottom < p[1] < top]
vol = sum(4.0 / 3.0 * math.pi * p[3] ** 3 for p in inside)
phi = vol / (math.pi * a.radius ** 2 * (top - a.bottom))
print(f"solid_fraction={phi:.4f} spheres={len(inside)} region_y=[{a.bottom:.3f}, {top:.3f}] radius={a.radius}")
