#!/usr/bin/env bash
#SBATCH --job-name=mc-pipeline
#SBATCH --cpus-per-task=1
#
# One task of a SLURM job array: a chunk of trials from a trial list through
# scripts/pipeline.mk (the same rules, so the same commands and outputs, as
# `make -f scripts/pipeline.mk`). Usually submitted by scripts/slurm/submit.
#
#   sbatch --array=0-9 scripts/slurm/pipeline.sbatch LIST [GOAL] [SETTING=VALUE ...]
#   SLURM_ARRAY_TASK_ID=3 bash scripts/slurm/pipeline.sbatch LIST [GOAL] ...  # by hand, no SLURM
#
# LIST     the trial list: one trial per line, its path without the stage
#          suffix (/data/s1/trial03 for /data/s1/trial03.frames.h5); relative
#          paths are relative to the list's directory; blank lines and lines
#          starting with '#' are ignored. Task N takes trials N*CHUNK to
#          N*CHUNK+CHUNK-1 (0-based, in list order).
# GOAL     a pipeline.mk goal: all (default), subjects, centroids, points,
#          labels, pose, exports.
# SETTING=VALUE  passed to make (THREADS=2, BIN=/opt/mocap/bin, ...).
#
# Environment: MC_CHUNK (trials per task, default 1), MC_JOBS (make -j within
# the task, default SLURM_CPUS_PER_TASK or 1), MC_ROOT (the checkout holding
# scripts/pipeline.mk; needed under sbatch, which runs a copy of this script,
# unless SLURM_SUBMIT_DIR is the checkout; submit sets it).
#
# Exit status: 0 when every trial of the chunk succeeded, 1 when some failed
# (the log names each, with the stage and the tool's message), 2 on a usage
# error.
set -uo pipefail

usage() {
  sed -n '/^#   sbatch/,/^#   SLURM_ARRAY/p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//' >&2
  echo "error: $*" >&2
  exit 2
}

if [[ -n "${MC_ROOT:-}" ]]; then
  root=$MC_ROOT
elif [[ -f "$(dirname "${BASH_SOURCE[0]}")/../pipeline.mk" ]]; then
  root=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
elif [[ -n "${SLURM_SUBMIT_DIR:-}" && -f "$SLURM_SUBMIT_DIR/scripts/pipeline.mk" ]]; then
  root=$SLURM_SUBMIT_DIR
else
  echo "error: cannot find scripts/pipeline.mk: set MC_ROOT to the mocap checkout" \
    "(scripts/slurm/submit does), or submit from the checkout's top directory" >&2
  exit 2
fi
pipeline_mk=$root/scripts/pipeline.mk
[[ -f $pipeline_mk ]] || { echo "error: MC_ROOT=$root has no scripts/pipeline.mk" >&2; exit 2; }

(($# >= 1)) || usage "no trial list given"
list=$1
shift
goal=all
if (($# >= 1)) && [[ $1 != *=* ]]; then
  goal=$1
  shift
fi
case $goal in
  all | subjects | centroids | points | labels | pose | exports) ;;
  *) usage "unknown goal '$goal' (all, subjects, centroids, points, labels, pose or exports)" ;;
esac
for setting in "$@"; do
  [[ $setting == [A-Za-z_]*=* ]] || usage "'$setting' is not SETTING=VALUE"
done
[[ -f $list ]] || { echo "error: trial list $list does not exist (scripts/slurm/submit writes one)" >&2; exit 2; }
[[ -n "${SLURM_ARRAY_TASK_ID:-}" ]] ||
  usage "SLURM_ARRAY_TASK_ID is not set: submit with sbatch --array, or set it to run one task by hand"
task=$SLURM_ARRAY_TASK_ID
chunk=${MC_CHUNK:-1}
jobs=${MC_JOBS:-${SLURM_CPUS_PER_TASK:-1}}
[[ $task =~ ^[0-9]+$ ]] || usage "SLURM_ARRAY_TASK_ID=$task is not a task number"
[[ $chunk =~ ^[1-9][0-9]*$ ]] || usage "MC_CHUNK=$chunk is not a positive number"
[[ $jobs =~ ^[1-9][0-9]*$ ]] || usage "MC_JOBS=$jobs is not a positive number"

list_dir=$(cd "$(dirname "$list")" && pwd)
mapfile -t trials < <(grep -vE '^[[:space:]]*(#|$)' "$list")
first=$((task * chunk))
if ((first >= ${#trials[@]})); then
  echo "error: task $task of $chunk trial(s) each starts at trial $((first + 1)), but $list lists" \
    "${#trials[@]}: submit --array=0-$(((${#trials[@]} + chunk - 1) / chunk - 1))" >&2
  exit 2
fi
mine=("${trials[@]:first:chunk}")

echo "mc-pipeline task $task${SLURM_ARRAY_JOB_ID:+ of job array $SLURM_ARRAY_JOB_ID} on $(hostname)" \
  "at $(date -u +%Y-%m-%dT%H:%M:%SZ): goal $goal, ${#mine[@]} trial(s) from $list, make -j $jobs"

# Consecutive trials of one session go to one make (-j runs them side by side).
status=0
run_make() {
  local dir=$1
  shift
  echo "== $dir: $*"
  make -f "$pipeline_mk" --no-print-directory -k -j "$jobs" DIR="$dir" TRIALS="$*" \
    "${settings[@]}" "$goal" || status=1
}
settings=("$@")
group_dir=""
group=()
for line in "${mine[@]}"; do
  line=${line%/}
  [[ $line == /* ]] || line=$list_dir/$line
  dir=$(dirname "$line")
  name=$(basename "$line")
  if [[ $dir != "$group_dir" && ${#group[@]} -gt 0 ]]; then
    run_make "$group_dir" "${group[@]}"
    group=()
  fi
  group_dir=$dir
  group+=("$name")
done
run_make "$group_dir" "${group[@]}"

echo "mc-pipeline task $task done at $(date -u +%Y-%m-%dT%H:%M:%SZ): $([[ $status == 0 ]] && echo ok || echo 'some trials FAILED (above)')"
exit $status
