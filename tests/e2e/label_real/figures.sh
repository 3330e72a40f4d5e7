#!/bin/bash
# mc-label's real-data figures (issue 9): the CMU 85_02 and Plug-in Gait walk
# C3D files with labels stripped, points shuffled per frame, 5 % dropped and
# 3 % ghosts added (mc-import --as-points), labeled with the subject-calibrated
# model (mc-calibrate subject) and with the uncalibrated template, scored by
# mc-eval against the files' own labels. One line per trial, model and seed.
#
#   tests/e2e/label_real/figures.sh [BUILD_DIR] [SEEDS]   (default build-realdata, "1 2 3 4 5 6 7 8 9 10")
set -euo pipefail
root=$(cd "$(dirname "$0")/../../.." && pwd)
bin=$(cd "${1:-$root/build-realdata}" && pwd)/bin
seeds=${2:-"1 2 3 4 5 6 7 8 9 10"}
data=${MC_SHARED_DATA:-$root/../shared/data}
models=$root/models
work=$(mktemp -d "${TMPDIR:-/tmp}/label_real.XXXXXX")
trap 'rm -rf "$work"' EXIT
cd "$work"
source "$root/tests/e2e/label_real/relabel_lib.sh"

import() { "$bin/mc-import" -q "$data/markers/$1" -o "$2" --strip-subject-prefix "${@:3}"; }

# Subject calibration: cmu85.yaml, pig.yaml.
"$root/tests/e2e/label_real/calibrate_subjects.sh" "$bin" "$data" "$models"
# The CMU template: the skeleton of another subject's BVH (what calibration starts from).
"$bin/mc-import" -q "$data/motion/cmu_131_01.bvh" -o template.pose.h5 --bvh-unit-m 0.056444
/usr/bin/python3 -c "import h5py, sys; open('cmu_template.yaml', 'w').write(h5py.File('template.pose.h5')['model'][()].decode())"

printf '%-9s %-10s %4s %9s %6s %9s %6s %6s %9s\n' trial model seed correct wrong unlabeled swaps max_run wr_unseen
score() {  # trial model seed labels
  if [ ! -f "$4" ]; then printf '%-9s %-10s %4s %9s\n' "$1" "$2" "$3" "failed: $(sed -n 's/.*\/points: \([^(]*([^;]*; [^)]*\)).*/\1/p' err.txt | head -1)"; return; fi
  local f; read -ra f <<< "$(relabel_eval "$4")"
  printf '%-9s %-10s %4s %8s%% %6d %9d %6d %6d %9d\n' "$1" "$2" "$3" "${f[@]:0:6}"
}
for seed in $seeds; do
  read -ra damage <<< "$(relabel_damage_args "$seed")"
  import cmu_85_02.c3d cmu.m3d.h5 "${damage[@]}"
  import PiG_Motion-FlatFoot-Full.c3d pig.m3d.h5 "${damage[@]}"
  rm -f *.out.h5
  "$bin/mc-label" -q cmu.m3d.h5 --model cmu85.yaml --up z -o cmu.cal.out.h5 2>err.txt || true
  score cmu_85_02 calibrated "$seed" cmu.cal.out.h5
  "$bin/mc-label" -q cmu.m3d.h5 --model cmu_template.yaml --markers "$models/cmu_bvh.markers41.yaml" \
    --up z -o cmu.tmpl.out.h5 2>err.txt || true
  score cmu_85_02 template "$seed" cmu.tmpl.out.h5
  "$bin/mc-label" -q pig.m3d.h5 --model pig.yaml --up z -o pig.cal.out.h5 2>err.txt || true
  score pig_walk calibrated "$seed" pig.cal.out.h5
  "$bin/mc-label" -q pig.m3d.h5 --model "$models/human41.yaml" --markers "$models/human41.plugin_gait.yaml" \
    --up z -o pig.tmpl.out.h5 2>err.txt || true
  score pig_walk template "$seed" pig.tmpl.out.h5
done
