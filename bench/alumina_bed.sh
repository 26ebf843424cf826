#!/usr/bin/env bash
# Non-convex contact cost in a settled bed (issue: cost per region): the final state of the
# Alumina pour (examples/alumina/pour.toml, run first) read back as a file group and run on for
# STEPS steps on one thread; prints the force stage's time per contact in contact (a grain pair
# or a grain on a wall, each with its one or more regions), the whole step's, and the stages.
# TALUS=path/to/talus compares another build.
# Usage: bench/alumina_bed.sh [RUN_DIR (default out/alumina)] [STEPS (default 500)] [--threads N]
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
run=${1:-out/alumina}; steps=${2:-500}; threads=1
[ "${3:-}" = "--threads" ] && threads=$4
if [ -z "${TALUS:-}" ]; then
  cargo build --release --quiet --manifest-path "$root/Cargo.toml"
  TALUS="$root/target/release/talus"
fi
run=$(cd "$run" && pwd)
out=$(mktemp -d)
dt=1e-5
# the pour's scene with its pack group replaced by the settled bed
sed -e '/^\[particles.pour\]/,/^$/d' -e "s|\.\./\.\./shapes|$root/shapes|" "$root/examples/alumina/pour.toml" > "$out/bed.toml"
printf '\n[particles.bed]\nkind = "file"\nfile = "%s"\nshape = "alumina"\nmaterial = "alumina"\n' "$run/final.csv" >> "$out/bed.toml"
"$TALUS" run "$out/bed.toml" --out "$out/run" --quiet --threads "$threads" \
  --set simulation.end_time="$(awk -v s="$steps" -v d="$dt" 'BEGIN { printf "%.9g", s * d }')" \
  --set output.every=1.0 2>/dev/null
j="$out/run/summary.json"
get() { sed -nE "s/.*\"$1\": ([0-9.eE+-]+).*/\1/p" "$j" | head -1; }
w=$(get wall_seconds); st=$(get steps); ce=$(get contact_evaluations); f=$(get forces)
echo "Alumina bed: $(get particles) grains, $st steps, $threads thread(s), $(date -u +%F)"
awk -v w="$w" -v st="$st" -v ce="$ce" -v f="$f" -v i="$(get integrate)" -v nb="$(get neighbor)" 'BEGIN {
  printf "contacts per step %.0f; force stage %.1f us per contact, whole step %.1f us per contact\n", ce / st, f / ce * 1e6, w / ce * 1e6
  printf "stages: integrate %.2f s, neighbour %.2f s, forces %.2f s (wall %.2f s)\n", i, nb, f, w }'
rm -rf "$out"
