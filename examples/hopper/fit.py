#!/usr/bin/env python3
"""Fits Beverloo's correlation to the hopper sweep's rates (rates.jsonl from sweep.sh, one
beverloo.py --json line per orifice): W^(2/5) = alpha D - beta by least squares gives
k = beta / (alpha d) and C = alpha^(5/2) / (rho_b sqrt g); with k fixed at 1.5 the exponent n of
W = A (D - k d)^n from log W against log(D - k d). Draws the rates, Beverloo's band
(C = 0.55-0.65, k = 1.3-1.6) and its central curve (C = 0.58, k = 1.5) as an SVG.
Usage: python3 fit.py rates.jsonl [--svg beverloo.svg] [--d 0.004] [--rho 2500]"""
import argparse, json, math

def line(xs, ys):
    mx, my = sum(xs) / len(xs), sum(ys) / len(ys)
    sxx = sum((x - mx) ** 2 for x in xs)
    b = sum((x - mx) * (y - my) for x, y in zip(xs, ys)) / sxx
    return b, my - b * mx

def bev(D, d, rho, c, k):
    return c * 0.6 * rho * math.sqrt(9.81) * max(D - k * d, 0.0) ** 2.5

def nice(x):
    """A round tick step for an axis up to x (1, 2 or 5 times a power of ten, about 5 ticks)."""
    e = 10 ** math.floor(math.log10(x / 5))
    return next(m * e for m in (1, 2, 5, 10) if x / (m * e) <= 6)

def svg(path, pts, d, rho, fit):
    w, h, m = 640, 460, 64
    dmax = max(p[0] for p in pts) * 1.1
    wmax = max(max(p[1] for p in pts), bev(dmax, d, rho, 0.65, 1.3)) * 1.05
    X = lambda D: m + (w - 2 * m) * D / dmax
    Y = lambda W: h - m - (h - 2 * m) * W / wmax
    Ds = [dmax * i / 200 for i in range(201)]
    curve = lambda c, k: " ".join(f"{X(D):.1f},{Y(bev(D, d, rho, c, k)):.1f}" for D in Ds)
    lo = [(X(D), Y(bev(D, d, rho, 0.55, 1.6))) for D in Ds]
    hi = [(X(D), Y(bev(D, d, rho, 0.65, 1.3))) for D in Ds]
    poly = " ".join(f"{x:.1f},{y:.1f}" for x, y in lo + hi[::-1])
    c_fit, k_fit = fit
    s = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" font-family="sans-serif" font-size="13">',
         f'<rect width="{w}" height="{h}" fill="white"/>',
         f'<polygon points="{poly}" fill="#cfe3f7" stroke="none"/>',
         f'<polyline points="{curve(0.58, 1.5)}" fill="none" stroke="#2166ac" stroke-width="1.5"/>',
         f'<polyline points="{curve(c_fit, k_fit)}" fill="none" stroke="#b2182b" stroke-width="1.2" stroke-dasharray="6,4"/>',
         f'<line x1="{m}" y1="{h - m}" x2="{w - m}" y2="{h - m}" stroke="black"/>',
         f'<line x1="{m}" y1="{m}" x2="{m}" y2="{h - m}" stroke="black"/>']
    step = nice(1e3 * dmax) * 1e-3
    k = 0
    while k * step <= dmax:
        s.append(f'<text x="{X(k * step):.1f}" y="{h - m + 18}" text-anchor="middle">{1e3 * k * step:.0f}</text>')
        k += 1
    step = nice(wmax)
    k = 0
    while k * step <= wmax:
        s.append(f'<text x="{m - 6}" y="{Y(k * step) + 4:.1f}" text-anchor="end">{k * step:.2g}</text>')
        s.append(f'<line x1="{m - 3}" y1="{Y(k * step):.1f}" x2="{m}" y2="{Y(k * step):.1f}" stroke="black"/>')
        k += 1
    s.append(f'<text x="{w / 2}" y="{h - 20}" text-anchor="middle">orifice diameter D [mm] (spheres of d = {1e3 * d:.0f} mm)</text>')
    s.append(f'<text x="18" y="{h / 2}" text-anchor="middle" transform="rotate(-90 18 {h / 2})">discharge rate W [kg/s]</text>')
    s.append(f'<text x="{m + 10}" y="{m - 34}">dots: Talus; blue: Beverloo C = 0.58, k = 1.5, band C = 0.55-0.65, k = 1.3-1.6</text>')
    s.append(f'<text x="{m + 10}" y="{m - 16}" fill="#b2182b">dashed: Beverloo fitted to the dots, C = {c_fit:.3f}, k = {k_fit:.2f}</text>')
    for D, W, se in pts:
        s.append(f'<circle cx="{X(D):.1f}" cy="{Y(W):.1f}" r="4.5" fill="#b2182b"/>')
    s.append("</svg>")
    open(path, "w").write("\n".join(s) + "\n")

if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("rates")
    ap.add_argument("--svg")
    ap.add_argument("--d", type=float, default=0.004)
    ap.add_argument("--rho", type=float, default=2500.0)
    a = ap.parse_args()
    rows = [json.loads(l) for l in open(a.rates) if l.strip()]
    pts = sorted((r["orifice_m"], r["discharge_rate_kg_s"], r["rate_se_kg_s"]) for r in rows)
    print("D_mm  D/d   W_kg_s   W/Beverloo  within_band")
    for r in sorted(rows, key=lambda r: r["orifice_m"]):
        print(f"{1e3 * r['orifice_m']:5.1f} {r['orifice_m'] / a.d:4.1f}  {r['discharge_rate_kg_s']:.4f}   "
              f"{r['ratio']:.3f}       {'yes' if r['within_band'] else 'no'}")
    alpha, c0 = line([p[0] for p in pts], [p[1] ** 0.4 for p in pts])
    k = -c0 / (alpha * a.d)
    C = alpha ** 2.5 / (0.6 * a.rho * math.sqrt(9.81))
    n, _ = line([math.log(p[0] - 1.5 * a.d) for p in pts], [math.log(p[1]) for p in pts])
    inside = all(r["within_band"] for r in rows)
    print(f"fit: C={C:.3f} k={k:.2f} exponent_with_k_1.5={n:.2f} all_within_band={'yes' if inside else 'no'}")
    if a.svg:
        svg(a.svg, pts, a.d, a.rho, (C, k))
        print("picture:", a.svg)
