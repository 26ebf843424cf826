#!/usr/bin/env bash
# The CI-sized coupled case: ten Cate's E4 sphere with pimpleTalusFoam to t = 0.3 s. On the
# quarter box (mirror planes through the sphere's path) at 6 cells per diameter, serial and on 2
# processors (decomposePar simple, the DEM replicated and its checksum compared at every step):
# the two trajectories agree to 1e-4 (relative velocity), the body's momentum balance closes,
# v(0.3 s) lies within 10 % of the experiment's 0.098 m/s (this grid gives 0.090), and the first
# step's acceleration lies between half of and 1.1 times the estimate from the buoyant weight,
# the added mass of an unbounded sphere and the Basset force of a constant acceleration (0.88
# m/s2 here; the sharp forcing gives 0.56 at 6 cells per diameter, 0.71 at 8: on coarse grids
# the interface cells' fluid starts with the body, docs/cfd-coupling.md; a lost or doubled
# interior or added mass would fall outside). Then the whole box on the same cells mirrored
# against the quarter at 4 cells per diameter: the sphere exactly on both planes and the same
# trajectory to 1 % (OpenFOAM's symmetryPlane gives the cells beside it another momentum
# diagonal than an interior face would; a lost or doubled mirror image would be off by tens of
# per cent); the blend forcing on the quarter at 4 (v(0.3 s) within 15 %); and the refusals.
# Needs coupling/openfoam/install.sh first. About 90 s.
# Usage: coupling/openfoam/cases/coupledCheck/run.sh [WORK_DIR]
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
work=${1:-$here/../../../../out/coupledCheck}
e4="$here/../../../../examples/cfd/tenCateE4"
QUARTER=1 "$e4/Allrun" 6 0.3 1 "$work/serial" | sed 's/^/serial   /'
QUARTER=1 "$e4/Allrun" 6 0.3 2 "$work/parallel" | sed 's/^/parallel /'
EVEN=1 "$e4/Allrun" 4 0.3 1 "$work/whole" | sed 's/^/whole    /'
QUARTER=1 "$e4/Allrun" 4 0.3 1 "$work/quarter" | sed 's/^/quarter  /'
FORCING=blend QUARTER=1 "$e4/Allrun" 4 0.3 1 "$work/blend" | sed 's/^/blend    /'
python3 - "$work" <<'PY'
import math, os, sys
def rows(case):
    p = os.path.join(sys.argv[1], case, "postProcessing", "talus", "bodies.dat")
    return [[float(x) for x in l.split()] for l in open(p) if l.strip() and not l.startswith("#")]
def agreement(a, b):
    """The largest relative difference of the settling velocity and of the height (of the
    travel) between two runs of the same steps."""
    assert len(a) == len(b) and len(a) > 50, (len(a), len(b))
    dv = max(abs(p[6] - q[6]) / max(abs(p[6]), 1e-12) for p, q in zip(a, b))
    dy = max(abs(p[3] - q[3]) for p, q in zip(a, b)) / (a[0][3] - a[-1][3])
    return dv, dy
failed = False
s = rows("serial")
dv, dy = agreement(s, rows("parallel"))
# the first step: (m - rho_f V) g over m + C_m rho_f V (C_m = 1/2, a sphere in unbounded fluid)
# plus the Basset force of a constant acceleration averaged over the step, 8 r^2 sqrt(pi rho mu dt)
rho_p, rho_f, mu, g, r = 1120.0, 960.0, 0.058, 9.81, 0.0075
V = 4 / 3 * math.pi * r**3
dt = s[0][0]
a0 = -s[0][6] / dt
a_est = (rho_p - rho_f) * V * g / ((rho_p + 0.5 * rho_f) * V + 8 * r**2 * math.sqrt(math.pi * rho_f * mu * dt))
v_end = -s[-1][6]
print(f"coupledCheck: parallel vs serial: velocity {dv:.2e} relative, position {dy:.2e} of the travel; "
      f"start acceleration {a0:.4f} m/s2 (estimate {a_est:.4f}); v(0.3 s) = {v_end:.4f} m/s")
failed |= not (dv < 1e-4 and dy < 1e-4 and 0.5 < a0 / a_est < 1.1 and abs(v_end / 0.098 - 1) < 0.10)
q = rows("quarter")
dv, dy = agreement(rows("whole"), q)
# the sphere stays on both mirror planes (x = z = 0.05) exactly, with no crosswise motion
off = max(max(abs(r_[2] - 0.05), abs(r_[4] - 0.05), abs(r_[5]), abs(r_[7])) for r_ in q)
print(f"coupledCheck: quarter vs whole: velocity {dv:.2e} relative, position {dy:.2e} of the travel; "
      f"off the planes {off:.1e}")
failed |= not (dv < 1e-2 and dy < 1e-2 and off == 0)
b = rows("blend")
v_blend = -b[-1][6]
print(f"coupledCheck: blend forcing: v(0.3 s) = {v_blend:.4f} m/s")
failed |= not abs(v_blend / 0.098 - 1) < 0.15
if failed:
    print("coupledCheck: FAILED")
    sys.exit(1)
print("coupledCheck: ok")
PY
# refusals: a body off a mirror plane, a mirror patch that does not exist, a wall as a mirror
# shellcheck disable=SC1091
. "$here/../../env.sh"
bad="$work/refused"
rm -rf "$bad" && cp -r "$work/quarter" "$bad" && rm -rf "$bad"/processor* "$bad"/0.* "$bad"/postProcessing
# the case in $bad must stop, saying REASON (a grep pattern) in its log
refused() { # WHAT REASON
  if (cd "$bad" && pimpleTalusFoam > log.refused 2>&1); then
    echo "coupledCheck: FAILED ($1 was accepted)"; exit 1
  fi
  grep -q "$2" "$bad/log.refused" \
    || { echo "coupledCheck: FAILED (no reason given for $1)"; tail -20 "$bad/log.refused"; exit 1; }
}
sed -i 's/^1,0.05,/1,0.0501,/' "$bad/constant/ball.csv"
refused "a body off a mirror plane" "is not on the plane of patch mirrorX"
sed -i 's/^1,0.0501,/1,0.05,/' "$bad/constant/ball.csv"
sed -i 's/symmetryPatches (mirrorX mirrorZ)/symmetryPatches (mirrorX mirrorY)/' "$bad/system/fvSolution"
refused "a missing mirror patch" "symmetryPatches: no patch mirrorY"
sed -i 's/symmetryPatches (mirrorX mirrorY)/symmetryPatches (mirrorX walls)/' "$bad/system/fvSolution"
refused "a wall named as a mirror patch" "symmetryPatches: patch walls is of type wall"
sed -i 's/symmetryPatches (mirrorX walls)/symmetryPatches (mirrorX mirrorZ)/' "$bad/system/fvSolution"
sed -i 's/forcing sharp;/forcing sharpish;/' "$bad/system/fvSolution"
refused "an unknown forcing" "forcing sharpish: the forcing is blend or sharp"
sed -i 's/forcing sharpish;/forcing sharp; forcingOffset 0.2;/' "$bad/system/fvSolution"
refused "a forcing offset with the sharp forcing" "forcingOffset and forcingStrength belong to the blend forcing"
echo "coupledCheck: refusals ok"
