#!/bin/bash
# report_bench: opens mc-report pages in headless Chromium (Debian's, software
# WebGL: SwiftShader) and measures what the user waits for:
#   open    seconds from navigation to the page's ready flag (data decoded,
#           viewer and every plot drawn, two animation frames after);
#   play    frames shown during PLAY_S seconds of playback at 1x against the
#           frames the capture rate asks for (the player skips frames it
#           cannot draw in time, so shown/expected < 1 means it falls behind);
#   step    the page's time to update the scene and submit one frame (median).
# The trial (60 s, 10 cameras, 40 markers, 30 Hz: centroids, points, labels,
# pose from mc-synth) against a 1 s trial of the same studio in the same run,
# alternating, REPEAT times; the load average is printed with each run.
#
#   build/bin/report_bench [-s SECONDS] [-r REPEAT] [-p PLAY_S] [-d DIR]
set -euo pipefail
bin=$(cd "$(dirname "$0")" && pwd)
driver=@MC_SOURCE_DIR@/tests/tools/mc-report/report_browser.py
seconds=60 repeat=3 play=3 dir=""
while getopts "s:r:p:d:h" opt; do
  case $opt in
    s) seconds=$OPTARG ;; r) repeat=$OPTARG ;; p) play=$OPTARG ;; d) dir=$OPTARG ;;
    *) sed -n '2,16p' "$0"; exit 2 ;;
  esac
done
command -v chromium >/dev/null || { echo "report_bench: chromium is not on PATH (scripts/install-deps)" >&2; exit 1; }
if [[ -z $dir ]]; then dir=$(mktemp -d); trap 'rm -rf "$dir"' EXIT; fi

make_page() {  # name seconds
  "$bin/mc-synth" -q --model human41 --rig studio10 --duration-s "$2" --seed 1 --ghosts 0.03 \
    --centroids-out "$dir/$1.c2d.h5" --points-out "$dir/$1.m3d.h5" --labels-out "$dir/$1.labels.h5" --pose-out "$dir/$1.pose.h5"
  local t0
  t0=$(date +%s%N)
  "$bin/mc-report" -q "$dir/$1".{c2d,m3d,labels,pose}.h5 -o "$dir/$1.html"
  echo "mc-report $1 ($2 s): $((($(date +%s%N) - t0) / 1000000)) ms to write, $(stat -c %s "$dir/$1.html") bytes" >&2
}
make_page baseline 1
make_page trial "$seconds"

printf "%-9s %-5s %8s %14s %9s %s\n" page run open_s "play shown/exp" step_ms load
for run in $(seq "$repeat"); do
  for page in trial baseline; do
    load=$(cut -d' ' -f1 /proc/loadavg)
    /usr/bin/python3 "$driver" --page "$dir/$page.html" --measure --play-s "$play" >"$dir/$page.$run.json" || true
    /usr/bin/python3 - "$dir/$page.$run.json" "$page" "$run" "$load" <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))
if "driver_error" in r or r.get("failures"):
    print(sys.argv[2], "run", sys.argv[3], "FAILED:", r.get("driver_error") or r["failures"]); sys.exit(0)
p = r["playback"]
print("%-9s %-5s %8.2f %8d/%-5d %9.1f %s" % (sys.argv[2], sys.argv[3], r["ready_s"], p["frames_shown"],
      p["frames_expected"], p["step_median_ms"], sys.argv[4]))
PY
  done
done
/usr/bin/python3 - "$dir" "$repeat" <<'PY'
import json, statistics, sys
d, n = sys.argv[1], int(sys.argv[2])
def runs(page):
    out = []
    for i in range(1, n + 1):
        r = json.load(open("%s/%s.%d.json" % (d, page, i)))
        if "playback" in r: out.append(r)
    return out
t, b = runs("trial"), runs("baseline")
if not t or not b: sys.exit("report_bench: no complete run")
med = lambda rs, f: statistics.median(f(r) for r in rs)
open_t, open_b = med(t, lambda r: r["ready_s"]), med(b, lambda r: r["ready_s"])
play_t = med(t, lambda r: r["playback"]["frames_shown"] / r["playback"]["frames_expected"])
play_b = med(b, lambda r: r["playback"]["frames_shown"] / r["playback"]["frames_expected"])
print("median: open %.2f s (baseline %.2f s, ratio %.2f); playback %.0f %% of the capture rate (baseline %.0f %%)"
      % (open_t, open_b, open_t / open_b, 100 * play_t, 100 * play_b))
PY
