#!/bin/bash
# mc-label on real motion retargeted onto the project's models (issue 9's
# target setup): CMU 131_02 and 131_01 (../shared/data/motion) on human41 and
# human115 through models/cmu_bvh_to_human41.retarget.yaml, 10 s in the
# default studio (studio10, body occlusion, 0.05 px centroid noise), 3 % ghost
# points, the 40- and 20-marker sets, automatic start; scored by mc-eval.
#
#   tests/e2e/label_real/retarget_figures.sh [BUILD_DIR] [LABEL_BUILD_DIR] [SECONDS]
#   (default build-realdata for both, 10 s; LABEL_BUILD_DIR's mc-label and mc-eval are used)
set -euo pipefail
root=$(cd "$(dirname "$0")/../../.." && pwd)
bin=$(cd "${1:-$root/build-realdata}" && pwd)/bin
label_bin=$(cd "${2:-${1:-$root/build-realdata}}" && pwd)/bin
seconds=${3:-10}
data=${MC_SHARED_DATA:-$root/../shared/data}
models=$root/models
work=$(mktemp -d "${TMPDIR:-/tmp}/retarget_figures.XXXXXX")
trap 'rm -rf "$work"' EXIT
cd "$work"
printf '%-11s %-9s %4s %9s %6s %9s %6s %7s\n' clip model set correct wrong unlabeled swaps max_run
for clip in cmu_131_02 cmu_131_01; do
  for model in human41 human115; do
    for set in 40 20; do
      "$bin/mc-synth" -q --model "$model" --markers "$models/$model.markers$set.yaml" \
        --motion-bvh "$data/motion/$clip.bvh" --retarget "$models/cmu_bvh_to_human41.retarget.yaml" \
        --duration-s "$seconds" --placement mean --ghost-points 0.03 --points-out t.m3d.h5
      rm -f t.labels.h5
      "$label_bin/mc-label" -q t.m3d.h5 --model "$models/$model.yaml" \
        --markers "$models/$model.markers$set.yaml" -o t.labels.h5 || true
      if [ ! -f t.labels.h5 ]; then echo "$clip $model $set: mc-label failed"; continue; fi
      "$label_bin/mc-eval" --json t.labels.h5 2>/dev/null | /usr/bin/python3 -c "
import json, sys; j = json.load(sys.stdin)
print('%-11s %-9s %4s %8.3f%% %6d %9d %6d %7d' % ('$clip', '$model', '$set', 100 * j['correct_rate'],
      j['wrong'], j['unlabeled'], j['swaps'], j['swap_max_frames']))"
    done
  done
done
