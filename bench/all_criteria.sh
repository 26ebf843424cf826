#!/usr/bin/env bash
# Every measurement of the performance issue in one invocation (its criteria ask for ratios
# "measured in one run on the same machine"): the sphere heap against LIGGGHTS
# (bench/heap_vs_liggghts.sh), cost per particle-step and the two-thread speed-up from 1e3 to
# 1e5 spheres (bench/scaling.sh), and the icosahedra bench alternately with the first working
# version (bench/icosahedra.sh twice each; FIRST=path/to/talus of commit d23c9aa, built with
# `git worktree add ../first d23c9aa && cargo build --release -p talus` there).
# Ends with one line per criterion and whether it held in this invocation. Each case runs
# several times (scaling: fastest of 5; icosahedra: 3 alternating pairs, fastest of each): the
# machines are shared, and a busy minute spoils a single run.
# Usage: FIRST=../first/target/release/talus bench/all_criteria.sh [--out out/criteria]
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
out=out/criteria
while [ $# -gt 0 ]; do
  case "$1" in
    --out) out=$2; shift 2 ;; *) echo "unknown option $1" >&2; exit 2 ;;
  esac
done
if [ -z "${FIRST:-}" ] || [ ! -x "$FIRST" ]; then
  echo "set FIRST to the talus binary of the first working version (commit d23c9aa)" >&2; exit 2
fi
cargo build --release --quiet --manifest-path "$root/Cargo.toml"
mkdir -p "$out"; out=$(cd "$out" && pwd)
echo "== $(date -u +%FT%TZ) $(git -C "$root" rev-parse --short HEAD)"
echo "== spheres against LIGGGHTS (criterion: at least 4x on one thread)"
"$root/bench/heap_vs_liggghts.sh" --out "$out/heap" | tail -8 | tee "$out/heap.txt"
echo "== cost per particle-step and two threads (criteria: flat within 30 %, 1.8x at 1e5)"
"$root/bench/scaling.sh" --repeat 5 --out "$out/scaling" | tail -7 | tee "$out/scaling.txt"
echo "== icosahedra against the first version (criterion: 3x), alternating"
for r in 1 2 3; do
  TALUS=$FIRST "$root/bench/icosahedra.sh" --out "$out/ico_first_$r" | grep -E "^wall" | sed "s|^|first version: |"
  "$root/bench/icosahedra.sh" --out "$out/ico_head_$r" | grep -E "^wall" | sed "s|^|this build:    |"
done | tee "$out/ico.txt"
echo "== $(date -u +%FT%TZ) done; criteria in this invocation:"
verdict() { awk -v a="$1" -v b="$2" 'BEGIN { print (a >= b ? "holds" : "FAILS") }'; }
heap=$(sed -nE 's/^speed-up Talus \/ LIGGGHTS: ([0-9.]+) \(process wall\), ([0-9.]+) \(loop\)/\1 \2/p' "$out/heap.txt")
set -- $heap
echo "spheres vs LIGGGHTS, 1 thread: ${1}x process, ${2}x loop (>= 4): $(verdict "$2" 4)"
read -r flat worst best <<< "$(awk '$2 == 1 { v[$1] = $5 } END { mx = 0; mn = 1e99
  for (n in v) { if (v[n] > mx) mx = v[n]; if (v[n] < mn) mn = v[n] }; printf "%.2f %s %s", mx / mn, mx, mn }' "$out/scaling.txt")"
echo "cost per particle-step 1e3..1e5, 1 thread: ${best} to ${worst} ns, max/min ${flat} (<= 1.30): $(verdict 1.30 "$flat")"
two=$(awk '$1 >= 100000 && $2 == 2 { print $6 }' "$out/scaling.txt")
echo "two threads at 1e5: ${two}x (>= 1.8): $(verdict "$two" 1.8)"
ico=$(awk '/^first version/ { if (!f || $4 < f) f = $4 } /^this build/ { if (!h || $4 < h) h = $4 }
  END { printf "%.2f %.2f %.2f", f, h, f / h }' "$out/ico.txt")
set -- $ico
echo "icosahedra, 1 thread, fastest of 3 each: first version $1 s, this build $2 s: ${3}x (>= 3): $(verdict "$3" 3)"
