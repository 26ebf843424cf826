#!/usr/bin/env bash
# The coupling check: blockMesh, then talusLambda serial and on 2 processors
# (decomposePar + mpirun): sum(lambda V) equals the bodies' volume in both, and each processor
# holds its share. Prints the talusLambda lines. Needs coupling/openfoam/install.sh first.
# Usage: coupling/openfoam/cases/lambdaCheck/run.sh [WORK_DIR]
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
work=${1:-$here/../../../../out/lambdaCheck}
# shellcheck disable=SC1091
. "$here/../../env.sh"
rm -rf "$work" && mkdir -p "$work/constant" && cp -r "$here"/system "$here"/scene.toml "$here"/*.csv "$here"/cube.stl "$work"/
cd "$work"
blockMesh > log.blockMesh 2>&1
talusLambda scene.toml > log.serial 2>&1 || { cat log.serial; exit 1; }
grep "^talusLambda: bodies" log.serial | sed 's/^/serial   /'
decomposePar -force > log.decompose 2>&1
mpirun --allow-run-as-root --oversubscribe -np 2 talusLambda scene.toml -parallel > log.parallel 2>&1 || { cat log.parallel; exit 1; }
grep "^talusLambda: bodies" log.parallel | sed 's/^/parallel /'
grep "processor's" log.parallel | sort | sed 's/^/  /'
