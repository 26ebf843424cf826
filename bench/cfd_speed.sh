#!/usr/bin/env bash
# The coupled solver's cost against Debian's stock pimpleFoam on the same mesh, schemes,
# solvers, correctors and time steps: ten Cate's E4 box at N cells per diameter, both started
# from the same flow (the coupled run's fields at t = START, the sphere's wake developed; the
# stock solver has no sphere), STEPS steps each, one processor, alternating REPEAT times; prints
# the seconds per step of each (fastest run) and their ratio, and the coupling's share of the
# coupled step (lambda, forcing, loads, DEM) from the solver's summary.
# Needs coupling/openfoam/install.sh and a finished examples/cfd/tenCateE4/Allrun N ... run
# (its directory as RUN, with fields written at START).
# Usage: bench/cfd_speed.sh RUN [START=0.4] [STEPS=20] [REPEAT=2]
set -euo pipefail
run=$(cd "$1" && pwd)
start=${2:-0.4}
steps=${3:-20}
repeat=${4:-2}
here=$(cd "$(dirname "$0")" && pwd)
# shellcheck disable=SC1091
. "$here/../coupling/openfoam/env.sh"
work=$(mktemp -d)
# the written time nearest START (in the run or its processor0)
where=$run; [ -d "$run/processor0" ] && where=$run/processor0
start=$(ls "$where" | python3 -c "import sys; t = [x for x in sys.stdin.read().split() if x.replace('.', '', 1).isdigit() and float(x) > 0]; print(min(t, key=lambda x: abs(float(x) - $start)))")
if [ ! -f "$run/$start/U" ]; then
  (cd "$run" && reconstructPar -time "$start" > "$work/log.reconstruct" 2>&1)
fi
dt=$(awk '/deltaT/ {for (i = 1; i <= NF; i++) if ($i == "deltaT") {gsub(";", "", $(i+1)); print $(i+1)}}' "$run/system/controlDict")
end=$(python3 -c "print($start + $steps * $dt)")
for s in coupled stock; do
  mkdir -p "$work/$s"
  # copies, links followed (a linked constant/ must not lose its mesh to the rm below)
  cp -rL "$run/constant" "$run/system" "$work/$s/"
  rm -rf "$work/$s/constant/polyMesh" && cp -rL "$run/constant/polyMesh" "$work/$s/constant/"
  mkdir -p "$work/$s/$start" && cp "$run/$start/U" "$run/$start/p" "$work/$s/$start/"
  sed -i "s/startTime 0;/startTime $start;/; s/endTime [0-9.e-]*;/endTime $end;/; s/writeInterval [0-9.e-]*;/writeInterval 100;/" \
    "$work/$s/system/controlDict"
done
# the stock case: pimpleFoam, laminar, the same fluid
sed -i "s/application pimpleTalusFoam;/application pimpleFoam;/" "$work/stock/system/controlDict"
sed -i "s/div((nu\*dev2(T(grad(U)))))/div((nuEff*dev2(T(grad(U)))))/" "$work/stock/system/fvSchemes"
cat > "$work/stock/constant/turbulenceProperties" <<D
FoamFile { version 2.0; format ascii; class dictionary; object turbulenceProperties; }
simulationType laminar;
D
# the coupled case starts where the sphere was at START
python3 - "$run/postProcessing/talus/bodies.dat" "$start" "$work/coupled/constant/ball.csv" <<'PY'
import sys
rows = [l.split() for l in open(sys.argv[1]) if l.strip() and not l.startswith("#")]
t = float(sys.argv[2])
r = min(rows, key=lambda r: abs(float(r[0]) - t))
open(sys.argv[3], "w").write("id,x,y,z,vx,vy,vz\n1," + ",".join(r[2:8]) + "\n")
PY
best() { sort -g | head -1; }
coupled=(); stock=()
for k in $(seq "$repeat"); do
  for s in coupled stock; do
    app=$([ $s = coupled ] && echo pimpleTalusFoam || echo pimpleFoam)
    (cd "$work/$s" && rm -rf postProcessing && "$app" > log.$k 2>&1) || { tail -20 "$work/$s/log.$k"; exit 1; }
    t=$(grep "ExecutionTime" "$work/$s/log.$k" | tail -1 | awk '{print $3}')
    first=$(grep "ExecutionTime" "$work/$s/log.$k" | head -1 | awk '{print $3}')
    per=$(python3 -c "print(($t - $first) / ($steps - 1))")
    if [ $s = coupled ]; then coupled+=("$per"); else stock+=("$per"); fi
  done
done
c=$(printf '%s\n' "${coupled[@]}" | best)
s=$(printf '%s\n' "${stock[@]}" | best)
median() { sort -g | awk '{a[NR] = $1} END {print (NR % 2 ? a[(NR + 1) / 2] : (a[NR / 2] + a[NR / 2 + 1]) / 2)}'; }
cm=$(printf '%s\n' "${coupled[@]}" | median)
sm=$(printf '%s\n' "${stock[@]}" | median)
echo "$(grep -ao 'nCells:[0-9]*' "$work/coupled/constant/polyMesh/owner" | head -1)"
echo "pimpleTalusFoam ${c} s/step, pimpleFoam ${s} s/step (fastest of $repeat, steps 2-$steps), ratio $(python3 -c "print(f'{$c / $s:.3f}')")"
echo "medians: pimpleTalusFoam ${cm} s/step, pimpleFoam ${sm} s/step, ratio $(python3 -c "print(f'{$cm / $sm:.3f}')")"
# the linear solvers' work, which the machine's load does not change: sweeps per velocity
# component solve and multigrid cycles per pressure solve
for s in coupled stock; do
  u=$(grep "Solving for U" "$work/$s/log.$repeat" | awk '{n += $NF; k++} END {printf "%.2f", n / k}')
  p=$(grep "Solving for p" "$work/$s/log.$repeat" | awk '{n += $NF; k++} END {printf "%.2f", n / k}')
  echo "$s: U $u sweeps per solve, p $p cycles per solve"
done
grep "of which the coupling" "$work/coupled/log.$repeat" | sed 's/^/coupled summary: /'
