#!/bin/bash
# The subject calibrations the real-data figures label with (figures.sh,
# scripts/label_golden.sh; the settings of tests/tools/mc-calibrate's
# real-data tests): CMU 85_02 on the cmu_131_01.bvh skeleton with
# cmu_bvh.markers41.yaml -> cmu85.yaml, the Plug-in Gait static + walk on
# human41 with human41.plugin_gait.yaml -> pig.yaml, written with the
# imported label files into the current directory.
#
#   calibrate_subjects.sh BIN_DIR DATA_DIR MODELS_DIR
set -euo pipefail
bin=$1
data=$2
models=$3
import() { "$bin/mc-import" -q "$data/markers/$1" -o "$2" --strip-subject-prefix "${@:3}"; }
import cmu_85_02.c3d cmu.labels.h5
import PiG_Calibration-FlatFoot-Full.c3d pig_static.labels.h5
import PiG_Motion-FlatFoot-Full.c3d pig_walk.labels.h5
"$bin/mc-calibrate" -q subject "$data/motion/cmu_131_01.bvh" --markers "$models/cmu_bvh.markers41.yaml" \
  --trial cmu.labels.h5 -o cmu85.yaml --max-frames 100 --max-iterations 20 --threads 2
"$bin/mc-calibrate" -q subject "$models/human41.yaml" --markers "$models/human41.plugin_gait.yaml" \
  --trial pig_static.labels.h5 --trial pig_walk.labels.h5 -o pig.yaml --max-frames 100 \
  --max-iterations 20 --threads 2
