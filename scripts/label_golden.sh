#!/bin/bash
# mc-label's outputs on a fixed set of trials, for checking that a change to
# the labeler (a refactor, a speed-up) leaves every label bit for bit as it
# was: run it with the build before and after, then compare.
#
#   scripts/label_golden.sh run BUILD_DIR OUT_DIR [INPUTS_DIR]
#   scripts/label_golden.sh compare OUT_DIR_A OUT_DIR_B
#
# `run` writes OUT_DIR/NAME.labels.h5 per trial (and NAME.log, mc-label's
# summary). The inputs are made once in INPUTS_DIR (default OUT_DIR/inputs)
# with BUILD_DIR's mc-synth, mc-import and mc-calibrate, and reused while
# they are there: keep one INPUTS_DIR for both builds (until fbd24c1
# mc-calibrate's subject models differed in the 12th digit with the paths it
# was given, and mc-label's labels with them; a change to mc-calibrate or
# mc-synth would change the inputs too). The trials:
#   virtual studio (mc-synth, 3 % ghosts, body occlusion, 0.05 px noise):
#     human41 with 40 and 20 markers, human115 with 40 and 20 ("mix" motion,
#     4 s, automatic start), human41/40 6 s seed 7 (starts mid motion),
#     human41/40 with the default start and with local-exchange assignment,
#     real fast motion (CMU 131_01 and 131_02 retargeted onto human41, 40 and
#     20 markers, 6 s; CMU 131_01 on its own skeleton, 20 markers 10 s and
#     40 markers 4 s) when ../shared/data is there;
#   real C3D (the figures of tests/e2e/label_real/figures.sh, seeds 1 and 2):
#     the Plug-in Gait walk and CMU 85_02 with labels stripped, shuffled, 5 %
#     dropped, 3 % ghosts, on the subject-calibrated models.
# `compare` runs h5diff on every pair (all datasets and attributes exact,
# the file's provenance attributes on / excepted) and exits 1 on a difference;
# beside that verdict it says per trial whether the labels alone are the same
# (/labels/point_index and /labels/flags identical: a change that moves only
# the tracker's pose or the confidences keeps every label).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
models=$root/models
data=${MC_SHARED_DATA:-$root/../shared/data}

# Whether two labels files give every marker the same point in every frame
# with the same flags: the labels, beside the tracker's pose, the confidences
# and the rest of the file, which a change may move while no label moves.
same_labels() {  # a.labels.h5 b.labels.h5
  local d
  for d in /labels/point_index /labels/flags; do
    h5diff -q "$1" "$2" "$d" "$d" >/dev/null 2>&1 || return 1
  done
}

compare() {
  local a=$1 b=$2 status=0 n=0 identical=0 labels=0
  for fa in "$a"/*.labels.h5; do
    local name fb verdict
    name=$(basename "$fa")
    fb=$b/$name
    n=$((n + 1))
    if [ ! -f "$fb" ]; then
      echo "MISSING $name in $b"
      status=1
      continue
    fi
    if same_labels "$fa" "$fb"; then
      verdict="labels: same"
      labels=$((labels + 1))
    else
      verdict="labels: DIFFER"
    fi
    if h5diff -q --exclude-attribute / "$fa" "$fb" >/dev/null 2>&1; then
      echo "same    $name  $verdict"
      identical=$((identical + 1))
    else
      echo "DIFFERS $name  $verdict"
      (h5diff -r --exclude-attribute / "$fa" "$fb" 2>&1 || true) | grep -v '^ *\[' | head -8 | sed 's/^/    /' || true
      status=1
    fi
  done
  echo "$n files compared: $identical identical, $labels with the same labels (/labels/point_index and /labels/flags)"
  return $status
}

if [ "${1:-}" = compare ]; then
  compare "$2" "$3"
  exit $?
fi
[ "${1:-}" = run ] || { sed -n 2,30p "$0"; exit 2; }
bin=$(cd "$2" && pwd)/bin
mkdir -p "$3"
out=$(cd "$3" && pwd)
inputs=${4:-$out/inputs}
mkdir -p "$inputs"
inputs=$(cd "$inputs" && pwd)

# Inputs, made once.
synth() {  # name args...
  local name=$1
  shift
  [ -f "$inputs/$name.m3d.h5" ] && return 0
  "$bin/mc-synth" -q --placement mean --ghost-points 0.03 --centroid-noise 0.05 \
    --points "$inputs/$name.tmp.m3d.h5" "$@"
  mv "$inputs/$name.tmp.m3d.h5" "$inputs/$name.m3d.h5"
}
synth h41_40 --model human41 --markers "$models/human41.markers40.yaml" --motion mix --duration 4 --seed 1
synth h41_20 --model human41 --markers "$models/human41.markers20.yaml" --motion mix --duration 4 --seed 1
synth h115_40 --model human115 --markers "$models/human115.markers40.yaml" --motion mix --duration 4 --seed 1
synth h115_20 --model human115 --markers "$models/human115.markers20.yaml" --motion mix --duration 4 --seed 1
synth h41_40_s7 --model human41 --markers "$models/human41.markers40.yaml" --motion mix --duration 6 --seed 7
have_data=0
[ -d "$data/motion" ] && [ -d "$data/markers" ] && have_data=1
if [ $have_data = 1 ]; then
  for clip in cmu_131_01 cmu_131_02; do
    for set in 40 20; do
      synth "${clip}_h41_$set" --model human41 --markers "$models/human41.markers$set.yaml" \
        --motion-bvh "$data/motion/$clip.bvh" --retarget "$models/cmu_bvh_to_human41.retarget.yaml" \
        --duration 6 --seed 1
    done
  done
  # The clip driving its own skeleton (tests/tools/mc-label's fast-motion trials).
  synth bvh_131_01_20 --model "$data/motion/cmu_131_01.bvh" --markers "$models/cmu_bvh.markers20.yaml" \
    --duration 10 --seed 1
  synth bvh_131_01_40 --model "$data/motion/cmu_131_01.bvh" --markers "$models/cmu_bvh.markers40.yaml" \
    --duration 4 --seed 1
  for n in bvh_131_01_20 bvh_131_01_40; do
    [ -f "$inputs/$n.yaml" ] || /usr/bin/python3 -c "import h5py, sys; open(sys.argv[2], 'w').write(h5py.File(sys.argv[1])['model'][()].decode())" \
      "$inputs/$n.m3d.h5" "$inputs/$n.yaml"
  done
  import() { "$bin/mc-import" -q "$data/markers/$1" -o "$2" --strip-subject-prefix "${@:3}"; }
  if [ ! -f "$inputs/pig.yaml" ] || [ ! -f "$inputs/cmu85.yaml" ]; then
    (cd "$inputs" && "$root/tests/e2e/label_real/calibrate_subjects.sh" "$bin" "$data" "$models")
  fi
  for seed in 1 2; do
    damage=(--as-points --shuffle --seed "$seed" --drop-fraction 0.05 --ghost-fraction 0.03)
    [ -f "$inputs/cmu85_s$seed.m3d.h5" ] || import cmu_85_02.c3d "$inputs/cmu85_s$seed.m3d.h5" "${damage[@]}"
    [ -f "$inputs/pig_s$seed.m3d.h5" ] || import PiG_Motion-FlatFoot-Full.c3d "$inputs/pig_s$seed.m3d.h5" "${damage[@]}"
  done
else
  echo "label_golden: no shared data at $data: synthetic trials only" >&2
fi

# Labels.
label() {  # name input args...
  local name=$1 input=$2
  shift 2
  rm -f "$out/$name.labels.h5"
  "$bin/mc-label" "$inputs/$input.m3d.h5" -o "$out/$name.labels.h5" --threads 1 "$@" 2>"$out/$name.log" ||
    echo "label_golden: mc-label failed on $name (see $out/$name.log)" >&2
}
for t in h41_40:human41:40 h41_20:human41:20 h115_40:human115:40 h115_20:human115:20 \
  h41_40_s7:human41:40; do
  IFS=: read -r name model set <<<"$t"
  label "$name" "$name" --model "$models/$model.yaml" --markers "$models/$model.markers$set.yaml"
done
label h41_40_default h41_40 --model "$models/human41.yaml" --markers "$models/human41.markers40.yaml" --start default
label h41_40_local h41_40 --model "$models/human41.yaml" --markers "$models/human41.markers40.yaml" --assignment local
if [ $have_data = 1 ]; then
  for clip in cmu_131_01 cmu_131_02; do
    for set in 40 20; do
      label "${clip}_h41_$set" "${clip}_h41_$set" --model "$models/human41.yaml" \
        --markers "$models/human41.markers$set.yaml"
    done
  done
  for n in bvh_131_01_20 bvh_131_01_40; do
    label "$n" "$n" --model "$inputs/$n.yaml"
  done
  for seed in 1 2; do
    label "cmu85_s$seed" "cmu85_s$seed" --model "$inputs/cmu85.yaml" --up z
    label "pig_s$seed" "pig_s$seed" --model "$inputs/pig.yaml" --up z
  done
fi
ls "$out"/*.labels.h5 | wc -l | sed 's/$/ label files/'
