#!/usr/bin/env python3
"""A UV sphere as binary STL (float32), as CAD tools export one: NU segments, NV rings, radius R.

Usage: bench/uv_sphere.py NU NV R OUT.stl   (2 NU (NV - 1) triangles; 1000 501 gives 1e6)
Then e.g. `time target/release/talus overlap plane:0,0,1,0 OUT.stl --scale 0.001`: the load
cost of a large mesh shape (repair, self-crossing check, convexity to float32 precision)."""
import struct, math, sys
nu, nv, r, out = int(sys.argv[1]), int(sys.argv[2]), float(sys.argv[3]), sys.argv[4]
def p(i, j):
    th = math.pi * j / nv; ph = 2 * math.pi * (i % nu) / nu
    return (r*math.sin(th)*math.cos(ph), r*math.sin(th)*math.sin(ph), r*math.cos(th))
tris = []
for i in range(nu):
    tris.append((p(0,0), p(i,1), p(i+1,1)))
    tris.append((p(0,nv), p(i+1,nv-1), p(i,nv-1)))
    for j in range(1, nv-1):
        tris.append((p(i,j), p(i,j+1), p(i+1,j+1)))
        tris.append((p(i,j), p(i+1,j+1), p(i+1,j)))
with open(out, 'wb') as f:
    f.write(b'\0'*80); f.write(struct.pack('<I', len(tris)))
    for t in tris:
        f.write(struct.pack('<3f', 0, 0, 0))
        for v in t: f.write(struct.pack('<3f', *v))
        f.write(b'\0\0')
print(len(tris))
