#!/usr/bin/env bash
# Bit-identity check for refactors: md5 of final.csv for the repose heap (0.3 s, 1 and 2 threads)
# and the icosahedra bench (1000 bodies, default 0.01 s, 1 and 2 threads). Compare the output of
# two builds; every line must agree. Usage: bench/bits.sh [--ico-tend 0.01] [--out out/bits]
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
itend=0.01; out=out/bits
while [ $# -gt 0 ]; do
  case "$1" in
    --ico-tend) itend=$2; shift 2 ;; --out) out=$2; shift 2 ;;
    *) echo "unknown option $1" >&2; exit 2 ;;
  esac
done
TALUS=${TALUS:-}
if [ -z "$TALUS" ]; then
  cargo build --release --quiet --manifest-path "$root/Cargo.toml"
  TALUS="$root/target/release/talus"
fi
mkdir -p "$out"; out=$(cd "$out" && pwd)
for t in 1 2; do
  rm -rf "$out/heap$t"
  "$TALUS" run "$root/examples/repose/scene.toml" --out "$out/heap$t" --quiet --threads $t \
    --set simulation.dt=1e-5 --set simulation.end_time=0.3 --set interactions.default.friction=0.3 \
    --set particles.heap.file=heap_s1.csv --set output.vtk=false --set output.every=0.3
  echo "heap     threads=$t $(md5sum < "$out/heap$t/final.csv" | cut -c1-32)"
done
n=10
python3 "$root/bench/icosahedra/lattice.py" --n $n > "$out/lattice.csv"
box=$(awk -v n="$n" 'BEGIN { printf "%.9g", n * (2 * 0.002 + 1e-5) + 1e-5 }')
for t in 1 2; do
  rm -rf "$out/ico$t"
  "$TALUS" run "$root/bench/icosahedra/scene.toml" --out "$out/ico$t" --quiet --threads $t \
    --set particles.bed.file="$out/lattice.csv" --set simulation.end_time="$itend" --set output.every="$itend" \
    --set "walls.xmax.point=[$box, 0.0, 0.0]" --set "walls.zmax.point=[0.0, 0.0, $box]"
  echo "ico      threads=$t tend=$itend $(md5sum < "$out/ico$t/final.csv" | cut -c1-32)"
done
