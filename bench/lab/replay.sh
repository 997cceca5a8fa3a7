#!/usr/bin/env bash
# Replay benchmark (by hand, not a test): `derivlab replay --rate max` of a large recording
# (derivlab_replay_bench_file: SAMPLES measurements + SAMPLES ground-truth samples, default
# 500000 each = 1 M messages, 500 s at 1 kHz), messages per second over the replay's wall time:
#   1. into no reader (--wait-for-readers 0): the replay's own cost (read and check each chunk,
#      one serdata per sample from the recorded bytes, dds_writecdr);
#   2. into a derivlab-recorder (a reliable keep-all reader of both topics), which sets the pace.
#   bench/lab/replay.sh          SAMPLES=500000 DERIVLAB_BIN=build/bin
# Run it under the DDS lock: flock /tmp/derivlab-dds.lock nice -n 19 bench/lab/replay.sh
source "$(dirname "$0")/common.sh"
samples=${SAMPLES:-500000}
export DERIVLAB_DOMAIN=146
"$bin/derivlab_replay_bench_file" "$work/big.mcap" "$samples"
ls -l "$work/big.mcap" | awk '{print "file: " $5 " bytes"}'

echo "== 1. no reader"
"$bin/derivlab" replay "$work/big.mcap" --rate max --wait-for-readers 0 | tee "$work/none.txt"

echo "== 2. into derivlab-recorder"
"$bin/derivlab-recorder" --config "$here/deploy/config/recorder.textproto" --out "$work/again.mcap" \
  > "$work/recorder.log" 2>&1 &
pids+=($!)
"$bin/derivlab" replay "$work/big.mcap" --rate max --readers 1 --wait-for-readers 30 | tee "$work/rec.txt"
kill -TERM "${pids[-1]}"
wait "${pids[-1]}" || true
grep "recorded .* messages" "$work/recorder.log" | sed 's/^.*info: /recorder: /'

echo "== summary (messages/s)"
printf 'no reader:        %s\n' "$(grep -o '[0-9]* messages/s' "$work/none.txt")"
printf 'into a recorder:  %s\n' "$(grep -o '[0-9]* messages/s' "$work/rec.txt")"
rm -rf "$work"
