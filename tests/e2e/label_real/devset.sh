#!/bin/bash
# Issue 21's development set: every trial of devset.tsv (origin, commit, licence,
# system, marker set, rate, frames, motion) relabeled as figures.sh does it:
#   mc-import (the trial's labels) -> mc-calibrate subject (the template and the
#   trial's marker set: devset_markers/*.yaml on human41, or the CMU skeleton with
#   cmu_bvh.markers41.yaml) -> per seed: mc-import --as-points --shuffle, 5 % drops,
#   3 % ghosts -> mc-label -> mc-eval, and wrong_runs.py for the wrong runs.
# Markers in the table's "exclude" column (not on the body, or virtual) are left
# out first (mc-export to TRC, devset_drop_markers.py).
#
#   tests/e2e/label_real/devset.sh [BUILD_DIR] [SEEDS] [TRIALS]
#   (default build, "1 2 3 4 5", every trial; the files under $MC_DEVSET, default
#   ../shared/data/devset, or tests/data/; a trial whose file is absent is skipped)
#   DEVSET_SUMMARY=out.tsv also writes one summary row per trial there.
#   DEVSET_CALIBRATION_ONLY=1: only the calibrations, one line per trial (links-only
#   markers, residual RMS on the fitted and on all frames, the worst markers, the joint
#   limits the calibration widened).
#   DEVSET_FETCH_FROM=DIR first writes each absent file from a clone of its source repo
#   (DIR/owner+name/repo, a bare mirror, or DIR/name/.git) at the table's commit.
#
# Per seed: correct % of the marker-frames with a point (the issue's figure), of
# all visible marker-frames, wrong, unlabeled, mc-eval's longest swap, the longest
# run of frames a marker holds a wrong point (wrong_runs.py: another marker's, a
# ghost, or a point while its own is missing), the markers with a wrong run
# (name:longest), mc-label's seconds.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../../.." && pwd)
bin=$(cd "${1:-$root/build}" && pwd)/bin
seeds=${2:-"1 2 3 4 5"}
only=${3:-}
devset=${MC_DEVSET:-$root/../shared/data/devset}
shared=${MC_SHARED_DATA:-$root/../shared/data}
models=$root/models
summary=${DEVSET_SUMMARY:-/dev/null}
work=$(mktemp -d "${TMPDIR:-/tmp}/devset.XXXXXX")
trap 'rm -rf "$work"' EXIT
cd "$work"
source "$here/relabel_lib.sh"

printf 'id\tframes\trate_hz\tmarkers\tseeds\tmean\tmin\tmax\tseeds_ge_99.9\tlongest_wrong_run\tlongest_swap\twrong_markers\tcalib_rms_mm\tlabel_s\tnote\n' > "$summary"
note_row() {  # id frames rate markers note
  printf '%s\t%s\t%s\t%s\t0\t\t\t\t\t\t\t\t\t\t%s\n' "$@" >> "$summary"
  printf '%-18s %s\n' "$1" "$5"
}

# Longest wrong run and the markers with wrong runs (name:longest), from wrong_runs.py.
runs() {  # labels points
  /usr/bin/python3 "$here/wrong_runs.py" "$1" "$2" | awk '
    $2 == "WRONG" { n = substr($5, 2, length($5) - 2) + 0; if (n > best[$1]) best[$1] = n; if (n > top) top = n }
    END { s = ""; for (m in best) s = s (s == "" ? "" : ",") m ":" best[m]; print top + 0, (s == "" ? "-" : s) }'
}

printf '%-18s %4s %9s %8s %6s %6s %5s %5s %7s  %s\n' trial seed with_pt correct wrong unlab swap wrun seconds wrong_markers
while IFS=$'\t' read -r -u 3 id file source commit path licence system markerset file_up exclude rate frames nmark seconds motion; do
  [[ -z "$id" || "$id" == \#* || "$id" == id ]] && continue
  [[ -n "$only" && " $only " != *" $id "* ]] && continue
  case "$file" in tests/data/*) src=$root/$file ;; *) src=$devset/$file ;; esac
  if [ ! -f "$src" ] && [ -n "${DEVSET_FETCH_FROM:-}" ]; then  # a clone or bare mirror of the source repo
    for g in "$DEVSET_FETCH_FROM/${source/\//+}/repo" "$DEVSET_FETCH_FROM/${source/\//+}/repo/.git" \
      "$DEVSET_FETCH_FROM/${source#*/}/.git"; do
      if [ -d "$g" ] && mkdir -p "$(dirname "$src")" && git --git-dir="$g" show "$commit:$path" > "$src.part" 2>/dev/null; then
        mv "$src.part" "$src"; break
      fi
      rm -f "$src.part"
    done
  fi
  if [ ! -f "$src" ]; then note_row "$id" "$frames" "$rate" "$nmark" "skipped: $src absent (fetch it: $source $commit $path)"; continue; fi
  up=(); [ "$file_up" != - ] && up=(--file-up "$file_up")
  rm -f ./*.h5 ./*.yaml ./*.json ./*.trc
  if ! "$bin/mc-import" -q "$src" -o full.labels.h5 --strip-subject-prefix "${up[@]}" 2> err.txt; then
    note_row "$id" "$frames" "$rate" "$nmark" "mc-import fails: $(head -c 200 err.txt | tr '\n' ' ')"; continue
  fi
  if [ "$exclude" != - ]; then  # the trial without the excluded markers, as a Y-up TRC
    if ! { "$bin/mc-export" -q full.labels.h5 -o full.trc &&
      /usr/bin/python3 "$here/devset_drop_markers.py" full.trc trial.trc "$exclude" &&
      "$bin/mc-import" -q trial.trc -o full.labels.h5; } 2> err.txt; then
      note_row "$id" "$frames" "$rate" "$nmark" "leaving out $exclude fails: $(head -c 200 err.txt | tr '\n' ' ')"; continue
    fi
    src=$work/trial.trc; up=()
  fi
  nmark=$(/usr/bin/python3 -c "import h5py; print(len(h5py.File('full.labels.h5')['labels/marker_names']))")
  if [ "$markerset" = cmu41 ]; then
    template=$shared/motion/cmu_131_01.bvh; markers=$models/cmu_bvh.markers41.yaml
    if [ ! -f "$template" ]; then note_row "$id" "$frames" "$rate" "$nmark" "skipped: $template absent"; continue; fi
  else
    template=$models/human41.yaml; markers=$here/devset_markers/$markerset.yaml
  fi
  if ! "$bin/mc-calibrate" -q subject "$template" --markers "$markers" --trial full.labels.h5 -o subject.yaml \
    --report-out calib.json --max-frames 100 --max-iterations 20 --threads 2 2> err.txt; then
    note_row "$id" "$frames" "$rate" "$nmark" "mc-calibrate subject fails: $(head -c 300 err.txt | tr '\n' ' ')"; continue
  fi
  rms=$(/usr/bin/python3 -c "import json; print('%.1f' % (1e3 * json.load(open('calib.json'))['all_frames_rms_m']))")
  if [ -n "${DEVSET_CALIBRATION_ONLY:-}" ]; then  # the calibration's figures, no relabeling
    /usr/bin/python3 - "$id" calib.json <<'EOF'
import json, sys
j = json.load(open(sys.argv[2]))
m = j['markers']
links_only = sum(x['template_offset_m'] is None for x in m)
worst = sorted(m, key=lambda x: -(x['rms_m'] or 0))[:3]
widened = ','.join('%s.%s' % (w['coordinate'], w['side']) for w in j.get('widened_limits', [])) or '-'
print('%-18s links-only %2d of %2d  fitted frames %5.1f mm  all frames %5.1f mm (max %6.1f)  worst: %s  limits widened: %s' % (
    sys.argv[1], links_only, len(m), 1e3 * j['calibration_rms_m'], 1e3 * j['all_frames_rms_m'],
    1e3 * j['all_frames_max_m'], ' '.join('%s %.0f' % (x['name'], 1e3 * x['rms_m']) for x in worst), widened))
EOF
    continue
  fi
  rates=(); wrun=0; swap=0; wrong_all=""; t_all=0
  for seed in $seeds; do
    read -ra damage <<< "$(relabel_damage_args "$seed")"
    "$bin/mc-import" -q "$src" -o trial.m3d.h5 --strip-subject-prefix "${up[@]}" "${damage[@]}"
    rm -f out.labels.h5
    t0=$(date +%s.%N)
    if ! "$bin/mc-label" -q trial.m3d.h5 --model subject.yaml --up z -o out.labels.h5 2> err.txt; then
      printf '%-18s %4s  mc-label fails: %s\n' "$id" "$seed" "$(relabel_failure err.txt)"
      rates+=(0); wrong_all+=" failed:$seed"; continue
    fi
    t=$(echo "$(date +%s.%N) - $t0" | bc)
    read -r correct wrong unlab _ smax _ with_pt <<< "$(relabel_eval out.labels.h5)"
    read -r run who <<< "$(runs out.labels.h5 trial.m3d.h5)"
    printf '%-18s %4s %8s%% %7s%% %6d %6d %5d %5d %7.1f  %s\n' "$id" "$seed" "$with_pt" "$correct" "$wrong" "$unlab" \
      "$smax" "$run" "$t" "$who"
    rates+=("$with_pt"); ((run > wrun)) && wrun=$run; ((smax > swap)) && swap=$smax
    [ "$who" != - ] && wrong_all+=" $who"
    t_all=$(echo "$t_all + $t" | bc)
  done
  /usr/bin/python3 - "$id" "$frames" "$rate" "$nmark" "$wrun" "$swap" "$rms" "$t_all" "$wrong_all" "${rates[@]}" >> "$summary" <<'EOF'
import sys
id_, frames, rate, nmark, wrun, swap, rms, t, wrong = sys.argv[1:10]
r = [float(x) for x in sys.argv[10:]]
best = {}
failed = []
for item in wrong.replace(',', ' ').split():
    if item.startswith('failed:'):
        failed.append(item[7:])
        continue
    m, _, n = item.rpartition(':')
    best[m] = max(best.get(m, 0), int(n))
who = ','.join('%s:%d' % kv for kv in sorted(best.items(), key=lambda kv: (-kv[1], kv[0]))) or '-'
note = 'mc-label stops on seed %s (counted as 0 %%)' % ', '.join(failed) if failed else ''
print('\t'.join([id_, frames, rate, nmark, str(len(r)), '%.3f' % (sum(r) / len(r)), '%.3f' % min(r), '%.3f' % max(r),
                 str(sum(x >= 99.9 for x in r)), wrun, swap, who, rms,
                 '%.1f' % (float(t) / max(1, len(r) - len(failed))), note]))
EOF
  printf '%-18s  calibration rms %s mm; longest wrong run %s, longest swap %s\n' "$id" "$rms" "$wrun" "$swap"
done 3< "$here/devset.tsv"
