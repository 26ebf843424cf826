#!/usr/bin/env bash
# Mesh-particle benchmark (performance issue): 1000 icosahedra settling in a box
# (bench/icosahedra/scene.toml, 0.05 s = 50 000 steps of 1e-6 s from a lattice: the bed falls onto the floor and compresses layer by layer), one thread.
# Prints particle-steps per second, contact evaluations per second and the time per contact
# evaluation (the whole step divided by the contacts evaluated), and the stage times.
# TALUS=path/to/talus compares another build (e.g. an older commit) on the same scene.
# The share of time in contact geometry comes from a profile:
#   perf record -o perf.data $TALUS run ... ; perf report -i perf.data --sort sym
# Usage: bench/icosahedra.sh [--n 10] [--tend 0.02] [--threads 1] [--out out/bench_ico]
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
n=10; tend=0.05; threads=1; out=out/bench_ico
while [ $# -gt 0 ]; do
  case "$1" in
    --n) n=$2; shift 2 ;; --tend) tend=$2; shift 2 ;; --threads) threads=$2; shift 2 ;;
    --out) out=$2; shift 2 ;; *) echo "unknown option $1" >&2; exit 2 ;;
  esac
done
if [ -z "${TALUS:-}" ]; then
  cargo build --release --quiet --manifest-path "$root/Cargo.toml"
  TALUS="$root/target/release/talus"
fi
mkdir -p "$out"; out=$(cd "$out" && pwd)
python3 "$root/bench/icosahedra/lattice.py" --n "$n" > "$out/lattice.csv"
box=$(awk -v n="$n" 'BEGIN { printf "%.9g", n * (2 * 0.002 + 1e-5) + 1e-5 }')
"$TALUS" run "$root/bench/icosahedra/scene.toml" --out "$out/run" --quiet --threads "$threads" \
  --set particles.bed.file="$out/lattice.csv" --set simulation.end_time="$tend" --set output.every="$tend" \
  --set "walls.xmax.point=[$box, 0.0, 0.0]" --set "walls.zmax.point=[0.0, 0.0, $box]"
j="$out/run/summary.json"
get() { sed -nE "s/.*\"$1\": ([0-9.eE+-]+).*/\1/p" "$j" | head -1; }
w=$(get wall_seconds); st=$(get steps); ps=$(get particle_steps); ce=$(get contact_evaluations); cc=$(get candidate_checks)
echo "icosahedra: $((n * n * n)) bodies, $(get steps) steps, $threads thread(s), $(date -u +%F)"
awk -v w="$w" -v st="$st" -v ps="$ps" -v ce="$ce" -v cc="$cc" -v i="$(get integrate)" -v nb="$(get neighbor)" -v f="$(get forces)" 'BEGIN {
  # (builds before the contact counters, such as the first working version, report none)
  if (ce > 0) printf "wall %.2f s  %.3e particle-steps/s  %.3e contact evaluations/s  %.2f us per contact (whole step)\n", w, ps / w, ce / w, w / ce * 1e6
  else printf "wall %.2f s  %.3e particle-steps/s  (this build does not count contacts)\n", w, ps / w
  if (ce > 0) printf "contacts per step %.0f, candidate pairs and wall entries per step %.0f\n", ce / st, cc / st
  printf "stages: integrate %.2f s, neighbour %.2f s, forces %.2f s\n", i, nb, f }'
