#!/usr/bin/env bash
# Sphere (Hertz–Mindlin) against a 320-face icosphere (volumetric, volumetric_hertz): the same
# 1 m/s impact on a plane. Prints rebound speed ratio, contact time and peak overlap (from the
# trace: the time the particle spends with a non-zero force, the lowest centre height).
# Usage: examples/icosphere_vs_sphere/compare.sh [--v 1.0]
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd); root=$(cd "$here/../.." && pwd)
v=1.0; [ "${1:-}" = "--v" ] && v=$2
cargo build --release --quiet --manifest-path "$root/Cargo.toml"
t="$root/target/release/talus"; out=$(mktemp -d)
printf 'id,x,y,z,vx,vy,vz\n1,0,0.01001,0,0,-%s,0\n' "$v" > "$out/p.csv"
run() { "$t" run "$here/$1" --out "$out/$2" --quiet --set particles.one.file="$out/p.csv" "${@:3}" 2>/dev/null; }
run sphere.toml sphere
run icosphere.toml volumetric
run icosphere.toml volumetric_hertz --set contact.mesh_model=volumetric_hertz
# the icosphere's centre sits at its inscribed radius above the plane when touching: report the
# overlap as (centre height at first contact) - (lowest centre height)
printf '%-18s %10s %14s %14s\n' model e_out "contact [us]" "peak overlap [um]"
for m in sphere volumetric volumetric_hertz; do
  awk -F, -v m=$m -v v="$v" 'NR > 1 { f = ($12 != 0 || $13 != 0 || $14 != 0);
      if (f && !on) { on = 1; t0 = $1; y0 = $4; ymin = $4 } if (on && $4 < ymin) ymin = $4
      if (on && !f && !done) { done = 1; t1 = $1; vy = $7 } }
    END { printf "%-18s %10.4f %14.2f %14.3f\n", m, vy / v, (t1 - t0) * 1e6, (y0 - ymin) * 1e6 }' "$out/$m/trace.csv"
done
rm -rf "$out"
