#!/usr/bin/env bash
# scripts/pipeline.mk over a session of synthesized trials, one of them broken:
# make -j -k finishes the good ones, reports the broken one (stage, message,
# log) and leaves no file of it; provenance names no directory; the config,
# calibration and model are prerequisites; a failing tool leaves nothing under
# the target's name; the SLURM task script run by hand (no SLURM) makes the
# same files as make; a new subject's model is made from its calibration
# trial's points before any trial is labeled with it (and submit --dry-run
# puts it in an array of its own first). Run by ctest (MC_SOURCE_DIR, MC_BIN_DIR).
source "$(dirname "$0")/common.sh"

work=$(mktemp -d "${TMPDIR:-/tmp}/mc-batch-make.XXXXXX")
trap 'rm -rf "$work"' EXIT
make_session "$work" || { echo "error: mc-synth failed" >&2; exit 1; }
s=$work/session
fill_session "$work" "$s" || exit 1
good=(arms3 squat2 turn4 walk1)

attr() {  # attr FILE NAME: a root attribute of a stage file, from the table read below
  grep -F "$(basename "$1") $2=" <<<"$attributes" | head -n 1 | cut -d= -f2-
}
read_attributes() {  # every root attribute of the session's stage files, one python run
  attributes=$(/usr/bin/python3 -c '
import glob, h5py, os, sys
for path in sorted(glob.glob(os.path.join(sys.argv[1], "*.h5"))):
    try:
        f = h5py.File(path, "r")
    except OSError:
        continue
    for key, value in f.attrs.items():
        text = value if isinstance(value, str) else " ".join(str(v) for v in getattr(value, "flat", [value]))
        print(f"{os.path.basename(path)} {key}={text}")' "$1")
}

# ---- The whole session, two trials at a time, keep going past failures.
out=$("${pipeline[@]}" -j 2 -k DIR="$s/" 2>&1)
status=$?
echo "$out"
check "make -k exits non-zero when a trial failed" test "$status" -ne 0
check "the summary names the broken trial, the stage and the tool" \
  contains "$out" "FAILED broken5: centroid \(mc-centroid, exit status 1\), log $s/logs/broken5.centroid.log"
check "the summary quotes the tool's message naming the file and what is wrong" \
  contains "$out" "mc-centroid: error: broken5.frames.h5: the file is truncated"
check "the summary counts 4 done and 1 failed" contains "$out" "5 trial\(s\) up to 'exports': 4 done, 1 failed, 0 not made"
check "the summary comes last" contains "$(echo "$out" | grep -v '^make: ' | tail -n 2 | head -n 1)" "4 done, 1 failed"
for t in "${good[@]}"; do
  for f in $(outputs_of "$t"); do
    check "$t: $f made" test -s "$s/$f"
  done
done
check "trials from frames keep their intermediate files" test -s "$s/walk1.c2d.h5" -a -s "$s/walk1.m3d.h5"
check "the broken trial has no centroids file" test ! -e "$s/broken5.c2d.h5"
check "the broken trial's log keeps the tool's message" grep -q "truncated" "$s/logs/broken5.centroid.log"
check "no temporary file left in the session" test -z "$(find "$s" -maxdepth 1 -name '.*tmp*')"

# ---- Provenance: the tool by name, files relative to the session.
read_attributes "$s"
check "command_line names no directory" \
  test "$(attr "$s/walk1.m3d.h5" command_line)" = "mc-triangulate walk1.c2d.h5 -o walk1.m3d.h5 --threads 1 --calibration calib.yaml"
check "inputs are relative to the session" test "$(attr "$s/walk1.m3d.h5" inputs)" = "walk1.c2d.h5 calib.yaml"
check "a trial setting applies to its trial" contains "$(attr "$s/arms3.c2d.h5" command_line)" "--threshold 30$"
check "... and to no other" test "$(attr "$s/walk1.c2d.h5" command_line)" = "mc-centroid walk1.frames.h5 -o walk1.c2d.h5 --threads 1"
check "a session setting applies to every trial" contains "$(attr "$s/turn4.pose.h5" command_line)" "--prior-weight 1e-6$"

# ---- Up to date, and the prerequisites.
check "a second make has nothing to do for the good trials" \
  "${pipeline[@]}" -q DIR="$s" TRIALS="${good[*]}" build-exports
plan=$("${pipeline[@]}" -n DIR="$s" TRIALS="walk1" build-exports)
check "... nor for one of them alone" test -z "$(grep mc- <<<"$plan")"
touch "$s/subject.yaml"
plan=$("${pipeline[@]}" -n DIR="$s" TRIALS="walk1" build-exports)
check "a newer subject model labels again" contains "$plan" "mc-label walk1.m3d.h5 --model subject.yaml"
check "... but does not triangulate again" test -z "$(grep mc-triangulate <<<"$plan")"
touch -r "$s/walk1.frames.h5" "$s/subject.yaml"  # older again
touch "$s/calib.yaml"
plan=$("${pipeline[@]}" -n DIR="$s" TRIALS="walk1 turn4" build-exports)
check "a newer calibration re-triangulates" contains "$plan" "mc-triangulate walk1.c2d.h5"
check "... but does not find the centroids again" test -z "$(grep mc-centroid <<<"$plan")"
check "... and touches no trial that started at labels" test -z "$(grep turn4 <<<"$plan")"
touch "$s/pipeline.conf"
plan=$("${pipeline[@]}" -n DIR="$s" TRIALS="walk1" build-exports)
check "a newer config rebuilds from the first stage" contains "$plan" "mc-centroid walk1.frames.h5"
"${pipeline[@]}" -s DIR="$s" TRIALS=walk1 >/dev/null 2>&1
check "the rebuilt trial is complete again" "${pipeline[@]}" -q DIR="$s" TRIALS=walk1 build-exports

# ---- Settings and directories that are wrong.
out=$("${pipeline[@]}" DIR="$work/nowhere" 2>&1)
check "a missing DIR is named" contains "$out" "DIR=$work/nowhere: no such directory"
out=$("${pipeline[@]}" 2>&1)
check "no DIR says how to give one" contains "$out" "DIR is not set"
out=$(DIR="$s" "${pipeline[@]}" list 2>&1)
check "DIR from the environment is refused" contains "$out" "DIR comes from the environment"
out=$("${pipeline[@]}" DIR="$s" TRIALS=nosuch 2>&1)
check "an unknown trial is named" contains "$out" "TRIALS names nosuch, but $s has no"
out=$("${pipeline[@]}" DIR="$s" CONFIG="$work/none.conf" 2>&1)
check "a missing CONFIG is named" contains "$out" "CONFIG=$work/none.conf: no such file"
out=$("${pipeline[@]}" -s DIR="$s" CONFIG="$src/scripts/pipeline.conf.example" list 2>&1)
check "the example config is a valid config" contains "$out" "^walk1 \(from walk1.frames.h5\)$"
mkdir -p "$work/nomodel"
cp "$s/walk1.m3d.h5" "$work/nomodel/"
out=$("${pipeline[@]}" DIR="$work/nomodel" BIN="$bin" labels 2>&1)
check "the labels stage without MODEL says what to set" \
  contains "$out" "label: no subject model: set MODEL = SUBJECT.yaml in $work/nomodel/pipeline.conf"
check "... and the report lists it" contains "$out" "FAILED walk1: label: no subject model"

# ---- A tool that fails after writing part of its output leaves nothing.
mkdir -p "$work/fake" "$work/crash"
cat >"$work/fake/mc-centroid" <<'TOOL'
#!/bin/sh
echo "half an HDF5 file" >"$3"
echo "mc-centroid: error: simulated failure after writing part of $3" >&2
exit 1
TOOL
chmod +x "$work/fake/mc-centroid"
cp "$s/walk1.frames.h5" "$work/crash/"
out=$("${pipeline[@]}" DIR="$work/crash" BIN="$work/fake" centroids 2>&1)
check ".DELETE_ON_ERROR removes a failed stage's partial output" test ! -e "$work/crash/walk1.c2d.h5"
check "... and the report quotes the failure" contains "$out" "simulated failure after writing part of walk1.c2d.h5"

# ---- The SLURM task script by hand (no SLURM), two trials per task, on a
# fresh copy of the session without arms3's own setting: the same outputs as
# make for every trial but arms3, which differs (a check that compare-outputs
# sees a difference).
s2=$work/by-hand
fill_session "$work" "$s2" || exit 1
sed -i '/^arms3\./d' "$s2/pipeline.conf"
out=$("$src/scripts/slurm/submit" --dry-run --chunk 2 "$s2" 2>&1)
echo "$out"
list=$s2/slurm/trials.txt
check "submit --dry-run writes the trial list" test "$(cat "$list" 2>/dev/null)" = "$(printf '%s\n' "$s2"/{arms3,broken5,squat2,turn4,walk1})"
check "submit --dry-run prints the array" contains "$out" "--array=0-2 .*pipeline.sbatch $list all"
check "submit says how to follow progress" contains "$out" "follow: +squeue -j "
check "... and where the task logs are" contains "$out" "tail -f $s2/slurm/logs/"
for task in 0 1; do  # task 2 (walk1) would only repeat what task 1 shows
  SLURM_ARRAY_TASK_ID=$task MC_CHUNK=2 bash "$src/scripts/slurm/pipeline.sbatch" "$list" \
    >"$work/task$task.log" 2>&1
  echo "task $task: exit status $?" >>"$work/task$task.log"
  cat "$work/task$task.log"
done
check "task 0 (arms3, broken5) fails" grep -q "exit status 1$" "$work/task0.log"
check "... naming the broken trial" grep -q "FAILED broken5: centroid" "$work/task0.log"
check "task 1 (squat2, turn4) succeeds" grep -q "exit status 0$" "$work/task1.log"
out=$(SLURM_ARRAY_TASK_ID=3 MC_CHUNK=2 bash "$src/scripts/slurm/pipeline.sbatch" "$list" 2>&1)
check "a task past the list is refused with the right --array" contains "$out" "submit --array=0-2"
out=$("${compare[@]}" "$s" "$s2" squat2 turn4 2>&1)
echo "$out"
check "the task script makes the same files as make -j" contains "$out" "in both, 0 difference\(s\)"
out=$("${compare[@]}" "$s" "$s2" arms3 2>&1)
check "compare-outputs finds a different setting's output" contains "$out" "arms3.c2d.h5: / attribute 'command_line' differs"
check "... and its data" contains "$out" "arms3.c2d.h5: /centroids/.* data differs"
out=$(bash "$src/scripts/slurm/report" "$list" 2>&1)
check "report over the list names the broken trial" contains "$out" "FAILED broken5: centroid"
check "... and the trial no task ran" contains "$out" "not made walk1: missing walk1.pose.h5"


# ---- A new subject: MODEL names calib0's model, made from its unlabeled points
# first, then every trial labeled with it.
n=$work/newsubject
make_subject_session "$n" || { echo "error: mc-synth failed" >&2; exit 1; }
out=$("${pipeline[@]}" DIR="$n" subject-paths 2>&1)
check "subject-paths names the calibration trial" test "$out" = "$n/calib0"
check "... and nothing in a session whose model is given" test -z "$("${pipeline[@]}" DIR="$s" subject-paths)"
out=$("${pipeline[@]}" -k DIR="$n/" SUBJECT_TEMPLATE= labels 2>&1)
echo "$out"
check "without a template the subject is not made" test ! -e "$n/calib0.subject.yaml"
check "... and make says which setting to give" contains "$out" \
  "subject: calib0.subject.yaml is absent: set SUBJECT_TEMPLATE = TEMPLATE.yaml"
check "... and the summary names it" contains "$out" "FAILED calib0: subject"
check "... and labels nothing" test ! -e "$n/walk6.labels.h5"
out=$("${pipeline[@]}" -j 2 -k DIR="$n/" 2>&1)
status=$?
echo "$out"
check "make makes the subject, then labels and solves both trials" test "$status" -eq 0
check "... calibrating from calib0's points with the template" contains "$out" \
  "^\[calib0\] mc-calibrate subject template.yaml --points calib0.m3d.h5 -o calib0.subject.yaml"
first_label=$(grep -n 'mc-label' <<<"$out" | head -n 1 | cut -d: -f1)
calibrate=$(grep -n 'mc-calibrate' <<<"$out" | head -n 1 | cut -d: -f1)
check "... before any labeling" test -n "$first_label" -a "${calibrate:-999}" -lt "${first_label:-0}"
check "... and labels walk6 with it" contains "$out" "\[walk6\] mc-label walk6.m3d.h5 --model calib0.subject.yaml"
check "... the earlier failure cleared" test ! -e "$n/logs/calib0.subject.failed"
check "... the summary counts 2 done" contains "$out" "2 trial\(s\) up to 'exports': 2 done, 0 failed"
for t in calib0 walk6; do
  rate=$("$bin/mc-eval" -q --json "$n/$t.labels.h5" 2>/dev/null |
    /usr/bin/python3 -c 'import json, sys; print(json.load(sys.stdin)["correct_rate_with_point"])')
  check "$t labeled right with the model found (correct $rate)" \
    /usr/bin/python3 -c "import sys; sys.exit(0 if float('${rate:-0}') >= 0.999 else 1)"
done
out=$("${pipeline[@]}" DIR="$n/" subjects 2>&1)
check "the subjects goal finds the model up to date" contains "$out" "up to 'subjects': 2 done, 0 failed"
check "... and runs nothing" test -z "$(grep 'mc-calibrate' <<<"$out")"

out=$("$src/scripts/slurm/submit" --dry-run --chunk 2 "$n" SUBJECT_ARGS=--max-iterations=5 2>&1)
echo "$out"
check "submit --dry-run lists the subject models to make first" \
  test "$(cat "$n/slurm/subjects.txt" 2>/dev/null)" = "$n/calib0"
check "... as an array of its own, one model per task" \
  contains "$out" "--array=0-0 --job-name=mc-subject .*pipeline.sbatch $n/slurm/subjects.txt subjects SUBJECT_ARGS=--max-iterations=5"
check "... which the trials' array waits for" \
  contains "$out" "--array=0-0 --job-name=mc-pipeline .*--dependency=afterok:JOB_mc-subject --kill-on-invalid-dep=yes"
out=$("$src/scripts/slurm/submit" --dry-run "$s" 2>&1)
check "a session whose model is given gets no subject array" test -z "$(grep mc-subject <<<"$out")"

finish
