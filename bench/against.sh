#!/usr/bin/env bash
# This build against another (e.g. main before a change), in one invocation on one machine: the
# sphere heap's time-stepping loop (examples/repose, 0.3 s of dt = 1e-5), the 1e5-sphere settling
# bed (bench/settle, 200 steps) and the icosahedra bench (its first 0.02 s), one thread. The two builds run
# alternately --repeat times and the fastest run of each counts (the machines are shared and
# noisy); every pair of runs must end in byte-identical final.csv files, or the script stops.
# Prints, per case, both loop times (summary.json wall_seconds) and the ratio this / other.
# Usage: bench/against.sh OTHER_TALUS [--repeat 3] [--out out/against]
#   e.g. git worktree add ../base b5e28b8 && (cd ../base && cargo build --release -p talus)
#        bench/against.sh ../base/target/release/talus
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
[ $# -ge 1 ] || { echo "usage: bench/against.sh OTHER_TALUS [--repeat N] [--out DIR]" >&2; exit 2; }
other=$1; shift
repeat=3; out=out/against
while [ $# -gt 0 ]; do
  case "$1" in
    --repeat) repeat=$2; shift 2 ;; --out) out=$2; shift 2 ;; *) echo "unknown option $1" >&2; exit 2 ;;
  esac
done
[ -x "$other" ] || { echo "$other is not an executable" >&2; exit 2; }
cargo build --release --quiet --manifest-path "$root/Cargo.toml"
this="$root/target/release/talus"
mkdir -p "$out"; out=$(cd "$out" && pwd)
# the 1e5 bed: 100 x 100 x 10 spheres of 25 mm with 1 um gaps, as bench/scaling.sh builds it
side=100; d=0.025; gap=1e-6
box=$(awk -v s=$side -v d=$d -v g=$gap 'BEGIN { printf "%.9g", s * (d + g) + g }')
awk -v s=$side -v d=$d -v g=$gap 'BEGIN { srand(1); print "id,x,y,z"; id = 0
  for (iy = 0; iy < 10; iy++) for (ix = 0; ix < s; ix++) for (iz = 0; iz < s; iz++) {
    id++; printf "%d,%.9g,%.9g,%.9g\n", id, g + (ix + 0.5) * (d + g) + 1e-7 * (rand() - 0.5),
      g + (iy + 0.5) * (d + g), g + (iz + 0.5) * (d + g) + 1e-7 * (rand() - 0.5) } }' > "$out/bed.csv"
# the icosahedra bench's 10 x 10 x 10 lattice, its first 0.02 s (20 000 steps)
python3 "$root/bench/icosahedra/lattice.py" --n 10 > "$out/ico.csv"
ibox=$(awk 'BEGIN { printf "%.9g", 10 * (2 * 0.002 + 1e-5) + 1e-5 }')
case_args() {
  case $1 in
    heap) echo "$root/examples/repose/scene.toml --set simulation.dt=1e-5 --set simulation.end_time=0.3
      --set interactions.default.friction=0.3 --set particles.heap.file=heap_s1.csv --set output.vtk=false
      --set output.every=0.3" ;;
    bed) echo "$root/bench/settle/scene.toml --set particles.bed.file=$out/bed.csv --set simulation.end_time=0.002
      --set output.every=0.002 --set walls.xmax.point=[$box,0.0,0.0] --set walls.zmax.point=[0.0,0.0,$box]" ;;
    ico) echo "$root/bench/icosahedra/scene.toml --set particles.bed.file=$out/ico.csv --set simulation.end_time=0.02
      --set output.every=0.02 --set walls.xmax.point=[$ibox,0.0,0.0] --set walls.zmax.point=[0.0,0.0,$ibox]" ;;
  esac
}
wall() { sed -nE 's/.*"wall_seconds": ([0-9.eE+-]+).*/\1/p' "$1/summary.json" | head -1; }
echo "== $(date -u +%FT%TZ) this: $(git -C "$root" rev-parse --short HEAD), other: $other"
printf "%-5s %12s %12s %8s\n" case "this_s" "other_s" "ratio"
for c in heap bed ico; do
  : > "$out/$c.this"; : > "$out/$c.other"
  for r in $(seq "$repeat"); do
    for who in this other; do
      bin=$this; [ $who = other ] && bin=$other
      # shellcheck disable=SC2046
      "$bin" run $(case_args $c) --out "$out/${c}_$who" --quiet --threads 1
      wall "$out/${c}_$who" >> "$out/$c.$who"
    done
    cmp -s "$out/${c}_this/final.csv" "$out/${c}_other/final.csv" ||
      { echo "$c: final.csv differs between the two builds" >&2; exit 1; }
  done
  a=$(sort -g "$out/$c.this" | head -1); b=$(sort -g "$out/$c.other" | head -1)
  awk -v c=$c -v a="$a" -v b="$b" 'BEGIN { printf "%-5s %12.3f %12.3f %8.3f\n", c, a, b, a / b }'
done | tee "$out/result.txt"
