#!/usr/bin/env python3
"""Rough base for the icosahedra heap (heap.toml): fixed icosahedra on a hexagonal grid inside a
disc, centres in the plane y = 0, uniformly random orientations (Shoemake), seeded.
Usage: make_base.py [--radius 0.055] [--spacing 0.01] [--seed 1] > base.csv"""
import argparse
import math
import random

ap = argparse.ArgumentParser()
ap.add_argument("--radius", type=float, default=0.055)
ap.add_argument("--spacing", type=float, default=0.01)
ap.add_argument("--seed", type=int, default=1)
a = ap.parse_args()
rng = random.Random(a.seed)
print("id,x,y,z,qw,qx,qy,qz,fixed")
n = int(a.radius / a.spacing) + 1
k = 0
for row in range(-2 * n, 2 * n + 1):
    z = row * a.spacing * math.sqrt(3) / 2
    for col in range(-2 * n, 2 * n + 1):
        x = (col + 0.5 * (row % 2)) * a.spacing
        if x * x + z * z > a.radius * a.radius:
            continue
        u1, u2, u3 = rng.random(), rng.random(), rng.random()
        q = (math.sqrt(1 - u1) * math.sin(2 * math.pi * u2), math.sqrt(1 - u1) * math.cos(2 * math.pi * u2),
             math.sqrt(u1) * math.sin(2 * math.pi * u3), math.sqrt(u1) * math.cos(2 * math.pi * u3))
        k += 1
        print(f"{k},{x:.9g},0,{z:.9g},{q[3]:.12f},{q[0]:.12f},{q[1]:.12f},{q[2]:.12f},1")
