#!/bin/bash
# record_bench: mc-record's throughput from K fake GigE Vision cameras of 1 MP
# (Aravis, loopback, software trigger) at rising frame rates, per compression.
# Per run: MB/s of images written, camera-frames missing, the recorder's CPU
# per camera-frame (getrusage of the whole mc-record process, Aravis's
# receiving threads included) and of its writer thread alone (zeroing,
# compressing, writing), the recorder's cores split by thread (Aravis's
# receiving threads / the capture threads / the writer), the fake cameras'
# cores (they share this machine's CPUs; also what they burn idle, polling
# for triggers), the file's compression ratio, how far apart in time the
# cameras took the images of one frame (device timestamps: median / max /
# max from frame 3 on, over the frames every camera delivered) and the load
# average before the run. The last line sums up where the limit is.
#
#   sudo build/bin/record_bench [-k "4 10"] [-r "10 20 30"] [-s SECONDS]
#        [-c "none deflate lz4 lz4:12"] [-n] [-d DIR] [-p PACKET] [-t HZ]
#
#   -c  compressions to compare; lz4:T is --compression lz4 --sparse T
#   -t  how often (Hz) each fake camera looks for a software trigger
#       (mc-fake-cameras --trigger-poll-hz; Aravis's fake camera spins for the
#       last millisecond of every poll period, so a high rate burns CPU)
#   -n  render the trial with sensor noise on every pixel (mc-synth
#       --noise-everywhere: realistic for compression, ~1 min to render)
#
# Needs root (ip addr add 127.0.0.N/32 dev lo; removed at exit).
set -euo pipefail
bin=$(cd "$(dirname "$0")" && pwd)
models=$(cd "$bin/../.." 2>/dev/null && pwd)/models
[ -f "$models/studio10.yaml" ] || models=$(cd "$bin/../../.." && pwd)/main/models
cameras_list="4 10"
rates="10 20 30"
seconds=5
dir=${TMPDIR:-/tmp}
compressions=none
packet=8192
poll=100
noise=
while getopts "k:r:s:d:c:p:t:nh" opt; do
  case $opt in
    k) cameras_list=$OPTARG ;;
    r) rates=$OPTARG ;;
    s) seconds=$OPTARG ;;
    d) dir=$OPTARG ;;
    c) compressions=$OPTARG ;;
    p) packet=$OPTARG ;;
    t) poll=$OPTARG ;;
    n) noise=--noise-everywhere ;;
    *) sed -n 2,20p "$0"; exit 2 ;;
  esac
done
[ -f "$models/studio10.yaml" ] || { echo "record_bench: cannot find models/studio10.yaml" >&2; exit 1; }
[ "$(id -u)" = 0 ] || { echo "record_bench: needs root (loopback addresses)" >&2; exit 1; }
work=$(mktemp -d "$dir/record_bench.XXXXXX")
first=120
added=()
fake_pid=
cleanup() {
  if [ -n "$fake_pid" ]; then kill "$fake_pid" 2>/dev/null || true; wait "$fake_pid" 2>/dev/null || true; fi
  for a in "${added[@]}"; do ip addr del "$a/32" dev lo 2>/dev/null || true; done
  rm -rf "$work"
}
trap cleanup EXIT
for i in $(seq 0 9); do
  a=127.0.0.$((first + i))
  ip addr add "$a/32" dev lo && added+=("$a")
done
"$bin/mc-synth" -q --rig "$models/studio10.yaml" --duration-s 1 $noise --frames-out "$work/synth.frames.h5"

tick=$(getconf CLK_TCK)
cores=$(nproc)
printf "# %s, %s cores, %s s per run, trial %s\n" "$(uname -n)" "$cores" "$seconds" \
  "${noise:-noise around blobs only}"
printf "%-3s %-4s %-8s %-7s %-10s %-10s %-10s %-5s %-15s %-5s %-7s %-7s %-11s %-5s\n" K fps comp MB/s missing \
  "ms/cam-fr" "writer ms" "rec" "recv/capt/wr" fake "fake ms" ratio "sync ms" load
summary=()
for k in $cameras_list; do
  args=()
  for i in $(seq 1 "$k"); do
    args+=(--camera "$(printf cam%02d "$i")" --address "127.0.0.$((first + i - 1))")
  done
  "$bin/mc-fake-cameras" "$work/synth.frames.h5" --trigger-poll-hz "$poll" "${args[@]}" >"$work/fake.out" 2>"$work/fake.err" &
  fake_pid=$!
  for _ in $(seq 100); do [ "$(wc -l <"$work/fake.out")" -ge "$k" ] && break; sleep 0.1; done
  idle_before=$(awk '{print $14 + $15}' "/proc/$fake_pid/stat")
  sleep 2
  fake_idle=$(awk -v a="$(awk '{print $14 + $15}' "/proc/$fake_pid/stat")" -v b="$idle_before" \
    -v t="$tick" 'BEGIN {printf "%.2f", (a - b) / t / 2}')
  echo "# $k fake cameras idle (no recorder): $fake_idle cores"
  for comp in $compressions; do
    mode=${comp%%:*}
    sparse=0
    [ "$mode" != "$comp" ] && sparse=${comp#*:}
    best="no rate"
    for rate in $rates; do
      {
        echo "format: mc.record"; echo "format_version: 1"; echo "frame_rate_hz: $rate"
        echo "trigger: software"; echo "camera_defaults: {packet_size: $packet}"; echo "cameras:"
        for i in $(seq 1 "$k"); do
          echo "  - {id: $(printf cam%02d "$i"), address: 127.0.0.$((first + i - 1))}"
        done
      } >"$work/studio.yaml"
      load=$(cut -d' ' -f1 /proc/loadavg)
      fake_before=$(awk '{print $14 + $15}' "/proc/$fake_pid/stat")
      set +e
      "$bin/mc-record" --config "$work/studio.yaml" -o "$work/t.frames.h5" --duration-s "$seconds" \
        --compression "$mode" --sparse "$sparse" 2>"$work/rec.err" &
      rec_pid=$!
      # Per-thread CPU ticks, sampled every 0.25 s until the recorder ends:
      # receive (arv_gv_stream), capture, writer.
      threads="0 0 0"
      while kill -0 "$rec_pid" 2>/dev/null; do
        sample=$(awk '{ name = $0; sub(/^[^(]*\(/, "", name); sub(/\).*/, "", name);
                        n = split($0, f, ") "); split(f[n], g, " "); ticks = g[12] + g[13];
                        if (name ~ /^arv_gv_stream/) r += ticks; else if (name ~ /^cap-/) c += ticks;
                        else if (name == "writer") w += ticks }
                      END { print r + 0, c + 0, w + 0 }' /proc/"$rec_pid"/task/*/stat 2>/dev/null)
        # A thread's ticks only grow while it lives: keep the largest (the
        # last sample may come after the receiving threads have ended).
        [ -n "$sample" ] && threads=$(awk -v a="$threads" -v b="$sample" 'BEGIN {
          split(a, x, " "); split(b, y, " ");
          for (i = 1; i <= 3; ++i) printf "%d ", (y[i] > x[i] ? y[i] : x[i]) }')
        sleep 0.25
      done
      wait "$rec_pid"
      status=$?
      set -e
      fake_after=$(awk '{print $14 + $15}' "/proc/$fake_pid/stat")
      line=$(grep -m1 "frames from" "$work/rec.err" || true)
      if [ -z "$line" ]; then echo "mc-record failed ($status):"; cat "$work/rec.err"; continue; fi
      num() { sed -E "s#.*$1.*#\\1#" <<<"$line"; }
      frames=$(num ': ([0-9]+) frames from')
      secs=$(num ' in ([0-9.e+-]+) s ')
      mbs=$(num ' ([0-9.e+-]+) MB/s')
      cpu=$(num 'recorder CPU ([0-9.e+-]+) s')
      per=$(num '\(([0-9.e+-]+) ms per camera-frame\)')
      writer=$(num 'writer ([0-9.e+-]+) ms per camera-frame')
      ratio=$(num '\(([0-9.e+-]+)x smaller')
      missing=$({ grep -o "[0-9]* MISSING" "$work/rec.err" || true; } | awk '{s += $1} END {print s + 0}')
      rec_cores=$(awk -v c="$cpu" -v s="$secs" 'BEGIN {printf "%.2f", c / s}')
      fake_cores=$(awk -v a="$fake_after" -v b="$fake_before" -v t="$tick" -v s="$secs" \
        'BEGIN {printf "%.2f", (a - b) / t / s}')
      fake_ms=$(awk -v a="$fake_after" -v b="$fake_before" -v t="$tick" -v n="$((frames * k))" \
        'BEGIN {printf "%.1f", (n > 0 ? (a - b) / t / n * 1000 : 0)}')
      split=$(awk -v t="$tick" -v s="$secs" -v x="$threads" \
        'BEGIN {split(x, v, " "); printf "%.2f/%.2f/%.2f", v[1] / t / s, v[2] / t / s, v[3] / t / s}')
      # The spread of one frame's exposures across cameras (software
      # trigger: each camera's trigger is fired by its own capture thread).
      sync=$(/usr/bin/python3 - "$work/t.frames.h5" <<'PY' 2>/dev/null || echo "-"
import sys, h5py, numpy as np
f = h5py.File(sys.argv[1], "r")
ids = [i.decode() if isinstance(i, bytes) else i for i in f["camera_ids"][:]]
ts = np.array([f["cameras/%s/device_timestamp_ns" % i][:] for i in ids], dtype=np.float64)
ok = np.array([f["cameras/%s/status" % i][:] == 0 for i in ids]).all(axis=0)
spread = (ts.max(axis=0) - ts.min(axis=0)) / 1e6
spread[~ok] = np.nan
# From frame 3 on: Aravis's fake camera looks for a trigger only every 100 ms
# until it has sent its first image, so frames 0-2 show its start.
later = spread[3:] if np.isfinite(spread[3:]).any() else np.array([np.nan])
print("%.1f/%.1f/%.1f" % (np.nanmedian(spread), np.nanmax(spread), np.nanmax(later)))
PY
)
      printf "%-3s %-4s %-8s %-7s %-10s %-10s %-10s %-5s %-15s %-5s %-7s %-7s %-11s %-5s\n" "$k" "$rate" "$comp" \
        "$mbs" "$missing/$((frames * k))" "$per" "$writer" "$rec_cores" "$split" "$fake_cores" \
        "$fake_ms" "$ratio" "$sync" "$load"
      if [ "$missing" = 0 ] && [ "$frames" -gt 0 ]; then
        best="$rate fps ($mbs MB/s, recorder $rec_cores + fake cameras $fake_cores of $cores cores)"
      else
        best="$best, at $rate fps $missing/$((frames * k)) missing (recorder $rec_cores + fake cameras $fake_cores of $cores cores)"
      fi
      rm -f "$work/t.frames.h5"
    done
    summary+=("K=$k $comp: zero drops up to $best; fake cameras idle $fake_idle cores")
  done
  kill "$fake_pid"; wait "$fake_pid" 2>/dev/null || true; fake_pid=
done
printf "summary (target 10 x 1 MP x 30 fps = 300 MB/s, zero drops, <= 1 recorder core; load %s):" \
  "$(cut -d' ' -f1-3 /proc/loadavg)"
printf " %s;" "${summary[@]}"
echo
