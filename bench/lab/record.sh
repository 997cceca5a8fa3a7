#!/usr/bin/env bash
# Recorder benchmark (by hand, not a test): can derivlab-recorder keep up with the lab's heaviest
# stream, and how large are recordings?
#   bench/lab/record.sh            VARIANTS=64 DURATION=30 AB_DURATION=30 DERIVLAB_BIN=build/bin
# 1. Throughput: plant (Chen, 1 kHz, real time) + one estimator hosting VARIANTS variants (M = 1
#    and M = 2 alternating, T = 50 ms; 64 variants: about 66,000 messages/s) + the recorder,
#    started first; plant and estimator run as in a recorded lab (DERIVLAB_RECORDED_LAB=1: their
#    writers wait for the recorder's readers before their first sample). Prints the messages/s
#    recorded, the recorder's CPU (% of one core, from /proc over the recorded interval), and the
#    samples missed: what the plant and the estimator published minus what the recording holds.
# 2. Size: `derivlab lab up deploy/lab/chen-ab.textproto --record` for AB_DURATION seconds:
#    bytes per message and per minute of that lab (zstd chunks, the default).
source "$(dirname "$0")/common.sh"
[[ -x $bin/derivlab-recorder && -x $bin/derivlab ]] ||
  { echo "error: $bin/derivlab-recorder or $bin/derivlab not built" >&2; exit 2; }
variants=${VARIANTS:-64}
duration=${DURATION:-30}
ab_duration=${AB_DURATION:-30}
export DERIVLAB_DOMAIN=56
hz=$(getconf CLK_TCK)
cpu_ticks() { awk '{print $14 + $15}' "/proc/$1/stat" 2>/dev/null || echo 0; }
# logged NAME LOG: the count of "NAME: N messages" in the recorder's log.
logged() { grep -o "$1: [0-9]* messages" "$2" | tail -1 | awk '{print $2}'; }

dir=$work/throughput; mkdir -p "$dir"
{
  printf 'name: "est"\nts_s: 0.001\nsigma: 0.01\nsource: "chen"\nhealth_period_s: 1\n'
  for ((i = 0; i < variants; i++)); do
    printf 'variant { id: "v%03d" channel: "x1" deriv: 1 order: %d window_s: 0.05 }\n' "$i" $((1 + i % 2))
  done
} >"$dir/est.textproto"
plant_config $((duration + 2)) 0.01 >"$dir/plant.textproto"
printf 'name: "recorder"\n' >"$dir/recorder.textproto"
"$bin/derivlab-recorder" --config "$dir/recorder.textproto" --out "$dir/run.mcap" >"$dir/recorder.log" 2>&1 & rec=$!; pids+=($rec)
DERIVLAB_RECORDED_LAB=1 "$bin/derivlab-estimator" --config "$dir/est.textproto" >"$dir/est.log" 2>&1 & est=$!; pids+=($est)
sleep 2
DERIVLAB_RECORDED_LAB=1 "$bin/derivlab-plant" --config "$dir/plant.textproto" >"$dir/plant.log" 2>&1 & plant=$!; pids+=($plant)
# The plant runs duration + 2 s of simulated time; the CPU is measured over `duration` s of it.
sleep 1
rec_t0=$(cpu_ticks $rec); t0=$(date +%s.%N)
sleep "$duration"
rec_t1=$(cpu_ticks $rec); t1=$(date +%s.%N)
wait $plant || true
kill -TERM $est 2>/dev/null || true; wait $est 2>/dev/null || true
sleep 1
kill -TERM $rec 2>/dev/null || true; wait $rec 2>/dev/null || true
published_m=$(grep -o 'published [0-9]* samples' "$dir/plant.log" | awk '{print $2}')
published_e=$(grep -o '[0-9]* estimates out' "$dir/est.log" | awk '{print $1}')
rec_m=$(logged derivlab/measurement "$dir/recorder.log")
rec_g=$(logged derivlab/ground_truth "$dir/recorder.log")
rec_e=$(logged derivlab/estimate "$dir/recorder.log")
total=$(grep -o 'recorded [0-9]* messages' "$dir/recorder.log" | awk '{print $2}')
bytes=$(stat -c %s "$dir/run.mcap")
awk -v n="$variants" -v d="$duration" -v c=$((rec_t1 - rec_t0)) -v hz="$hz" -v t0="$t0" -v t1="$t1" \
    -v pm="${published_m:-0}" -v pe="${published_e:-0}" -v rm="${rec_m:-0}" -v rg="${rec_g:-0}" -v re="${rec_e:-0}" \
    -v total="${total:-0}" -v bytes="$bytes" 'BEGIN {
  wall = t1 - t0
  printf "%d variants at 1 kHz, %d s recorded:\n", n, d
  printf "  messages/s recorded        %.0f  (%d messages in all, %d of them estimates)\n", (rm + rg + re) / (pm / 1000), total, re
  printf "  recorder CPU               %.1f %% of one core (target < 25 %%)\n", 100 * c / hz / wall
  printf "  missed measurements        %d  (published %d, recorded %d)\n", pm - rm, pm, rm
  printf "  missed ground truth        %d  (published %d, recorded %d)\n", pm - rg, pm, rg
  printf "  missed estimates           %d  (published %d, recorded %d)\n", pe - re, pe, re
  printf "  file                       %.1f MB, %.1f bytes per message\n", bytes / 1e6, bytes / total
}'

dir=$work/chen-ab; mkdir -p "$dir"
"$bin/derivlab" lab up "$here/deploy/lab/chen-ab.textproto" --duration "$ab_duration" --out "$dir/out" \
  --record "$dir/ab.mcap" >"$dir/lab.log" 2>&1 || echo "warning: the Chen A/B lab failed (see $dir/lab.log)"
ab_total=$(grep -o 'recorded [0-9]* messages' "$dir/lab.log" | awk '{print $2}')
ab_bytes=$(stat -c %s "$dir/ab.mcap" 2>/dev/null || echo 0)
ab_wall=$(grep -o 'messages/s over [0-9.]* s' "$dir/lab.log" | awk '{print $3}')
awk -v total="${ab_total:-0}" -v bytes="$ab_bytes" -v wall="${ab_wall:-0}" 'BEGIN {
  printf "Chen A/B lab (deploy/lab/chen-ab.textproto), %.0f s recorded: %d messages, %.1f MB\n", wall, total, bytes / 1e6
  if (total > 0 && wall > 0)
    printf "  %.1f bytes per message, %.1f MB per minute\n", bytes / total, bytes / wall * 60 / 1e6
}'
echo "(logs and recordings: $work)"
trap - EXIT
cleanup
