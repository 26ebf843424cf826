#!/usr/bin/env bash
# Every measurement of the performance issue in one invocation (its criteria ask for ratios
# "measured in one run on the same machine"): the sphere heap against LIGGGHTS
# (bench/heap_vs_liggghts.sh), cost per particle-step and the two-thread speed-up from 1e3 to
# 1e5 spheres (bench/scaling.sh), and the icosahedra bench alternately with the first working
# version (bench/icosahedra.sh twice each; FIRST=path/to/talus of commit d23c9aa, built with
# `git worktree add ../first d23c9aa && cargo build --release -p talus` there).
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
"$root/bench/heap_vs_liggghts.sh" --out "$out/heap" | tail -8
echo "== cost per particle-step and two threads (criteria: flat within 30 %, 1.8x at 1e5)"
"$root/bench/scaling.sh" --out "$out/scaling" | tail -7
echo "== icosahedra against the first version (criterion: 3x), alternating"
for r in 1 2; do
  TALUS=$FIRST "$root/bench/icosahedra.sh" --out "$out/ico_first_$r" | grep -E "^wall" | sed "s|^|first version: |"
  "$root/bench/icosahedra.sh" --out "$out/ico_head_$r" | grep -E "^wall" | sed "s|^|this build:    |"
done
echo "== $(date -u +%FT%TZ) done"
