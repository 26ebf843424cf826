#!/usr/bin/env python3
"""The settling sphere of ten Cate et al. (2002) against the experiment: reads pimpleTalusFoam's
postProcessing/talus/bodies.dat, prints the peak settling velocity, the time of the peak and, for
E4, the RMS error of v(t) over 0.1-1.0 s against the digitised experimental curve
(ten_cate_E4.dat), both relative to the experiment's peak (0.123 m/s). For E1-E3 it prints the
peak against the paper's terminal velocity u_inf (an unbounded value: the box's walls slow the
sphere a little). Draws v(t) with the experiment as an SVG, and as a PNG when rsvg-convert is
installed. Also checks the body's momentum balance: m dv/dt against gravity, buoyancy and the
fluid force (the contact force is zero until the sphere reaches the bottom), per step relative
to g.
Usage: python3 compare.py bodies.dat [--fluid E4] [--png velocity.png] [--json]"""
import argparse, json, math, os, shutil, subprocess

HERE = os.path.dirname(os.path.abspath(__file__))
U_INF = {"E1": 0.038, "E2": 0.060, "E3": 0.091, "E4": 0.128}
D, RHO_P, G = 0.015, 1120.0, 9.81


def read_bodies(path):
    t, y, v, fy = [], [], [], []
    for line in open(path):
        if line.startswith("#") or not line.strip():
            continue
        c = [float(x) for x in line.split()]
        t.append(c[0])
        y.append(c[3])
        v.append(c[6])
        fy.append(c[12])
    return t, y, v, fy


def read_experiment():
    t, v = [], []
    for line in open(os.path.join(HERE, "ten_cate_E4.dat")):
        if line.startswith("#") or not line.strip():
            continue
        a, b = line.split()
        t.append(float(a))
        v.append(float(b) / 100.0)
    return t, v


def interp(ts, vs, x):
    if x <= ts[0]:
        return vs[0]
    for k in range(1, len(ts)):
        if x <= ts[k]:
            w = (x - ts[k - 1]) / (ts[k] - ts[k - 1])
            return vs[k - 1] + w * (vs[k] - vs[k - 1])
    return vs[-1]


def svg(path, sim, exp, title):
    w, h, m = 640, 440, 64
    tmax = max(sim[0][-1], exp[0][-1] if exp else 0) * 1.02
    vmax = max(max(-v for v in sim[1]), max((-v for v in exp[1]), default=0) if exp else 0) * 1.1
    X = lambda t: m + (w - 2 * m) * t / tmax
    Y = lambda v: m + (h - 2 * m) * (-v) / vmax
    out = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" font-family="sans-serif" font-size="13">',
           f'<rect width="{w}" height="{h}" fill="white"/>',
           f'<text x="{w / 2}" y="24" text-anchor="middle" font-size="15">{title}</text>']
    tstep = 0.2 if tmax <= 2.0 else 0.5
    for k in range(0, int(tmax / tstep) + 1):
        t = k * tstep
        out.append(f'<line x1="{X(t):.1f}" y1="{h - m}" x2="{X(t):.1f}" y2="{h - m + 5}" stroke="black"/>')
        out.append(f'<text x="{X(t):.1f}" y="{h - m + 20}" text-anchor="middle">{t:.1f}</text>')
    step = 0.02 if vmax > 0.06 else 0.01
    k = 0
    while k * step <= vmax:
        v = -k * step
        out.append(f'<line x1="{m - 5}" y1="{Y(v):.1f}" x2="{w - m}" y2="{Y(v):.1f}" stroke="#ddd"/>')
        out.append(f'<text x="{m - 8}" y="{Y(v) + 4:.1f}" text-anchor="end">{k * step:.2f}</text>')
        k += 1
    out.append(f'<line x1="{m}" y1="{h - m}" x2="{w - m}" y2="{h - m}" stroke="black"/>')
    out.append(f'<line x1="{m}" y1="{m}" x2="{m}" y2="{h - m}" stroke="black"/>')
    out.append(f'<text x="{w / 2}" y="{h - 18}" text-anchor="middle">t [s]</text>')
    out.append(f'<text x="18" y="{h / 2}" text-anchor="middle" transform="rotate(-90 18 {h / 2})">settling velocity [m/s]</text>')
    pts = " ".join(f"{X(t):.1f},{Y(v):.1f}" for t, v in zip(*sim))
    out.append(f'<polyline points="{pts}" fill="none" stroke="#1f5fa8" stroke-width="2"/>')
    if exp:
        for t, v in zip(*exp):
            out.append(f'<circle cx="{X(t):.1f}" cy="{Y(v):.1f}" r="3.2" fill="none" stroke="#c0392b" stroke-width="1.5"/>')
    out.append(f'<line x1="{w - m - 190}" y1="{m + 14}" x2="{w - m - 160}" y2="{m + 14}" stroke="#1f5fa8" stroke-width="2"/>')
    out.append(f'<text x="{w - m - 152}" y="{m + 18}">Talus + OpenFOAM</text>')
    if exp:
        out.append(f'<circle cx="{w - m - 175}" cy="{m + 34}" r="3.2" fill="none" stroke="#c0392b" stroke-width="1.5"/>')
        out.append(f'<text x="{w - m - 152}" y="{m + 38}">experiment (ten Cate 2002)</text>')
    out.append("</svg>")
    with open(path, "w") as f:
        f.write("\n".join(out))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("bodies")
    ap.add_argument("--fluid", default="E4", choices=sorted(U_INF))
    ap.add_argument("--png")
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args()
    t, y, v, fy = read_bodies(a.bodies)
    # until the sphere nears the bottom (its centre within 0.6 d of it)
    k_end = next((k for k, yy in enumerate(y) if yy < 0.6 * D), len(t))
    tv = t[:k_end]
    vv = v[:k_end]
    kp = min(range(len(vv)), key=lambda k: vv[k])
    peak, t_peak = -vv[kp], tv[kp]
    res = {"fluid": a.fluid, "peak_velocity": peak, "t_peak": t_peak, "steps": len(t)}
    # momentum balance: m dv/dt = -m g + F_fluid_y (+ contact, 0 in free fall), the fluid's
    # load with the buoyancy rho_f V g in it
    vol = math.pi / 6 * D ** 3
    m = RHO_P * vol
    worst = 0.0
    for k in range(1, k_end):
        a_fd = (v[k] - v[k - 1]) / (t[k] - t[k - 1])
        # the loads of step k act from t[k-1] to t[k]; gravity in the DEM is m g
        rhs = (-m * G + fy[k]) / m
        worst = max(worst, abs(a_fd - rhs) / G)
    res["momentum_balance_worst_over_g"] = worst
    exp = None
    if a.fluid == "E4":
        exp = read_experiment()
        ref_peak = -min(exp[1])
        window = [(te, ve) for te, ve in zip(*exp) if 0.1 <= te <= 1.0]
        err = [interp(tv, vv, te) - ve for te, ve in window]
        rms = math.sqrt(sum(e * e for e in err) / len(err))
        res.update({"experiment_peak": ref_peak, "peak_error": peak / ref_peak - 1.0,
                    "rms_error_0.1_1.0": rms / ref_peak})
    else:
        res.update({"u_inf": U_INF[a.fluid], "peak_over_u_inf": peak / U_INF[a.fluid]})
    if a.png:
        sv = os.path.splitext(a.png)[0] + ".svg"
        svg(sv, (tv, vv), exp, f"ten Cate et al. (2002) {a.fluid}: settling sphere")
        res["svg"] = sv
        if shutil.which("rsvg-convert"):
            subprocess.run(["rsvg-convert", "-o", a.png, sv], check=True)
            res["png"] = a.png
    if a.json:
        print(json.dumps(res))
    else:
        print(" ".join(f"{k}={v:.4g}" if isinstance(v, float) else f"{k}={v}" for k, v in res.items()))


main()
