#!/usr/bin/env bash
# What wall meshes cost against planes, one thread, in one invocation on one machine (the runs
# alternate --repeat times and the fastest of each counts; the machines are shared and noisy):
#   heap:  the sphere heap (examples/repose, 0.3 s of dt = 1e-5) on a floor 1 mm below its base,
#          a plane against a mesh of 2 triangles per square of 4 particle diameters (242 triangles);
#   bed:   a settling bed of 10 240 spheres (bench/settle, 32 x 32 x 10, 200 steps) whose floor is
#          a plane against a flat mesh of 100 352 triangles (3.6 mm, 1/7 of a diameter).
# Prints each case's loop times (summary.json wall_seconds) and the ratio mesh / plane.
# Usage: bench/mesh_walls.sh [--repeat 3] [--out out/mesh_walls]
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
repeat=3; out=out/mesh_walls
while [ $# -gt 0 ]; do
  case "$1" in
    --repeat) repeat=$2; shift 2 ;; --out) out=$2; shift 2 ;; *) echo "unknown option $1" >&2; exit 2 ;;
  esac
done
cargo build --release --quiet --manifest-path "$root/Cargo.toml"
talus="$root/target/release/talus"
mkdir -p "$out"; out=$(cd "$out" && pwd)
# a flat square floor at height y of n x n cells over [lo, hi]^2 (x, z), two triangles each
floor() { python3 - "$@" <<'EOF'
import struct, sys
path, lo, hi, n, y = sys.argv[1], float(sys.argv[2]), float(sys.argv[3]), int(sys.argv[4]), float(sys.argv[5])
h = (hi - lo) / n
with open(path, "wb") as f:
    f.write(b"\0" * 80 + struct.pack("<I", 2 * n * n))
    for i in range(n):
        for k in range(n):
            a, b = (lo + i * h, lo + k * h), (lo + (i + 1) * h, lo + (k + 1) * h)
            for t in [((a[0], a[1]), (a[0], b[1]), (b[0], b[1])), ((a[0], a[1]), (b[0], b[1]), (b[0], a[1]))]:
                f.write(struct.pack("<3f", 0, 1, 0))
                for (x, z) in t:
                    f.write(struct.pack("<3f", x, y, z))
                f.write(b"\0\0")
EOF
}
floor "$out/heap_floor.stl" -0.55 0.55 11 -0.001
floor "$out/bed_floor.stl" 0 0.8 224 0
# the heap with each floor
cp "$root"/examples/repose/heap_s1.csv "$out/"
for kind in plane mesh; do
  { sed -e "s|^file = \"heap_s1.csv\".*|file = \"$out/heap_s1.csv\"|" "$root/examples/repose/scene.toml"
    echo "[walls.floor]"
    if [ $kind = plane ]; then echo 'kind = "plane"'; echo 'point = [0.0, -0.001, 0.0]'; echo 'normal = [0.0, 1.0, 0.0]'
    else echo 'kind = "mesh"'; echo "file = \"$out/heap_floor.stl\""; fi
    echo 'material = "grain"'; } > "$out/heap_$kind.toml"
done
# the 1e4 bed: 32 x 32 x 10 spheres of 25 mm with 1 um gaps, as bench/scaling.sh builds them
side=32; d=0.025; gap=1e-6
box=$(awk -v s=$side -v d=$d -v g=$gap 'BEGIN { printf "%.9g", s * (d + g) + g }')
awk -v s=$side -v d=$d -v g=$gap 'BEGIN { srand(1); print "id,x,y,z"; id = 0
  for (iy = 0; iy < 10; iy++) for (ix = 0; ix < s; ix++) for (iz = 0; iz < s; iz++) {
    id++; printf "%d,%.9g,%.9g,%.9g\n", id, g + (ix + 0.5) * (d + g) + 1e-7 * (rand() - 0.5),
      g + (iy + 0.5) * (d + g), g + (iz + 0.5) * (d + g) + 1e-7 * (rand() - 0.5) } }' > "$out/bed.csv"
awk '/^\[walls.floor\]/ { skip = 1; next } /^\[/ { skip = 0 } !skip' "$root/bench/settle/scene.toml" |
  sed -e "s|^file = \"lattice.csv\"|file = \"$out/bed.csv\"|" > "$out/bed_walls.toml"
{ cat "$out/bed_walls.toml"; printf '[walls.floor]\nkind = "plane"\npoint = [0.0, 0.0, 0.0]\nnormal = [0.0, 1.0, 0.0]\nmaterial = "grain"\n'; } > "$out/bed_plane.toml"
{ cat "$out/bed_walls.toml"; printf '[walls.floor]\nkind = "mesh"\nfile = "%s"\nmaterial = "grain"\n' "$out/bed_floor.stl"; } > "$out/bed_mesh.toml"
args() {
  case $1 in
    heap) echo "--set simulation.dt=1e-5 --set simulation.end_time=0.3 --set output.vtk=false --set output.every=0.3" ;;
    bed) echo "--set simulation.end_time=0.002 --set output.every=0.002 --set output.vtk=false
      --set walls.xmax.point=[$box,0.0,0.0] --set walls.zmax.point=[0.0,0.0,$box]" ;;
  esac
}
wall() { sed -nE 's/.*"wall_seconds": ([0-9.eE+-]+).*/\1/p' "$1/summary.json" | head -1; }
echo "== $(date -u +%FT%TZ) $(git -C "$root" rev-parse --short HEAD)"
printf "%-5s %12s %12s %8s\n" case plane_s mesh_s ratio
for c in heap bed; do
  : > "$out/$c.plane"; : > "$out/$c.mesh"
  for r in $(seq "$repeat"); do
    for kind in plane mesh; do
      # shellcheck disable=SC2046
      "$talus" run "$out/${c}_$kind.toml" $(args $c) --out "$out/run_${c}_$kind" --quiet --threads 1
      wall "$out/run_${c}_$kind" >> "$out/$c.$kind"
    done
  done
  p=$(sort -g "$out/$c.plane" | head -1); m=$(sort -g "$out/$c.mesh" | head -1)
  printf "%-5s %12.3f %12.3f %8.3f\n" "$c" "$p" "$m" "$(awk -v a="$m" -v b="$p" 'BEGIN { print a / b }')"
done
