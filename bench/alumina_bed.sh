#!/usr/bin/env bash
# Non-convex contact cost in a settled bed (issue: cost per region): the Alumina pour
# (examples/alumina/pour.toml, run first into RUN_DIR) resumed from its checkpoint at t = 0.8 s
# (the bed at rest) for STEPS steps on one thread; prints the force stage's time per contact in
# contact (a grain pair or a grain on a wall, each with one or more regions), the whole step's,
# and the stages. TALUS=path/to/talus compares another build.
# Usage: bench/alumina_bed.sh [RUN_DIR (default out/alumina)] [STEPS (default 500)] [THREADS (1)]
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
run=${1:-out/alumina}; steps=${2:-500}; threads=${3:-1}
if [ -z "${TALUS:-}" ]; then
  cargo build --release --quiet --manifest-path "$root/Cargo.toml"
  TALUS="$root/target/release/talus"
fi
ckpt="$run/checkpoints/step-000080000.ckpt"
[ -f "$ckpt" ] || { echo "no $ckpt: run examples/alumina/pour.toml into $run first" >&2; exit 2; }
out=$(mktemp -d)
end=$(awk -v s="$steps" 'BEGIN { printf "%.9g", 0.8 + s * 1e-5 }')
"$TALUS" run "$root/examples/alumina/pour.toml" --resume "$ckpt" --out "$out/run" --quiet \
  --threads "$threads" --set simulation.end_time="$end" 2>/dev/null
j="$out/run/summary.json"
get() { sed -nE "s/.*\"$1\": ([0-9.eE+-]+).*/\1/p" "$j" | head -1; }
contacts=$(tail -1 "$out/run/stats.csv" | cut -d, -f5)
echo "Alumina bed: $(get particles) grains at rest, $steps steps, $threads thread(s), $(date -u +%F)"
awk -v w="$(get wall_seconds)" -v st="$steps" -v c="$contacts" -v f="$(get forces)" -v i="$(get integrate)" -v nb="$(get neighbor)" 'BEGIN {
  printf "%d contacts in contact (grain pairs and grain-wall entries); force stage %.1f us per contact, whole step %.1f us per contact\n", c, f / (st * c) * 1e6, w / (st * c) * 1e6
  printf "stages: integrate %.2f s, neighbour %.2f s, forces %.2f s (wall %.2f s)\n", i, nb, f, w }'
rm -rf "$out"
