#!/usr/bin/env bash
# The hopper at five orifices, 5 to 10 diameters (20, 24, 28, 32, 40 mm): each run's discharge
# rate against Beverloo's band (beverloo.py), then the fit of W^(2/5) against D (fit.py: C and
# k of the correlation, and the exponent with k = 1.5), with a picture (beverloo.svg). About
# 1.5 minutes per orifice on one thread; runs already completed are kept.
# Usage: examples/hopper/sweep.sh [--out out/hopper_sweep] [--threads 1]
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
out=out/hopper_sweep; threads=1
while [ $# -gt 0 ]; do
  case "$1" in
    --out) out=$2; shift 2 ;; --threads) threads=$2; shift 2 ;; *) echo "unknown option $1" >&2; exit 2 ;;
  esac
done
cargo build --release --quiet --manifest-path "$root/Cargo.toml"
talus="$root/target/release/talus"
mkdir -p "$out"; out=$(cd "$out" && pwd)
: > "$out/rates.jsonl"
for D in 0.020 0.024 0.028 0.032 0.040; do
  dir="$out/D$D"; mkdir -p "$dir"
  python3 "$here/make_hopper.py" --orifice "$D" --out "$dir/hopper.stl" > /dev/null
  if ! grep -qs '"completed"' "$dir/run/summary.json"; then
    "$talus" run "$here/scene.toml" --set "walls.hopper.file=\"$dir/hopper.stl\"" --out "$dir/run" --threads "$threads" --quiet
  fi
  python3 "$here/beverloo.py" "$dir/run" --orifice "$D" || true
  python3 "$here/beverloo.py" "$dir/run" --orifice "$D" --json >> "$out/rates.jsonl" || true
done
python3 "$here/fit.py" "$out/rates.jsonl" --svg "$out/beverloo.svg"
