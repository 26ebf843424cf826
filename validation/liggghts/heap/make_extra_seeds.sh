#!/bin/bash
# Regenerates the extra LIGGGHTS seeds of summary_added.txt (mu = 0 and 1: seeds 2-5 at dt 1e-5; mu = 1: seeds 2-3 at dt 1e-6).
# Needs Debian's liggghts (apt-get install -y liggghts) and the initial states of
# the initial states in ./initial/ (*.data, from python3 gen_heap.py 1700 S initial/heap_sS for S = 2..5). Writes final_*.txt here.
set -eu
cd "$(dirname "$0")"
for mu in 0.0 1.0; do for s in 2 3 4 5; do
  tag=heap_mu${mu}_s${s}_dt1e-5; mkdir -p post_$tag
  /usr/bin/time -f "$tag %U" liggghts -in heap.liggghts -var mu $mu -var dt 1e-5 -var tend 2 \
    -var nsteps 200000 -var data initial/heap_s${s}.data -var tag $tag -log none -screen none
done; done
# and at the paper's dt = 1e-6 (about 7 minutes each): mu = 1.0, seeds 2 and 3
for mu in 1.0; do for s in 2 3; do
  tag=heap_mu${mu}_s${s}_dt1e-6; mkdir -p post_$tag
  /usr/bin/time -f "$tag %U" liggghts -in heap.liggghts -var mu $mu -var dt 1e-6 -var tend 2 \
    -var nsteps 2000000 -var data initial/heap_s${s}.data -var tag $tag -log none -screen none
done; done
