#!/bin/sh
# Checks a finished run of scene.toml (containment, contacts' depth, energy decay, packing):
# the same check as the Alumina pour's, with the rock's mesh and the box's half-width.
# Usage: examples/rock_spheres/check.sh RUN_DIR
here=$(dirname "$0")
exec python3 "$here/../alumina/check.py" "${1:-out/rock_spheres}" --half-width 0.02 \
    --shape rock="$here/../../shapes/Rock.stl"
