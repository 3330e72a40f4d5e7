#!/usr/bin/env bash
# scripts/slurm/ on a real single-node SLURM cluster that the test starts
# (munged, slurmctld, slurmd from Debian's packages, everything in a temp dir)
# and stops again by pid, also when a check fails: the session's trials (one
# of them broken) go through scripts/slurm/submit --split --wait (two job
# arrays chained by --dependency=aftercorr); every good trial's files must
# equal those of make -j on a copy of the session, apart from provenance
# timestamps; the broken trial must be reported with its stage and the tool's
# message, and its second-stage task cancelled. Then a new subject's session
# (MODEL = calib0.subject.yaml, made from calib0's points): its model is made
# by an array of its own before the trials' array, which labels with it and
# gives the files make -j gives. Run by ctest.
source "$(dirname "$0")/common.sh"

((EUID == 0)) || skip "not root: the test cluster runs munged as user munge and slurmd as root"
for tool in munged slurmctld slurmd sbatch squeue sinfo scontrol setpriv; do
  command -v "$tool" >/dev/null ||
    skip "$tool is missing: install slurm-wlm and munge (scripts/install-deps)"
done
id munge >/dev/null 2>&1 || skip "there is no user munge (Debian's munge package makes it)"

work=$(mktemp -d "${TMPDIR:-/tmp}/mc-batch-slurm.XXXXXX")
chmod 0711 "$work"  # munged (user munge) must pass through to its directory
source "$src/tests/e2e/batch/slurm_cluster.sh"
cleanup() {
  slurm_cluster_stop
  rm -rf "$work"
}
trap cleanup EXIT
trap 'exit 1' INT TERM
submitted_job() {  # submitted_job WHAT OUTPUT: the id submit printed for "...: WHAT..."
  sed -n "s/^submitted job array \([0-9]*\): $1.*/\1/p" <<<"$2"
}

slurm_cluster_start "$work/cluster" || { echo "error: the test cluster did not start" >&2; exit 1; }
cluster_pids=("${slurm_cluster_pids[@]}")
echo "ok: cluster up (munged, slurmctld, slurmd: pids ${cluster_pids[*]}; SLURM_CONF=$SLURM_CONF)"

make_session "$work" || { echo "error: mc-synth failed" >&2; exit 1; }
fill_session "$work" "$work/by-make" || exit 1
fill_session "$work" "$work/by-slurm" || exit 1
good=(arms3 squat2 turn4 walk1)

# The reference: make -j over one copy.
"${pipeline[@]}" -j 2 -k DIR="$work/by-make/" >"$work/make.log" 2>&1
check "make -j -k fails for the broken trial" test $? -ne 0

# The cluster: the other copy, as two chained arrays, waiting for the end.
out=$("$src/scripts/slurm/submit" --split --wait "$work/by-slurm" 2>&1)
status=$?
echo "$out"
check "submit --wait exits 1 when a trial failed" test "$status" -eq 1
first=$(submitted_job 'centroids and points' "$out")
second=$(submitted_job 'labels, pose and exports' "$out")
check "two job arrays were submitted" test -n "$first" -a -n "$second"
check "submit says how to follow progress" contains "$out" "follow: +squeue -j $first,$second"
check "the summary names the broken trial, its stage and log" \
  contains "$out" "FAILED broken5: centroid \(mc-centroid, exit status 1\), log $work/by-slurm/logs/broken5.centroid.log"
check "... and the tool's message naming the file" contains "$out" "mc-centroid: error: broken5.frames.h5: the file is truncated"
check "the summary counts 4 done, 1 failed" contains "$out" "5 trial\(s\) up to 'exports': 4 done, 1 failed, 0 not made"

logs=$work/by-slurm/slurm/logs
for task in 0 1 2 3 4; do
  check "first array, task $task has its log" test -s "$logs/mc-points-${first}_$task.out"
done
check "the broken trial's task log names it" grep -q "FAILED broken5: centroid" "$logs/mc-points-${first}_1.out"
# broken5 is task 1 (the list is sorted): its second-stage task never ran.
# (Finished jobs leave slurmctld's memory within seconds here: MinJobAge=4.)
check "the broken trial's second-stage task was cancelled (dependency never satisfied)" \
  grep -qE "_kill_dependent: .*cancelling JobId=${second}_1\(" "$work/cluster/log/slurmctld.log"
check "... and wrote no log" test ! -e "$logs/mc-finish-${second}_1.out"
for task in 0 2 3 4; do
  check "second array, task $task ran" test -s "$logs/mc-finish-${second}_$task.out"
done
check "every task of the second array but the broken trial's exited 0" \
  test "$(grep -cE "_job_complete: JobId=${second}_[0234]\([0-9]+\) WEXITSTATUS 0" \
    "$work/cluster/log/slurmctld.log")" = 4
for t in "${good[@]}"; do
  for f in $(outputs_of "$t"); do
    check "$t: $f made on the cluster" test -s "$work/by-slurm/$f"
  done
done
check "the broken trial has no centroids file" test ! -e "$work/by-slurm/broken5.c2d.h5"

out=$("${compare[@]}" "$work/by-make" "$work/by-slurm" "${good[@]}" 2>&1)
echo "$out"
check "every good trial's files equal make -j's, apart from provenance timestamps" \
  contains "$out" "compare-outputs: [1-9][0-9]* file\(s\) in both, 0 difference\(s\)"

# A new subject: its model made from the calibration trial's points by an
# array of its own, which the trials' array waits for.
make_subject_session "$work/new-by-slurm" || { echo "error: mc-synth failed" >&2; exit 1; }
cp -r "$work/new-by-slurm" "$work/new-by-make"
"${pipeline[@]}" -j 2 -k DIR="$work/new-by-make/" >"$work/new-make.log" 2>&1
check "make -j makes the new subject's session" test $? -eq 0
out=$("$src/scripts/slurm/submit" --wait "$work/new-by-slurm" 2>&1)
status=$?
echo "$out"
check "submit --wait exits 0 when the subject and every trial are made" test "$status" -eq 0
subject_job=$(submitted_job 'the subject model(s) of 1 calibration trial(s)' "$out")
trials_job=$(submitted_job '2 trial(s)' "$out")
check "the subject model's array was submitted before the trials'" test -n "$subject_job" -a -n "$trials_job"
check "... its task made the model" grep -q "mc-calibrate subject template.yaml --points calib0.m3d.h5" \
  "$work/new-by-slurm/slurm/logs/mc-subject-${subject_job}_0.out"
# Had a trials' task started before the model was there, its make would have
# run mc-calibrate itself.
check "... and the trials' tasks waited for it: none made it again" \
  bash -c "! grep -q mc-calibrate $work/new-by-slurm/slurm/logs/mc-pipeline-${trials_job}_*.out"
check "... and labeled with it" grep -q "mc-label walk6.m3d.h5 --model calib0.subject.yaml" \
  "$work/new-by-slurm/slurm/logs/mc-pipeline-${trials_job}_1.out"
check "the summary counts 2 done" contains "$out" "2 trial\(s\) up to 'exports': 2 done, 0 failed"
out=$("${compare[@]}" "$work/new-by-make" "$work/new-by-slurm" calib0 walk6 2>&1)
echo "$out"
check "the new subject's trials equal make -j's" contains "$out" "in both, 0 difference\(s\)"
check "... and so does its model" cmp -s "$work/new-by-make/calib0.subject.yaml" "$work/new-by-slurm/calib0.subject.yaml"

slurm_cluster_stop
for pid in "${cluster_pids[@]}"; do
  check "daemon $pid stopped" bash -c "! kill -0 $pid 2>/dev/null"
done
finish
