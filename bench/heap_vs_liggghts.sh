#!/usr/bin/env bash
# Wall time of the repose heap (examples/repose, dt = 1e-5; by default the first 0.3 s: the fall
# and the impact on the base) in Talus and in LIGGGHTS 3.8, run one after the other on this
# machine, single-threaded both. Prints two ratios — whole-process wall time (what a user waits
# for: start-up, reading, the run) and time-stepping loop time (LIGGGHTS's "Loop time", Talus's
# wall_seconds) — particle-steps per second and Talus's time per stage.
# Needs `liggghts` (Debian: apt-get install -y liggghts).
# Usage: bench/heap_vs_liggghts.sh [--tend 0.3] [--mu 0.3] [--seed 1] [--threads 1] [--repeat 3] [--out out/bench]
# Machines are noisy (a shared VM: single runs vary by 20 %): the two codes run alternately
# --repeat times and the fastest run of each counts; compare numbers from one invocation only.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
tend=0.3; mu=0.3; seed=1; threads=1; repeat=3; out=out/bench
while [ $# -gt 0 ]; do
  case "$1" in
    --tend) tend=$2; shift 2 ;; --mu) mu=$2; shift 2 ;; --seed) seed=$2; shift 2 ;; --out) out=$2; shift 2 ;;
    --threads) threads=$2; shift 2 ;; --repeat) repeat=$2; shift 2 ;;
    *) echo "unknown option $1" >&2; exit 2 ;;
  esac
done
command -v liggghts >/dev/null || { echo "liggghts not found: apt-get install -y liggghts" >&2; exit 2; }
cargo build --release --quiet --manifest-path "$root/Cargo.toml"
mkdir -p "$out"; out=$(cd "$out" && pwd)
dt=1e-5; nsteps=$(awk -v t="$tend" -v d="$dt" 'BEGIN { printf "%d", t / d + 0.5 }')
csv="$root/examples/repose/heap_s$seed.csv"
# LIGGGHTS data file from the same initial state (type 1 free, 2 fixed), box as gen_heap.py
awk -F, -v n="$(($(wc -l < "$csv") - 1))" 'NR == 1 { print "heap from talus csv\n\n" n " atoms\n2 atom types\n\n-0.55 0.55 xlo xhi\n-0.1 0.9 ylo yhi\n-0.55 0.55 zlo zhi\n\nAtoms\n"; next }
  { print $1, ($6 == 1 ? 2 : 1), $5, 2650, $2, $3, $4 }' "$csv" > "$out/heap.data"
mkdir -p "$out/post_bench"
best() { sort -g "$1" | head -1; }
: > "$out/liggghts.times"; : > "$out/liggghts.loops"; : > "$out/talus.times"; : > "$out/talus.loops"
for r in $(seq "$repeat"); do
  ( cd "$out" && /usr/bin/time -f "%e" -o liggghts.time liggghts -in "$root/validation/liggghts/heap/heap.liggghts" \
      -var mu "$mu" -var dt $dt -var tend "$tend" -var nsteps "$nsteps" -var data heap.data -var tag bench \
      -log liggghts.log -screen none )
  cat "$out/liggghts.time" >> "$out/liggghts.times"
  sed -nE 's/^Loop time of ([0-9.eE+-]+) on.*/\1/p' "$out/liggghts.log" | tail -1 >> "$out/liggghts.loops"
  /usr/bin/time -f "%e" -o "$out/talus.time" "$root/target/release/talus" run "$root/examples/repose/scene.toml" --out "$out/talus" --quiet --threads "$threads" \
    --set simulation.dt=$dt --set simulation.end_time="$tend" --set interactions.default.friction="$mu" \
    --set particles.heap.file="heap_s$seed.csv" --set output.vtk=false --set output.every="$tend"
  cat "$out/talus.time" >> "$out/talus.times"
  sed -nE 's/.*"wall_seconds": ([0-9.eE+-]+).*/\1/p' "$out/talus/summary.json" | head -1 >> "$out/talus.loops"
  # keep the stage times of Talus's fastest run
  if [ "$(best "$out/talus.loops")" = "$(tail -1 "$out/talus.loops")" ]; then cp "$out/talus/summary.json" "$out/talus_best.json"; fi
done
python_free_json() { sed -nE "s/.*\"$1\": ([0-9.eE+-]+).*/\1/p" "$out/talus_best.json" | head -1; }
lw=$(best "$out/liggghts.times"); ll=$(best "$out/liggghts.loops")
tw=$(best "$out/talus.times"); tl=$(best "$out/talus.loops"); ps=$(python_free_json particle_steps)
echo "heap, $nsteps steps of dt = $dt, mu = $mu, seed $seed, LIGGGHTS 1 thread, Talus $threads thread(s), $(nproc) cores, $(date -u +%F), fastest of $repeat runs each"
awk -v lw="$lw" -v ll="$ll" -v tw="$tw" -v tl="$tl" -v ps="$ps" 'BEGIN {
  printf "                 process wall   loop      loop particle-steps/s\n"
  printf "LIGGGHTS 3.8:    %8.2f s  %8.2f s  %.3e\n", lw, ll, ps / ll
  printf "Talus:           %8.2f s  %8.2f s  %.3e\n", tw, tl, ps / tl
  printf "speed-up Talus / LIGGGHTS: %.2f (process wall), %.2f (loop)\n", lw / tw, ll / tl }'
echo "Talus stage seconds: integrate $(python_free_json integrate), neighbour $(python_free_json neighbor), forces $(python_free_json forces), output $(python_free_json output)"
echo "(particle-steps: Talus's count, the same run in both codes)"
"$root/target/release/talus" repose "$out/talus" | sed 's/^/Talus heap: /'
"$root/target/release/talus" repose "$out/final_bench.txt" | sed 's/^/LIGGGHTS heap: /'
