#!/usr/bin/env python3
"""Initial state of the icosahedra benchmark (bench/icosahedra.sh): n x n x n regular icosahedra
on a cubic lattice whose spacing leaves their bounding spheres `gap` apart, each in a uniformly
random orientation (Shoemake, seeded). Released under gravity in a box of planes that fits the
lattice, they touch within milliseconds and settle as a bed.
Usage: lattice.py [--n 10] [--circumradius 0.002] [--gap 1e-5] [--seed 1] > lattice.csv"""
import argparse
import math
import random

ap = argparse.ArgumentParser()
ap.add_argument("--n", type=int, default=10)
ap.add_argument("--circumradius", type=float, default=0.002)
ap.add_argument("--gap", type=float, default=1e-5)
ap.add_argument("--seed", type=int, default=1)
a = ap.parse_args()
rng = random.Random(a.seed)
h = 2 * a.circumradius + a.gap
print("id,x,y,z,qw,qx,qy,qz")
k = 0
for iy in range(a.n):
    for ix in range(a.n):
        for iz in range(a.n):
            u1, u2, u3 = rng.random(), rng.random(), rng.random()
            s1, s2 = math.sqrt(1 - u1), math.sqrt(u1)
            qx, qy = s1 * math.sin(2 * math.pi * u2), s1 * math.cos(2 * math.pi * u2)
            qz, qw = s2 * math.sin(2 * math.pi * u3), s2 * math.cos(2 * math.pi * u3)
            k += 1
            x, y, z = ((c + 0.5) * h + 0.5 * a.gap for c in (ix, iy, iz))
            print(f"{k},{x:.9g},{y:.9g},{z:.9g},{qw:.12f},{qx:.12f},{qy:.12f},{qz:.12f}")
