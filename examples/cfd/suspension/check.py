#!/usr/bin/env python3
"""Checks the suspension run: every body still there and inside the tank (final.csv), and the
bodies' momentum balance summed over them, m dv/dt = F_fluid - m g (the fluid's load with the
buoyancy in it; contacts between bodies cancel in the sum), at every step while no body can
touch a wall (its centre farther than its circumradius from each), relative to the bodies'
total weight. Also prints the mean settling velocity at the end of the free phase and how far
the bodies got.
Usage: python3 check.py CASE_DIR [--json]"""
import csv, json, math, os, sys

BOX = (0.03, 0.06, 0.03)
R_CIRC = 2.5e-3
G = 9.81


def main():
    case = sys.argv[1]
    rows = list(csv.DictReader(open(os.path.join(case, "talus", "final.csv"))))
    n = len(rows)
    inside = all(
        R_CIRC * 0.5 <= float(r[a]) <= BOX[k] - R_CIRC * 0.5 for r in rows for k, a in enumerate("xyz")
    )
    finite = all(math.isfinite(float(r[a])) for r in rows for a in ("x", "y", "z", "vx", "vy", "vz"))
    mass = {int(r["id"]): 2500.0 * 4.0 / 3.0 * math.pi * float(r["radius"]) ** 3 for r in rows}
    # bodies.dat: per step, one row per body
    steps = {}
    for line in open(os.path.join(case, "postProcessing", "talus", "bodies.dat")):
        if line.startswith("#") or not line.strip():
            continue
        c = line.split()
        steps.setdefault(float(c[0]), []).append([float(x) for x in c[1:]])
    times = sorted(steps)
    weight = sum(mass.values()) * G
    worst, free_steps, v_free = 0.0, 0, 0.0
    for k in range(1, len(times)):
        t0, t1 = times[k - 1], times[k]
        now = {int(b[0]): b for b in steps[t1]}
        before = {int(b[0]): b for b in steps[t0]}
        clear = all(
            R_CIRC < b[1 + a] < BOX[a] - R_CIRC for b in list(now.values()) + list(before.values()) for a in range(3)
        )
        if not clear:
            break
        lhs = [0.0, 0.0, 0.0]
        rhs = [0.0, 0.0, 0.0]
        for i, b in now.items():
            m = mass[i]
            for a in range(3):
                lhs[a] += m * (b[4 + a] - before[i][4 + a]) / (t1 - t0)
                rhs[a] += b[10 + a] - (m * G if a == 1 else 0.0)
        worst = max(worst, max(abs(lhs[a] - rhs[a]) for a in range(3)) / weight)
        free_steps += 1
        v_free = -sum(b[5] for b in now.values()) / len(now)
    res = {
        "bodies": n,
        "all_inside_and_finite": inside and finite,
        "free_settling_steps": free_steps,
        "momentum_balance_worst_over_weight": worst,
        "mean_settling_velocity_end_of_free_phase": v_free,
        "lowest_centre": min(float(r["y"]) for r in rows),
        "end_time": times[-1],
    }
    ok = n == 100 and inside and finite and worst < 0.01 and free_steps > 10
    res["ok"] = ok
    if "--json" in sys.argv:
        print(json.dumps(res))
    else:
        print(" ".join(f"{k}={v:.4g}" if isinstance(v, float) else f"{k}={v}" for k, v in res.items()))
    sys.exit(0 if ok else 1)


main()
