#!/bin/bash
# record_bench: mc-record's throughput from K fake GigE Vision cameras of 1 MP
# (Aravis, loopback, software trigger) at rising frame rates. Per run: the
# recorder's own CPU per camera-frame (getrusage of the whole mc-record
# process, Aravis's receiving threads included), MB/s of images written,
# camera-frames missing. The fake cameras run in one other process on the same
# cores; its CPU is reported too, since on a 2-core machine they compete.
#
#   sudo build/bin/record_bench [-k "4 10"] [-r "10 20 30 40"] [-s SECONDS] [-d DIR] [-c none|deflate]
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
compression=none
packet=8192
while getopts "k:r:s:d:c:p:h" opt; do
  case $opt in
    k) cameras_list=$OPTARG ;;
    r) rates=$OPTARG ;;
    s) seconds=$OPTARG ;;
    d) dir=$OPTARG ;;
    c) compression=$OPTARG ;;
    p) packet=$OPTARG ;;
    *) sed -n 2,13p "$0"; exit 2 ;;
  esac
done
[ -f "$models/studio10.yaml" ] || { echo "record_bench: cannot find models/studio10.yaml" >&2; exit 1; }
work=$(mktemp -d "$dir/record_bench.XXXXXX")
first=120
added=()
fake_pid=
cleanup() {
  [ -n "$fake_pid" ] && kill "$fake_pid" 2>/dev/null && wait "$fake_pid" 2>/dev/null || true
  for a in "${added[@]}"; do ip addr del "$a/32" dev lo 2>/dev/null || true; done
  rm -rf "$work"
}
trap cleanup EXIT
for i in $(seq 0 9); do
  a=127.0.0.$((first + i))
  ip addr add "$a/32" dev lo && added+=("$a")
done
"$bin/mc-synth" -q --rig "$models/studio10.yaml" --duration 1 --frames "$work/synth.frames.h5"

printf "%-3s %-5s %-9s %-9s %-10s %-12s %-10s %-9s\n" K fps MB/s missing "rec CPU s" "ms/cam-frame" "rec cores" "fake cores"
for k in $cameras_list; do
  args=()
  for i in $(seq 1 "$k"); do
    args+=(--camera "$(printf cam%02d "$i")" --address "127.0.0.$((first + i - 1))")
  done
  "$bin/mc-fake-cameras" "$work/synth.frames.h5" "${args[@]}" >"$work/fake.out" 2>"$work/fake.err" &
  fake_pid=$!
  for _ in $(seq 100); do [ "$(wc -l <"$work/fake.out")" -ge "$k" ] && break; sleep 0.1; done
  for rate in $rates; do
    {
      echo "format: mc.record"; echo "format_version: 1"; echo "frame_rate_hz: $rate"
      echo "trigger: software"; echo "camera_defaults: {packet_size: $packet}"; echo "cameras:"
      for i in $(seq 1 "$k"); do
        echo "  - {id: $(printf cam%02d "$i"), address: 127.0.0.$((first + i - 1))}"
      done
    } >"$work/studio.yaml"
    fake_before=$(awk '{print $14 + $15}' "/proc/$fake_pid/stat")
    set +e
    "$bin/mc-record" --config "$work/studio.yaml" -o "$work/t.frames.h5" --duration "$seconds" \
      --compression "$compression" 2>"$work/rec.err"
    status=$?
    set -e
    fake_after=$(awk '{print $14 + $15}' "/proc/$fake_pid/stat")
    line=$(grep -m1 "frames from" "$work/rec.err" || true)
    if [ -z "$line" ]; then echo "mc-record failed ($status):"; cat "$work/rec.err"; continue; fi
    frames=$(sed -E 's/.*: ([0-9]+) frames from.*/\1/' <<<"$line")
    secs=$(sed -E 's/.* in ([0-9.e+-]+) s .*/\1/' <<<"$line")
    mbs=$(sed -E 's/.* ([0-9.e+-]+) MB\/s.*/\1/' <<<"$line")
    cpu=$(sed -E 's/.*recorder CPU ([0-9.e+-]+) s.*/\1/' <<<"$line")
    per=$(sed -E 's/.*\(([0-9.e+-]+) ms per camera-frame\).*/\1/' <<<"$line")
    missing=$(grep -o "[0-9]* MISSING" "$work/rec.err" | awk '{s += $1} END {print s + 0}')
    tick=$(getconf CLK_TCK)
    printf "%-3s %-5s %-9s %-9s %-10s %-12s %-10.2f %-9.2f\n" "$k" "$rate" "$mbs" \
      "$missing/$((frames * k))" "$cpu" "$per" "$(awk -v c="$cpu" -v s="$secs" 'BEGIN {print c / s}')" \
      "$(awk -v a="$fake_after" -v b="$fake_before" -v t="$tick" -v s="$secs" 'BEGIN {print (a - b) / t / s}')"
    rm -f "$work/t.frames.h5"
  done
  kill "$fake_pid"; wait "$fake_pid" 2>/dev/null || true; fake_pid=
done
