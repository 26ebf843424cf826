#!/usr/bin/env python3
"""Discharge rate of the hopper example against Beverloo's correlation.

W = C rho_b sqrt(g) (D - k d)^(5/2)   (Beverloo, Leniger & van de Velde 1961), with the usual
constants C = 0.55-0.65 and k = 1.3-1.6 (Nedderman, Statics and Kinematics of Granular
Materials, 1992, ch. 10; C = 0.58, k = 1.5 central) and the bulk density rho_b = 0.6 rho of a
random packing of spheres. The rate is the slope of the removed particles' mass against time
(stats.csv: particles fall out of the domain below the orifice) from t = FROM (the flow
established after the plug has gone) while at most 60 % of them have left, so that the bed
stays well above the cone (the rate does not depend on the fill height).
Usage: python3 beverloo.py RUN_DIR [--orifice 0.024] [--from 0.8] [--d 0.004] [--rho 2500] [--json]"""
import argparse, csv, json, math, sys

def rate(run, d, rho, t0):
    rows = list(csv.DictReader(open(f"{run}/stats.csv")))
    n0 = int(rows[0]["particles"])
    m = rho * math.pi / 6 * d ** 3
    pts = [(float(r["time"]), int(r["removed"]) * m) for r in rows
           if float(r["time"]) >= t0 - 1e-9 and int(r["removed"]) <= 0.6 * n0]
    if len(pts) < 5:
        sys.exit(f"{run}: only {len(pts)} snapshots from t = {t0} with at most 60 % of the {n0} spheres gone: run longer")
    mt = sum(p[0] for p in pts) / len(pts)
    mm = sum(p[1] for p in pts) / len(pts)
    sxx = sum((p[0] - mt) ** 2 for p in pts)
    w = sum((p[0] - mt) * (p[1] - mm) for p in pts) / sxx
    # the rate's standard error from the residuals of the straight line
    res = sum((p[1] - mm - w * (p[0] - mt)) ** 2 for p in pts) / (len(pts) - 2)
    return w, math.sqrt(res / sxx), len(pts), (pts[0][0], pts[-1][0])

def beverloo(D, d, rho, c, k):
    return c * 0.6 * rho * math.sqrt(9.81) * (D - k * d) ** 2.5

if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("run")
    ap.add_argument("--d", type=float, default=0.004)
    ap.add_argument("--rho", type=float, default=2500.0)
    ap.add_argument("--orifice", type=float, default=0.024)
    ap.add_argument("--from", dest="t0", type=float, default=0.8)
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args()
    w, se, n, (t0, t1) = rate(a.run, a.d, a.rho, a.t0)
    lo, mid, hi = (beverloo(a.orifice, a.d, a.rho, c, k) for c, k in [(0.55, 1.6), (0.58, 1.5), (0.65, 1.3)])
    inside = lo <= w <= hi
    out = dict(orifice_m=a.orifice, discharge_rate_kg_s=w, rate_se_kg_s=se, beverloo_kg_s=mid,
               band_kg_s=[lo, hi], ratio=w / mid, within_band=inside, window_s=[t0, t1], snapshots=n)
    if a.json:
        print(json.dumps(out))
    else:
        print(f"orifice_m={a.orifice:.4f} discharge_rate_kg_s={w:.4f}±{se:.4f} beverloo_kg_s={mid:.4f} "
              f"band_kg_s=[{lo:.4f}, {hi:.4f}] ratio={w / mid:.3f} within_band={'yes' if inside else 'no'} "
              f"window_s=[{t0:.2f}, {t1:.2f}] snapshots={n}")
    sys.exit(0 if inside else 1)
