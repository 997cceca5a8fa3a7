#!/usr/bin/env bash
# Latency benchmark (by hand, not a test): Cyclone's own ddsperf ping/pong on loopback, then
# derivlab's plant -> estimator -> monitor path, in the same run on the same machine.
#   bench/lab/latency.sh            (DURATION=20 seconds each, DERIVLAB_BIN=build/bin)
# Prints ddsperf's one-way median (half its round trip) and derivlab's estimator hop
# (measurement published -> estimate received by the monitor) p50/p99/max, and their ratios
# (targets: p50 <= 1.5x, p99 <= 3x the one-way median).
source "$(dirname "$0")/common.sh"
duration=${DURATION:-20}
size=${SIZE:-256}   # bytes per ping: about a derivlab Estimate sample

echo "== ddsperf ping/pong, loopback profile, ${size} B samples, waitset, ${duration} s"
ddsperf -i 57 -D $((duration + 3)) pong waitset >"$work/pong.log" 2>&1 & pids+=($!)
sleep 1
ddsperf -i 57 -D "$duration" ping size "$size" waitset >"$work/ping.log" 2>&1 || true
# One line per second: "... 50% Xus 90% ... 99% Yus max ... cnt N". Overall median: the
# count-weighted median of the per-second medians; p99: the median of the per-second p99s.
read -r rt50 rt99 rtcnt < <(awk '/ 50% / {
    for (i = 1; i <= NF; i++) { if ($i == "50%") m = $(i+1); if ($i == "99%") q = $(i+1); if ($i == "cnt") c = $(i+1) }
    sub("us", "", m); sub("us", "", q); n++; med[n] = m; p99[n] = q; cnt[n] = c; total += c }
  END {
    if (n == 0) { print "nan nan 0"; exit }
    # sort by median (insertion sort, n is small)
    for (i = 2; i <= n; i++) { for (j = i; j > 1 && med[j-1] > med[j]; j--) {
      t = med[j]; med[j] = med[j-1]; med[j-1] = t; t = cnt[j]; cnt[j] = cnt[j-1]; cnt[j-1] = t } }
    acc = 0; for (i = 1; i <= n; i++) { acc += cnt[i]; if (acc >= total / 2) { m50 = med[i]; break } }
    for (i = 2; i <= n; i++) { for (j = i; j > 1 && p99[j-1] > p99[j]; j--) { t = p99[j]; p99[j] = p99[j-1]; p99[j-1] = t } }
    print m50, p99[int((n + 1) / 2)], total }' "$work/ping.log")
wait "${pids[0]}" 2>/dev/null || true
# The same at the lab's rate (a ping every 1 ms, so threads sleep between samples as in the lab).
ddsperf -i 57 -D $((duration + 3)) pong waitset >"$work/pong1k.log" 2>&1 & pids+=($!)
sleep 1
ddsperf -i 57 -D "$duration" ping 1kHz size "$size" waitset >"$work/ping1k.log" 2>&1 || true
rt50_1k=$(awk '/ 50% / { for (i = 1; i <= NF; i++) if ($i == "50%") { m = $(i+1); sub("us", "", m); v[++n] = m } }
  END { if (n == 0) { print "nan"; exit } for (i = 2; i <= n; i++) for (j = i; j > 1 && v[j-1] > v[j]; j--) { t = v[j]; v[j] = v[j-1]; v[j-1] = t }
        print v[int((n + 1) / 2)] }' "$work/ping1k.log")
one_way=$(awk -v r="$rt50" 'BEGIN { printf "%.1f", r / 2 }')
echo "ddsperf: ${rtcnt} round trips, round trip p50 ${rt50} us, p99 ${rt99} us (median of per-second p99)"
echo "ddsperf: one-way median (half the round trip) ${one_way} us"
echo "ddsperf at 1 kHz (ping 1kHz): round trip p50 ${rt50_1k} us (median of per-second medians) -> one-way $(awk -v r="$rt50_1k" 'BEGIN { printf "%.1f", r / 2 }') us"

echo "== derivlab plant (1 kHz, real time) -> estimator (M = 1, T = 50 ms) -> monitor, ${duration} s"
export DERIVLAB_DOMAIN=56
monitor_config >"$work/monitor.textproto"
plant_config "$duration" 0.01 >"$work/plant.textproto"
printf 'name: "est"\nts_s: 0.001\nsigma: 0.01\nsource: "chen"\nvariant { id: "m1" channel: "x1" deriv: 1 order: 1 window_s: 0.05 }\n' >"$work/est.textproto"
"$bin/derivlab-monitor" --config "$work/monitor.textproto" --out "$work/out" >"$work/monitor.log" 2>&1 & mon=$!; pids+=($mon)
"$bin/derivlab-estimator" --config "$work/est.textproto" >"$work/est.log" 2>&1 & est=$!; pids+=($est)
sleep 2
"$bin/derivlab-plant" --config "$work/plant.textproto" >"$work/plant.log" 2>&1
sleep 1
kill -TERM "$mon"; wait "$mon" || true
kill -TERM "$est"; wait "$est" || true
report=$work/out/report.json
[[ -f $report ]] || { echo "error: no report; logs in $work" >&2; trap - EXIT; exit 1; }
count=$(json_num "$report" latency_count)
p50=$(json_num "$report" latency_p50_s)
p99=$(json_num "$report" latency_p99_s)
pmax=$(json_num "$report" latency_max_s)
e50=$(json_num "$report" estimator_latency_p50_s)
e99=$(json_num "$report" estimator_latency_p99_s)
awk -v n="$count" -v a="$p50" -v b="$p99" -v c="$pmax" -v o="$one_way" -v e="$e50" -v f="$e99" 'BEGIN {
  printf "derivlab: %d estimates, estimator hop p50 %.1f us, p99 %.1f us, max %.1f us\n", n, a * 1e6, b * 1e6, c * 1e6
  printf "derivlab: of which measurement published -> estimate published p50 %.1f us, p99 %.1f us\n", e * 1e6, f * 1e6
  printf "ratio to ddsperf one-way median: p50 %.2fx (target <= 1.5x), p99 %.2fx (target <= 3x)\n", a * 1e6 / o, b * 1e6 / o }'
echo "(logs and report: $work)"
trap - EXIT
cleanup
