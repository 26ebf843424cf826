#!/usr/bin/env bash
# The drum example against LIGGGHTS 3.8 (validation/liggghts/drum): runs the Talus scene (about
# 10 minutes on 2 threads), then measures both dynamic angles over t = 1.3 ... 2.0 s with
# `talus drum`, from the Talus run's snapshots and from LIGGGHTS's dumps, and draws both mean
# free surfaces in out/drum/compare.png. LIGGGHTS's dumps are made with (about 30 minutes):
#   cd validation/liggghts/drum && cp ../../../examples/drum/drum.{data,stl} . && mkdir -p dump &&
#   liggghts -in drum.liggghts -log none -screen drum.screen
# Usage: examples/drum/compare.sh [LIGGGHTS_DUMP_DIR]   (default: validation/liggghts/drum/dump)
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
dumps=${1:-$root/validation/liggghts/drum/dump}
cd "$root"
cargo build --release --quiet
talus=target/release/talus
[ -f out/drum/summary.json ] && grep -q '"completed"' out/drum/summary.json || $talus run examples/drum/scene.toml --out out/drum --quiet
files=$(for s in $(seq 130000 5000 200000); do echo "$dumps/drum_$s.txt"; done)
# shellcheck disable=SC2086
$talus drum out/drum --from 1.3 --to 2.0 --plot out/drum/compare.png --vs $files --vs-label "LIGGGHTS 3.8"
