#!/bin/bash
# A new subject from unlabeled points (issue 20), side by side with the
# calibration from the true labels: each real trial imported as damaged
# points (labels stripped, shuffled, 5 % dropped, 3 % ghosts) per seed;
#   points:  mc-calibrate subject TEMPLATE --points (no labels), its labels (--labels-out);
#   labels:  mc-calibrate subject TEMPLATE --trial (the undamaged file's labels),
#            then mc-label with that model;
#   found:   mc-calibrate subject TEMPLATE --trial (the labels the points path found);
# both scored by mc-eval against the files' own labels; offsets compared (points vs
# labels, points vs found: the points path's own solve, found vs labels: the data).
#
#   tests/e2e/label_real/figures_from_points.sh [BUILD_DIR] [SEEDS] [TRIALS]
#   (default build, "1 2 3 4 5", "pig_walk cmu_85_02"; also, from the dev set under
#   $MC_DEVSET, with its links-only marker sets: qualisys_gait (cgm2_49.yaml: 14 of 49
#   links-only), nick_squat (nick53.yaml: the forearms and hands links-only: the
#   --points path refuses it), nick_squat_rough (nick53.yaml with rough offsets for
#   those, the labeled calibration's rounded to 5 cm per axis: a user's rough guess),
#   qualisys_gait_mixed (its first 204 rows labeled, --trial, mixed with its last 204 as
#   --points: against --trial alone, then mc-label on those points))
set -euo pipefail
root=$(cd "$(dirname "$0")/../../.." && pwd)
bin=$(cd "${1:-$root/build}" && pwd)/bin
seeds=${2:-"1 2 3 4 5"}
trials=${3:-"pig_walk cmu_85_02"}
data=${MC_SHARED_DATA:-$root/../shared/data}
devset=${MC_DEVSET:-$root/../shared/data/devset}
here=$root/tests/e2e/label_real
models=$root/models
work=$(mktemp -d "${TMPDIR:-/tmp}/from_points.XXXXXX")
trap 'rm -rf "$work"' EXIT
cd "$work"
import() {  # FILE (under markers/ of the shared data, or a path) OUT [mc-import options]
  local file=$1; [[ "$file" == /* ]] || file=$data/markers/$file
  "$bin/mc-import" -q "$file" -o "$2" --strip-subject-prefix "${file_up[@]}" "${@:3}"
}
file_up=()
settings=(--max-frames 100 --max-iterations 20 --threads 1)
TIMEFORMAT='%R %U'  # the calibration's wall and CPU seconds (bash's time)

offsets() {  # a.json b.json -> the RMS difference of the markers' offsets (mm), then
  # gauge-free: after the rotation per link (about its joint) that best aligns
  # its markers' offsets (a link frame the data let turn, subject_gauge.h, is
  # not compared), and the distances between markers of one link
  /usr/bin/python3 -c "
import json, math, numpy as np
a = json.load(open('$1'))['markers']; b = json.load(open('$2'))['markers']
raw = [math.dist(x['offset_m'], y['offset_m']) for x, y in zip(a, b)]
links, turned, pairs = {}, [], []
for x, y in zip(a, b): links.setdefault(x['link'], []).append((x['offset_m'], y['offset_m']))
for v in links.values():
    p = np.array([t[0] for t in v]); q = np.array([t[1] for t in v])
    u, _, vt = np.linalg.svd(p.T @ q)
    r = vt.T @ np.diag([1, 1, np.sign(np.linalg.det(vt.T @ u.T))]) @ u.T
    turned += list(np.linalg.norm(p @ r.T - q, axis=1)) if len(v) > 1 else [abs(np.linalg.norm(p[0]) - np.linalg.norm(q[0]))]
    pairs += [abs(np.linalg.norm(p[i] - p[j]) - np.linalg.norm(q[i] - q[j])) for i in range(len(v)) for j in range(i + 1, len(v))]
rms = lambda v: 1e3 * math.sqrt(sum(e * e for e in v) / max(1, len(v)))
print('%.1f mm (turned per link %.1f, same-link distances %.1f)' % (rms(raw), rms(turned), rms(pairs)))"
}
rate() { "$bin/mc-eval" --json "$1" 2>/dev/null | /usr/bin/python3 -c "
import json, sys; j = json.load(sys.stdin); print('%.3f%% %d %d' % (100 * j['correct_rate'], j['wrong'], j['swap_max_frames']))"; }

run() {  # name template markers c3d [links given rough offsets]
  local name=$1 template=$2 markers=$3 c3d=$4 rough=${5:-}
  [[ " $trials " == *" $name "* ]] || return 0
  import "$c3d" "$name.labels.h5"
  "$bin/mc-calibrate" -q subject "$template" --markers "$markers" --trial "$name.labels.h5" \
    -o "$name.lab.yaml" --report-out "$name.lab.json" "${settings[@]}"
  if [ -n "$rough" ]; then  # the links-only markers on these links given rough offsets:
    # the labeled calibration's, rounded to 5 cm per axis (at most 2.5 cm off)
    /usr/bin/python3 - "$markers" "$name.lab.json" "$rough" "$name.rough.yaml" <<'EOF'
import json, re, sys
src, lab, links, out = sys.argv[1:]
off = {m['name']: m['offset_m'] for m in json.load(open(lab))['markers']}
lines = []
for line in open(src):
    m = re.match(r"(\s*- \{name: (\S+), link: (\S+))\}", line)
    if m and m.group(3) in links.split(','):
        line = '%s, offset: [%s]}\n' % (m.group(1), ', '.join('%.2f' % (0.05 * round(v / 0.05)) for v in off[m.group(2)]))
    lines.append(line)
open(out, 'w').write(''.join(lines))
EOF
    markers=$name.rough.yaml
  fi
  for seed in $seeds; do
    import "$c3d" "$name.m3d.h5" --as-points --shuffle --seed "$seed" --drop-fraction 0.05 --ghost-fraction 0.03
    if { time "$bin/mc-calibrate" -q subject "$template" --markers "$markers" --points "$name.m3d.h5" --up z \
      -o "$name.pts.yaml" --report-out "$name.pts.json" --labels-out "$name.pts.labels.h5" "${settings[@]}" 2>err.txt; } 2>seconds.txt; then
      "$bin/mc-label" -q "$name.m3d.h5" --model "$name.lab.yaml" --up z -o "$name.lab.labels.h5"
      # The labeled path's calibration on the labels the points path found: what
      # the points path's own solve adds, apart from the data (the damaged points).
      # (Not where the points path left links-only markers unlabeled: under 70 % of the set.)
      "$bin/mc-calibrate" -q subject "$template" --markers "$markers" --trial "$name.pts.labels.h5" \
        -o "$name.ptl.yaml" --report-out "$name.ptl.json" "${settings[@]}" 2>/dev/null ||
        cp "$name.pts.json" "$name.ptl.json"
      printf '%-9s %4s  points: %s  labels: %s  offsets %s; points vs --trial on its labels %s; that vs labels %s  rounds %s  windows kept %s  %s s wall, %s s CPU\n' "$name" "$seed" \
        "$(rate "$name.pts.labels.h5")" "$(rate "$name.lab.labels.h5")" \
        "$(offsets "$name.pts.json" "$name.lab.json")" \
        "$(offsets "$name.pts.json" "$name.ptl.json")" "$(offsets "$name.ptl.json" "$name.lab.json")" \
        "$(/usr/bin/python3 -c "import json; print(len(json.load(open('$name.pts.json'))['from_points']['rounds']))")" \
        "$(/usr/bin/python3 -c "import json; r = json.load(open('$name.pts.json'))['from_points']['rounds']
print(','.join('%d/%d' % (x['windows_kept'], x['windows']) for x in r if x.get('windows', 0) > 0) or '-')")" \
        $(cat seconds.txt)
      # The links-only markers the points path found (name, spread, offset vs the labeled
      # calibration's, mm) and those it left undetermined (placeholders marked *); the
      # labels of the markers with offsets alone, against the undamaged file's (within
      # 15 mm as mc-eval: correct of the marker-frames in the file, wrong).
      /usr/bin/python3 - "$name.pts.json" "$name.lab.json" "$name.pts.labels.h5" "$name.labels.h5" <<'EOF'
import json, math, sys
import h5py, numpy as np
p = json.load(open(sys.argv[1])); lab = {m['name']: m for m in json.load(open(sys.argv[2]))['markers']}
lo = p['from_points'].get('links_only', [])
if lo:
    found = ['%s %.0f/%.1f' % (m['name'], 1e3 * m['spread_m'], 1e3 * math.dist(m['offset_m'], lab[m['name']]['offset_m'])) for m in lo if m['found']]
    print('          links-only: %d of %d found (name spread/mm from labeled): %s; undetermined: %s' % (
        len(found), len(lo), ' '.join(found) or '-',
        ' '.join(m['name'] + ('*' if m.get('placeholder') else '') for m in lo if not m['found']) or '-'))
    skip = {m['name'] for m in lo}
    out, truth = h5py.File(sys.argv[3], 'r')['labels'], h5py.File(sys.argv[4], 'r')['labels']
    names, tnames = list(out['marker_names'].asstr()[:]), list(truth['marker_names'].asstr()[:])
    keep = [n for n in names if n not in skip and n in tnames]
    a = out['position'][:][:, [names.index(n) for n in keep]]
    b = truth['position'][:][:a.shape[0], [tnames.index(n) for n in keep]]
    there, labeled = ~np.isnan(b[..., 0]), ~np.isnan(a[..., 0])
    near = labeled & there & (np.linalg.norm(np.nan_to_num(a - b, nan=1.0), axis=2) <= 0.015)
    print('          the %d markers with offsets: %.3f %% correct, %d wrong (+%d labeled where the file has none)' % (
        len(keep), 100.0 * near.sum() / max(1, there.sum()), (labeled & there & ~near).sum(),
        (labeled & ~there).sum()))
EOF
    else
      printf '%-9s %4s  points: failed: %s\n' "$name" "$seed" "$(head -c 400 err.txt)"
    fi
  done
}
run_mixed() {  # name template markers c3d frames: --trial (the first FRAMES rows, labeled)
  # mixed with --points (the rows after them, damaged) against --trial alone then mc-label
  local name=$1 template=$2 markers=$3 c3d=$4 split=$5
  [[ " $trials " == *" $name "* ]] || return 0
  import "$c3d" "$name.full.labels.h5"
  "$bin/mc-export" -q "$name.full.labels.h5" --frames ":$split" -o "$name.a.c3d"
  "$bin/mc-export" -q "$name.full.labels.h5" --frames "$split:" -o "$name.b.c3d"
  import "$PWD/$name.a.c3d" "$name.a.labels.h5"
  { time "$bin/mc-calibrate" -q subject "$template" --markers "$markers" --trial "$name.a.labels.h5" \
    -o "$name.lab.yaml" --report-out "$name.lab.json" "${settings[@]}"; } 2>seconds_lab.txt
  "$bin/mc-calibrate" -q subject "$template" --markers "$markers" --trial "$name.full.labels.h5" \
    -o "$name.full.yaml" --report-out "$name.full.json" "${settings[@]}"  # the reference
  for seed in $seeds; do
    import "$PWD/$name.b.c3d" "$name.m3d.h5" --as-points --shuffle --seed "$seed" --drop-fraction 0.05 --ghost-fraction 0.03
    "$bin/mc-label" -q "$name.m3d.h5" --model "$name.lab.yaml" --up z -o "$name.lab.labels.h5"
    if { time "$bin/mc-calibrate" -q subject "$template" --markers "$markers" --trial "$name.a.labels.h5" \
      --points "$name.m3d.h5" --up z -o "$name.mix.yaml" --report-out "$name.mix.json" \
      --labels-out "$name.mix.labels.h5" "${settings[@]}" 2>err.txt; } 2>seconds.txt; then
      printf '%-9s %4s  --trial rows :%s + --points rows %s: %s  --trial alone, mc-label: %s  offsets: mixed vs --trial alone %s; vs --trial on all rows (true labels): mixed %s, --trial alone %s  labelings %s  links-only labeled %s  %s s wall, %s s CPU (--trial alone %s s CPU)\n' \
        "$name" "$seed" "$split" "$split:" "$(rate "$name.mix.labels.h5")" "$(rate "$name.lab.labels.h5")" \
        "$(offsets "$name.mix.json" "$name.lab.json")" "$(offsets "$name.mix.json" "$name.full.json")" \
        "$(offsets "$name.lab.json" "$name.full.json")" \
        "$(/usr/bin/python3 -c "import json; print(len(json.load(open('$name.mix.json'))['from_points']['rounds']))")" \
        "$(/usr/bin/python3 -c "import json; print(len(json.load(open('$name.mix.json'))['from_points'].get('links_only_labeled', [])))")" \
        $(cat seconds.txt) "$(cut -d' ' -f2 seconds_lab.txt)"
    else
      printf '%-9s %4s  mixed: failed: %s\n' "$name" "$seed" "$(head -c 400 err.txt)"
    fi
  done
}
echo "trial     seed  points: correct wrong longest-swap  labels: (same)  offsets  rounds  seconds (the --points calibration)"
run pig_walk "$models/human41.yaml" "$models/human41.plugin_gait.yaml" PiG_Motion-FlatFoot-Full.c3d
run cmu_85_02 "$data/motion/cmu_131_01.bvh" "$models/cmu_bvh.markers41.yaml" cmu_85_02.c3d
run qualisys_gait "$models/human41.yaml" "$here/devset_markers/cgm2_49.yaml" \
  "$devset/qualisys/ClinicalGaitExample_Gait_-_CGM2_2.c3d"
# A links-only set with a labeled trial mixed in: the trial split, its first
# half labeled (--trial), its second half damaged (--points).
run_mixed qualisys_gait_mixed "$models/human41.yaml" "$here/devset_markers/cgm2_49.yaml" \
  "$devset/qualisys/ClinicalGaitExample_Gait_-_CGM2_2.c3d" 204
file_up=(--file-up y)
run nick_squat "$models/human41.yaml" "$here/devset_markers/nick53.yaml" "$devset/nimblephysics/c3d_squat.c3d"
run nick_squat_rough "$models/human41.yaml" "$here/devset_markers/nick53.yaml" \
  "$devset/nimblephysics/c3d_squat.c3d" elbow_l,wrist_l,elbow_r,wrist_r
