#!/usr/bin/env bash
# How Talus's cost grows with the particle count and the thread count (performance issue):
# the settling bed of bench/settle/scene.toml at about 1e3, 1e4 and 1e5 spheres, 0.05 s
# (5000 steps of 1e-5 s), on 1 and 2 threads. Prints particle-steps per second, nanoseconds per
# particle-step, the 2-thread speed-up and the stage times; each case runs --repeat times (ten
# times that below 5000 particles) and the fastest run counts (the machines are noisy). Results
# are deterministic: the script checks that every run of a count ends in a byte-identical
# final.csv.
# Usage: bench/scaling.sh [--counts "1000 10000 100000"] [--threads "1 2"] [--tend 0.05] [--repeat 3] [--out out/scaling]
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
counts="1000 10000 100000"; threads="1 2"; tend=0.05; repeat=3; out=out/scaling
while [ $# -gt 0 ]; do
  case "$1" in
    --counts) counts=$2; shift 2 ;; --threads) threads=$2; shift 2 ;; --tend) tend=$2; shift 2 ;;
    --repeat) repeat=$2; shift 2 ;; --out) out=$2; shift 2 ;; *) echo "unknown option $1" >&2; exit 2 ;;
  esac
done
cargo build --release --quiet --manifest-path "$root/Cargo.toml"
mkdir -p "$out"; out=$(cd "$out" && pwd)
talus="$root/target/release/talus"
d=0.025; gap=1e-6
printf "%8s %7s %12s %10s %9s %8s  %s\n" count threads wall_s "psteps/s" ns/pstep speedup "stages (integrate/neighbour/forces s)"
for n in $counts; do
  side=$(awk -v n="$n" 'BEGIN { printf "%d", sqrt(n / 10) + 0.5 }')   # side x side x 10 layers
  count=$((side * side * 10)); box=$(awk -v s="$side" -v d=$d -v g=$gap 'BEGIN { printf "%.9g", s * (d + g) + g }')
  csv="$out/lattice_$count.csv"
  # jitter (1e-7 m, seeded) breaks the lattice's symmetry; the gaps keep every grain apart
  awk -v s="$side" -v d=$d -v g=$gap 'BEGIN { srand(1); print "id,x,y,z"; id = 0
    for (iy = 0; iy < 10; iy++) for (ix = 0; ix < s; ix++) for (iz = 0; iz < s; iz++) {
      id++; printf "%d,%.9g,%.9g,%.9g\n", id, g + (ix + 0.5) * (d + g) + 1e-7 * (rand() - 0.5),
        g + (iy + 0.5) * (d + g), g + (iz + 0.5) * (d + g) + 1e-7 * (rand() - 0.5) } }' > "$csv"
  # the thread counts alternate within each repetition, so that a busy minute on the shared
  # machine hits all of them alike; the fastest run of each counts. A run of 1e3 particles
  # lasts a fifth of a second, so a single burst of load from other tenants spoils it whole:
  # small counts repeat ten times as often (a few seconds in all, like one run of 1e4).
  reps=$repeat
  [ "$count" -lt 5000 ] && reps=$((repeat * 10))
  for r in $(seq "$reps"); do
    for t in $threads; do
      dir="$out/n${count}_t${t}_r$r"
      "$talus" run "$root/bench/settle/scene.toml" --out "$dir" --quiet --threads "$t" \
        --set particles.bed.file="$csv" --set simulation.end_time="$tend" --set output.every="$tend" \
        --set "walls.xmax.point=[$box, 0.0, 0.0]" --set "walls.zmax.point=[0.0, 0.0, $box]"
      ref="$out/n${count}_t$(echo $threads | awk '{print $1}')_r1/final.csv"
      cmp -s "$ref" "$dir/final.csv" || { echo "final.csv differs between runs of $count particles" >&2; exit 1; }
    done
  done
  base=""
  for t in $threads; do
    best=""
    for r in $(seq "$reps"); do
      dir="$out/n${count}_t${t}_r$r"
      w=$(sed -nE 's/.*"wall_seconds": ([0-9.eE+-]+).*/\1/p' "$dir/summary.json")
      if [ -z "$best" ] || awk -v a="$w" -v b="$bw" 'BEGIN { exit !(a < b) }'; then best=$dir; bw=$w; fi
    done
    j="$best/summary.json"
    get() { sed -nE "s/.*\"$1\": ([0-9.eE+-]+).*/\1/p" "$j" | head -1; }
    w=$(get wall_seconds); ps=$(get particle_steps)
    [ -z "$base" ] && base=$w
    awk -v n="$count" -v t="$t" -v w="$w" -v ps="$ps" -v b="$base" -v i="$(get integrate)" -v nb="$(get neighbor)" -v f="$(get forces)" \
      'BEGIN { printf "%8d %7d %12.3f %10.3e %9.1f %8.2f  %.2f / %.2f / %.2f\n", n, t, w, ps / w, w / ps * 1e9, b / w, i, nb, f }'
  done
done
