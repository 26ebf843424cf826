#!/usr/bin/env python3
"""Side views (x horizontal, y up) of the suspension's bodies at four times, each body a circle of
its volume-equivalent radius shaded by its speed, from postProcessing/talus/bodies.dat; an SVG,
and a PNG when rsvg-convert is installed.
Usage: python3 picture.py CASE_DIR [--png suspension.png]"""
import argparse, csv, math, os, shutil, subprocess


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("case")
    ap.add_argument("--png", default="suspension.png")
    a = ap.parse_args()
    steps = {}
    for line in open(os.path.join(a.case, "postProcessing", "talus", "bodies.dat")):
        if line.startswith("#") or not line.strip():
            continue
        c = [float(x) for x in line.split()]
        steps.setdefault(c[0], []).append(c)
    radius = {int(r["id"]): float(r["radius"]) for r in csv.DictReader(open(os.path.join(a.case, "talus", "final.csv")))}
    times = sorted(steps)
    t_end = times[-1]
    picks = [min(times, key=lambda t: abs(t - f * t_end)) for f in (0.0, 0.25, 0.5, 1.0)]
    scale, pad, w_box, h_box = 5000.0, 30, 0.03, 0.06
    pw, ph = w_box * scale, h_box * scale
    width, height = int(4 * (pw + pad) + pad), int(ph + 2 * pad + 30)
    vmax = max(math.hypot(*b[5:8]) for t in picks for b in steps[t]) or 1.0
    out = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height}" font-family="sans-serif" font-size="13">',
           f'<rect width="{width}" height="{height}" fill="white"/>']
    for k, t in enumerate(picks):
        x0 = pad + k * (pw + pad)
        out.append(f'<rect x="{x0}" y="{pad}" width="{pw}" height="{ph}" fill="#eef4fb" stroke="black"/>')
        out.append(f'<text x="{x0 + pw / 2}" y="{pad + ph + 20}" text-anchor="middle">t = {t:.2f} s</text>')
        for b in sorted(steps[t], key=lambda b: b[4]):
            s = min(math.hypot(*b[5:8]) / vmax, 1.0)
            shade = f"rgb({int(40 + 200 * s)},{int(80 + 60 * (1 - s))},{int(200 - 150 * s)})"
            r = radius.get(int(b[1]), 2e-3) * scale
            out.append(f'<circle cx="{x0 + b[2] * scale:.1f}" cy="{pad + ph - b[3] * scale:.1f}" r="{r:.1f}" '
                       f'fill="{shade}" stroke="black" stroke-width="0.5"/>')
    out.append("</svg>")
    svg = os.path.splitext(a.png)[0] + ".svg"
    with open(svg, "w") as f:
        f.write("\n".join(out))
    if shutil.which("rsvg-convert"):
        subprocess.run(["rsvg-convert", "-o", a.png, svg], check=True)
    print(f"{svg} ({len(picks)} views, speeds up to {vmax:.3f} m/s)")


main()
