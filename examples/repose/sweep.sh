#!/usr/bin/env bash
# Repose sweep: the heap benchmark at sliding friction mu = 0, 0.3 and 1.0 with Talus, compared
# with LIGGGHTS 3.8's end states (validation/liggghts/heap/final/). Writes
#   OUT/table.md   one row per run and code, then the seed-to-seed range of each code per mu
#   OUT/heaps.png  the heap profiles of seed 1, Talus and LIGGGHTS, with fitted flanks
# Usage: examples/repose/sweep.sh [--dt 1e-6] [--seeds "1 2 3 4 5"] [--out out/sweep] [--threads N]
# The paper uses dt = 1e-6 (2e6 steps a run); dt = 1e-5 gives the same statistics, ten times faster.
# Finished runs are reused: delete OUT to start over.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
dt=1e-6; seeds="1"; out=out/sweep; threads=()
while [ $# -gt 0 ]; do
  case "$1" in
    --dt) dt=$2; shift 2 ;;
    --seeds) seeds=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    --threads) threads=(--threads "$2"); shift 2 ;;
    *) echo "unknown option $1 (use --dt, --seeds, --out, --threads)" >&2; exit 2 ;;
  esac
done
if [ -z "${TALUS:-}" ]; then cargo build --release --quiet --manifest-path "$root/Cargo.toml"; fi
talus="${TALUS:-$root/target/release/talus}"   # TALUS=/path/to/talus uses that binary
refs="$root/validation/liggghts/heap/final"
mkdir -p "$out"
rows="$out/rows.txt"; : > "$rows"
metrics() { # "repose_angle_deg=A height=H retained=N flank_angle_deg=F" -> "N H A F"
  sed -E 's/.*repose_angle_deg=([^ ]+) height=([^ ]+) retained=([^ ]+) flank_angle_deg=([^ ]+).*/\3 \2 \1 \4/'
}
for mu in 0.0 0.3 1.0; do
  for s in $seeds; do
    run="$out/talus_mu${mu}_s${s}_dt${dt}"
    if [ ! -f "$run/final.csv" ]; then
      echo "running Talus mu=$mu seed=$s dt=$dt -> $run" >&2
      "$talus" run "$here/scene.toml" --out "$run" --quiet "${threads[@]}" \
        --set simulation.dt="$dt" --set interactions.default.friction="$mu" \
        --set particles.heap.file="heap_s$s.csv" --set output.vtk=false
    fi
    echo "$mu $s talus $dt $("$talus" repose "$run" | metrics)" >> "$rows"
  done
  for ref in "$refs"/final_heap_mu${mu}_s*_dt*.txt; do
    [ -f "$ref" ] || continue
    tag=$(basename "$ref" .txt); s=${tag#*_s}; s=${s%%_*}; rdt=${tag##*_dt}
    echo "$mu $s liggghts $rdt $("$talus" repose "$ref" | metrics)" >> "$rows"
  done
done
table="$out/table.md"
{
  echo "# Heap benchmark: Talus against LIGGGHTS 3.8 (metrics of validation.md)"
  echo
  echo "| mu | seed | code | dt [s] | retained | height [m] | repose angle [deg] | flank angle [deg] |"
  echo "|---|---|---|---|---|---|---|---|"
  sort -k1,1 -k3,3r -k2,2n -k4,4 "$rows" | awk '{printf "| %s | %s | %s | %s | %s | %s | %s | %s |\n", $1,$2,$3,$4,$5,$6,$7,$8}'
  echo
  echo "Seed-to-seed range (min-max, mean) per mu and code, all runs in the table:"
  echo
  echo "| mu | code | runs | retained | repose angle [deg] | Talus mean inside LIGGGHTS range? |"
  echo "|---|---|---|---|---|---|"
  awk '
    { k=$1" "$3; n[k]++; r[k]+=$5; a[k]+=$7
      if (!(k in rmin) || $5<rmin[k]) rmin[k]=$5; if (!(k in rmax) || $5>rmax[k]) rmax[k]=$5
      if (!(k in amin) || $7<amin[k]) amin[k]=$7; if (!(k in amax) || $7>amax[k]) amax[k]=$7; mus[$1]=1 }
    END { for (m in mus) for (c=0;c<2;c++) { code=(c==0?"talus":"liggghts"); k=m" "code; if (!(k in n)) continue
      verdict="";
      if (code=="talus" && ((m" liggghts") in n)) { l=m" liggghts"; rm=r[k]/n[k]; am=a[k]/n[k]
        verdict=sprintf("retained %s, angle %s", (rm>=rmin[l] && rm<=rmax[l])?"yes":"no", (am>=amin[l] && am<=amax[l])?"yes":"no") }
      printf "| %s | %s | %d | %d-%d (%.1f) | %.2f-%.2f (%.2f) | %s |\n", m, code, n[k], rmin[k], rmax[k], r[k]/n[k], amin[k], amax[k], a[k]/n[k], verdict } }' "$rows" | sort
} > "$table"
cat "$table"
# one picture: seed 1 of both codes at each mu
args=(); labels=()
s1=$(echo $seeds | awk '{print $1}')
for mu in 0.0 0.3 1.0; do
  args+=("$out/talus_mu${mu}_s${s1}_dt${dt}"); labels+=(--label "Talus mu=$mu")
  ref="$refs/final_heap_mu${mu}_s${s1}_dt${dt}.txt"; [ -f "$ref" ] || ref="$refs/final_heap_mu${mu}_s1_dt1e-5.txt"
  args+=("$ref"); labels+=(--label "LIGGGHTS mu=$mu")
done
"$talus" repose "${args[@]}" "${labels[@]}" --plot "$out/heaps.png" > /dev/null
echo "wrote $table and $out/heaps.png" >&2
