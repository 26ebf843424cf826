#!/usr/bin/env python3
"""LIGGGHTS's hopper log (thermo: step time atoms) as a Talus-like stats.csv (time, step,
particles, removed), so that examples/hopper/beverloo.py reads it.
Usage: python3 log_to_stats.py hopper.log > DIR/stats.csv"""
import re, sys
rows = []
for line in open(sys.argv[1]):
    m = re.match(r"^\s+(\d+)\s+([0-9.eE+-]+)\s+(\d+)\s*$", line)
    if m:
        rows.append((int(m.group(1)), float(m.group(2)), int(m.group(3))))
n0 = rows[0][2]
print("time,step,particles,removed")
seen = set()
for step, t, n in rows:
    if step in seen:
        continue
    seen.add(step)
    print("%.6g,%d,%d,%d" % (t, step, n, n0 - n))
