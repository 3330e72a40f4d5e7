# Shared by the batch tests (sourced): tools, checks and a session of trials.
set -uo pipefail

src=${MC_SOURCE_DIR:?MC_SOURCE_DIR (the checkout) is not set; run through ctest}
bin=${MC_BIN_DIR:?MC_BIN_DIR (the built tools) is not set; run through ctest}
pipeline=(make -f "$src/scripts/pipeline.mk" --no-print-directory)
compare=(/usr/bin/python3 "$src/scripts/slurm/compare-outputs")
failures=0

fail() {
  echo "FAIL: $*" >&2
  failures=$((failures + 1))
}
check() {  # check DESCRIPTION COMMAND...: the command must succeed
  local what=$1
  shift
  if "$@"; then echo "ok: $what"; else fail "$what"; fi
}
contains() {  # contains TEXT PATTERN (extended regex)
  grep -qE -- "$2" <<<"$1"
}
finish() {
  if ((failures > 0)); then
    echo "$failures check(s) FAILED" >&2
    exit 1
  fi
  echo "all checks passed"
  exit 0
}
skip() {
  echo "SKIP: $*"
  exit 77
}

for tool in mc-synth mc-centroid mc-triangulate mc-label mc-solve mc-export; do
  [[ -x $bin/$tool ]] || { echo "error: $bin/$tool is not built" >&2; exit 1; }
done
/usr/bin/python3 -c 'import h5py' 2>/dev/null ||
  skip "Debian's python3-h5py is missing (scripts/install-deps installs it): compare-outputs needs it"
# make_session DIR: synthesized trials of a 4-camera studio (4 of studio10's
# cameras keep the frames files small): walk1 and squat2 from frames (the whole
# chain), arms3 from frames with a trial setting of its own, turn4 from a labels
# file (a trial that starts at labels, as an imported C3D would), and broken5, a
# frames file cut short (an interrupted copy). Prints nothing; fails loudly.
make_session() {
  local dir=$1 motion seed trial
  mkdir -p "$dir/src" || return 1
  awk '/^  - id: /{n++; keep=(n==1||n==4||n==6||n==9)} /^  - id: /{incams=1} !incams||keep{print}' \
    "$src/models/studio10.yaml" >"$dir/rig4.yaml"
  [[ $(grep -c '^  - id: ' "$dir/rig4.yaml") == 4 ]] || { echo "error: rig4.yaml" >&2; return 1; }
  for spec in walk:1 squat:2 arms:3; do
    motion=${spec%:*}
    seed=${spec#*:}
    trial=$motion$seed
    "$bin/mc-synth" -q --threads 1 --model human41 --rig "$dir/rig4.yaml" --motion "$motion" \
      --seed "$seed" --duration-s 0.5 --frames-out "$dir/src/$trial.frames.h5" || return 1
  done
  "$bin/mc-synth" -q --threads 1 --model human41 --rig "$dir/rig4.yaml" --motion turn --seed 4 \
    --duration-s 0.5 --label-noise-m 0.001 --labels-out "$dir/src/turn4.labels.h5" || return 1
  head -c 200000 "$dir/src/walk1.frames.h5" >"$dir/src/broken5.frames.h5"
}

# fill_session SRC_DIR DIR: a session directory with the trials and a config.
fill_session() {
  local from=$1 dir=$2
  mkdir -p "$dir" || return 1
  cp "$from"/src/*.h5 "$dir/" && cp "$from/rig4.yaml" "$dir/calib.yaml" &&
    cp "$src/models/human41.yaml" "$dir/subject.yaml" || return 1
  cat >"$dir/pipeline.conf" <<CONF
# Session settings (scripts/pipeline.conf.example explains them).
BIN = $bin
THREADS = 1
CALIB = calib.yaml
MODEL = subject.yaml
SOLVE_ARGS = --prior-weight 1e-6
arms3.CENTROID_ARGS = --threshold 30
CONF
}

# The outputs a complete trial has.
outputs_of() {
  case $1 in
    turn4) echo "turn4.pose.h5 turn4.bvh turn4.c3d" ;;
    *) echo "$1.c2d.h5 $1.m3d.h5 $1.labels.h5 $1.pose.h5 $1.bvh $1.c3d" ;;
  esac
}

# make_subject_session DIR: a session of a new subject with no model yet:
# calib0 (1.5 s of mixed motion) and walk6 (0.5 s), both from unlabeled points
# (mc-synth's, as a triangulation would give them), and a config that names
# calib0's model, made from its points with human41 as the template.
make_subject_session() {
  local dir=$1
  mkdir -p "$dir" || return 1
  "$bin/mc-synth" -q --threads 1 --model human41 --motion mix --seed 11 --duration-s 1.5 \
    --points-out "$dir/calib0.m3d.h5" || return 1
  "$bin/mc-synth" -q --threads 1 --model human41 --motion walk --seed 6 --duration-s 0.5 \
    --points-out "$dir/walk6.m3d.h5" || return 1
  cp "$src/models/human41.yaml" "$dir/template.yaml" || return 1
  cat >"$dir/pipeline.conf" <<CONF
BIN = $bin
THREADS = 1
MODEL = calib0.subject.yaml
SUBJECT_TEMPLATE = template.yaml
SUBJECT_ARGS = --max-frames 40 --max-iterations 10
EXPORTS = bvh
CONF
}
