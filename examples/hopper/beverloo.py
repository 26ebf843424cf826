#!/usr/bin/env python3
"""Discharge rate of the hopper example against Beverloo's correlation.

W = C rho_b sqrt(g) (D - k d)^(5/2)   (Beverloo, Leniger & van de Velde 1961), with the usual
constants C = 0.55-0.65 and k = 1.3-1.6 (Nedderman, Statics and Kinematics of Granular
Materials, 1992, ch. 10) and the bulk density rho_b = 0.6 rho of a random packing of spheres.
The rate is the slope of the removed particles' mass against time (stats.csv: particles fall
out of the domain below the orifice) while between 20 % and 70 % of them have left, when the
bed is still well above the orifice (the rate does not depend on the fill height).
Usage: python3 beverloo.py RUN_DIR [--d 0.004] [--rho 2500] [--orifice 0.024]"""
import argparse, csv, math, sys

ap = argparse.ArgumentParser()
ap.add_argument("run")
ap.add_argument("--d", type=float, default=0.004)
ap.add_argument("--rho", type=float, default=2500.0)
ap.add_argument("--orifice", type=float, default=0.024)
a = ap.parse_args()
rows = list(csv.DictReader(open(f"{a.run}/stats.csv")))
t = [float(r["time"]) for r in rows]
removed = [int(r["removed"]) for r in rows]
n0 = int(rows[0]["particles"])
m = a.rho * math.pi / 6 * a.d ** 3
pts = [(ti, ri * m) for ti, ri in zip(t, removed) if 0.2 * n0 <= ri <= 0.7 * n0]
if len(pts) < 3:
    sys.exit(f"only {len(pts)} snapshots while 20-70 % of the {n0} spheres leave: run longer")
mt = sum(p[0] for p in pts) / len(pts)
mm = sum(p[1] for p in pts) / len(pts)
w = sum((p[0] - mt) * (p[1] - mm) for p in pts) / sum((p[0] - mt) ** 2 for p in pts)
g = 9.81
bev = lambda c, k: c * 0.6 * a.rho * math.sqrt(g) * (a.orifice - k * a.d) ** 2.5
lo, mid, hi = bev(0.55, 1.6), bev(0.58, 1.5), bev(0.65, 1.3)
inside = lo <= w <= hi
print(f"discharge_rate_kg_s={w:.4f} beverloo_kg_s={mid:.4f} band_kg_s=[{lo:.4f}, {hi:.4f}] "
      f"ratio={w / mid:.3f} within_band={'yes' if inside else 'no'} snapshots={len(pts)}")
sys.exit(0 if inside else 1)
