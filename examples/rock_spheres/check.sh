#!/bin/sh
# Checks a finished run of scene.toml (containment, contacts' depth, energy decay, packing):
# the same check as the Alumina pour's, with the rock's mesh and the box's half-width. The
# kinetic energy is held to 1e-5 of its peak: without rolling resistance the spheres keep
# rocking on the rocks' facets, between 2e-7 and 1.2e-6 of the peak over the last 0.1 s.
# Usage: examples/rock_spheres/check.sh RUN_DIR
here=$(dirname "$0")
exec python3 "$here/../alumina/check.py" "${1:-out/rock_spheres}" --half-width 0.02 \
    --shape rock="$here/../../shapes/Rock.stl" --max-ke-ratio 1e-5
