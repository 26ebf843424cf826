#!/usr/bin/env python3
"""The rotating-drum example's inputs: drum.stl (a closed cylinder of radius 0.1 m and length
0.012 m about the z axis, 120 segments, end caps included), and the initial spheres, a jittered
cubic lattice filling the drum up to 0.35 R above its axis (about half once settled) (drum.csv for Talus, drum.data for LIGGGHTS),
and the icosahedra of the same volume (drum_icos.csv: a randomly turned cubic lattice of their
circumscribed spheres filling the whole drum, 0.43 of it once settled).
Usage: python3 make_drum.py [--seed 1]"""
import argparse, math, random

R, L, N = 0.1, 0.012, 120
D = 0.003

def drum_stl(path):
    ring = [(R * math.cos(2 * math.pi * k / N), R * math.sin(2 * math.pi * k / N)) for k in range(N)]
    tris = []
    for k in range(N):
        (x0, y0), (x1, y1) = ring[k], ring[(k + 1) % N]
        a, b, c, d = (x0, y0, 0.0), (x1, y1, 0.0), (x1, y1, L), (x0, y0, L)
        tris += [(a, b, c), (a, c, d)]          # the mantle
        tris += [((0.0, 0.0, 0.0), b, a)]        # the cap at z = 0
        tris += [((0.0, 0.0, L), d, c)]          # the cap at z = L
    with open(path, "w") as f:
        f.write("solid drum\n")
        for t in tris:
            f.write("  facet normal 0 0 0\n    outer loop\n")
            for v in t:
                f.write("      vertex %.9g %.9g %.9g\n" % v)
            f.write("    endloop\n  endfacet\n")
        f.write("endsolid drum\n")

def spheres(seed):
    rng = random.Random(seed)
    s = 1.03 * D
    out = []
    nz = int((L - D) / s) + 1
    z0 = 0.5 * (L - (nz - 1) * s)
    j = 0
    while True:
        y = -R + 0.6 * D + j * s
        if y > 0.35 * R:
            break
        half = math.sqrt(max(0.0, (R - 0.6 * D) ** 2 - y * y))
        i = 0
        while -half + i * s <= half:
            x = -half + i * s
            for k in range(nz):
                out.append((x + 1e-5 * (rng.random() - 0.5), y, z0 + k * s + 1e-5 * (rng.random() - 0.5)))
            i += 1
        j += 1
    return out

def icosahedron_scale():
    """The circumradius (in mm: shapes/icosahedron.stl has circumradius 1 mm, so this is its
    scale) of the regular icosahedron of the sphere's volume, pi D^3 / 6."""
    # V = 5 (3 + sqrt 5) a^3 / 12 with edge a = r / sin(2 pi / 5)
    per_r3 = 5.0 * (3.0 + math.sqrt(5.0)) / 12.0 / math.sin(2.0 * math.pi / 5.0) ** 3
    return 1e3 * (math.pi * D ** 3 / 6.0 / per_r3) ** (1.0 / 3.0)

def icosahedra(seed):
    rng = random.Random(seed)
    rc = 1e-3 * icosahedron_scale()
    s = 1.03 * 2.0 * rc
    out = []
    nz = int((L - 2.0 * rc) / s) + 1
    z0 = 0.5 * (L - (nz - 1) * s)
    reach = R - 1.1 * rc
    j = 0
    while True:
        y = -reach + j * s
        if y > reach:
            break
        half = math.sqrt(max(0.0, reach * reach - y * y))
        i = 0
        while -half + i * s <= half:
            for k in range(nz):
                # a uniformly random rotation: a normalised 4-vector of Gaussians
                q = [rng.gauss(0.0, 1.0) for _ in range(4)]
                n = math.sqrt(sum(c * c for c in q))
                out.append((-half + i * s, y, z0 + k * s) + tuple(c / n for c in q))
            i += 1
        j += 1
    return out

if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("--seed", type=int, default=1)
    seed = ap.parse_args().seed
    drum_stl("drum.stl")
    pts = spheres(seed)
    with open("drum.csv", "w") as f:
        f.write("id,x,y,z\n")
        for n, p in enumerate(pts, 1):
            f.write("%d,%.9g,%.9g,%.9g\n" % ((n,) + p))
    with open("drum.data", "w") as f:
        f.write("LIGGGHTS data file: the drum example's spheres\n\n%d atoms\n2 atom types\n\n" % len(pts))
        f.write("-0.11 0.11 xlo xhi\n-0.11 0.11 ylo yhi\n-0.002 0.014 zlo zhi\n\nAtoms\n\n")
        rho = 2500.0
        for n, p in enumerate(pts, 1):
            f.write("%d 1 %.9g %.9g %.9g %.9g %.9g\n" % ((n, D, rho) + p))
    print(len(pts), "spheres")
    icos = icosahedra(seed)
    with open("drum_icos.csv", "w") as f:
        f.write("id,x,y,z,qw,qx,qy,qz\n")
        for n, p in enumerate(icos, 1):
            f.write("%d,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g\n" % ((n,) + p))
    print(len(icos), "icosahedra of scale %.6f (circumradius in mm)" % icosahedron_scale())
