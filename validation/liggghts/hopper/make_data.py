#!/usr/bin/env python3
"""hopper.data for LIGGGHTS from the hopper example's initial spheres: the final.csv of a
0-step Talus run (talus run examples/hopper/scene.toml --set simulation.end_time=0 --out DIR).
Usage: python3 make_data.py DIR/final.csv > hopper.data"""
import csv, sys
rows = list(csv.DictReader(open(sys.argv[1])))
print("LIGGGHTS data file: the hopper example's spheres\n")
print("%d atoms\n2 atom types\n" % len(rows))
print("-0.1 0.1 xlo xhi\n-0.05 0.45 ylo yhi\n-0.1 0.1 zlo zhi\n\nAtoms\n")
for r in rows:
    print("%s 1 %.9g 2500 %s %s %s" % (r["id"], 2 * float(r["radius"]), r["x"], r["y"], r["z"]))
