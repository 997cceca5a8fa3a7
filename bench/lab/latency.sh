#!/usr/bin/env bash
# Latency benchmark (by hand, not a test): Cyclone's own ddsperf ping/pong on loopback, then the
# bare three-process relay (derivlab_dds_relay), then derivlab's plant -> estimator -> monitor
# path, in the same run on the same machine.
#   bench/lab/latency.sh            (DURATION=20 seconds each, DERIVLAB_BIN=build/bin)
# Prints ddsperf's one-way median (half its round trip) in its default mode (listener) as fast
# as it goes -- the reference the hop is compared with -- and, for reading
# the result, in waitset mode and at the lab's 1 kHz; then the relay's hop and derivlab's
# estimator hop (measurement published -> estimate received by the monitor) p50/p99/max.
# The hop is two DDS deliveries (plant -> estimator, estimator -> monitor) across three
# processes at 1 kHz; the relay is that path with the lab's types and QoS and no service work,
# so "derivlab / relay" is what derivlab adds and "relay / ddsperf" is what the path costs.
source "$(dirname "$0")/common.sh"
duration=${DURATION:-20}
size=${SIZE:-256}   # bytes per ping: about a derivlab Estimate sample

# ddsperf_rt MODE [RATE]: one ping/pong run (pong and ping in MODE: waitset or listener; RATE
# e.g. 1kHz, default as fast as it goes). Prints "p50 p99 count worst" of the round trip in us:
# the overall median is the count-weighted median of ddsperf's per-second medians, p99 the median
# of its per-second p99s, worst the largest per-second p99 (ddsperf prints no overall p99).
ddsperf_rt() {
  local mode=$1 rate=${2:-} log=$work/ping-$1-${2:-max}.log
  ddsperf -i 57 -D $((duration + 3)) pong "$mode" >"$work/pong-$mode-${rate:-max}.log" 2>&1 &
  local pong=$!
  pids+=("$pong")
  sleep 1
  # shellcheck disable=SC2086  # $rate is one word or none
  ddsperf -i 57 -D "$duration" ping $rate size "$size" "$mode" >"$log" 2>&1 || true
  wait "$pong" 2>/dev/null || true
  awk '/ 50% / {
    for (i = 1; i <= NF; i++) { if ($i == "50%") m = $(i+1); if ($i == "99%") q = $(i+1); if ($i == "cnt") c = $(i+1) }
    sub("us", "", m); sub("us", "", q); n++; med[n] = m + 0; p99[n] = q + 0; cnt[n] = c + 0; total += c }  # + 0: numbers, not strings, in the sorts
  END {
    if (n == 0) { print "nan nan 0"; exit }
    for (i = 2; i <= n; i++) { for (j = i; j > 1 && med[j-1] > med[j]; j--) {
      t = med[j]; med[j] = med[j-1]; med[j-1] = t; t = cnt[j]; cnt[j] = cnt[j-1]; cnt[j-1] = t } }
    acc = 0; for (i = 1; i <= n; i++) { acc += cnt[i]; if (acc >= total / 2) { m50 = med[i]; break } }
    for (i = 2; i <= n; i++) { for (j = i; j > 1 && p99[j-1] > p99[j]; j--) { t = p99[j]; p99[j] = p99[j-1]; p99[j-1] = t } }
    print m50, p99[int((n + 1) / 2)], total, p99[n] }' "$log"
}
half() { awk -v r="$1" 'BEGIN { printf "%.1f", r / 2 }'; }

[[ -x $bin/derivlab_dds_relay ]] || { echo "error: $bin/derivlab_dds_relay not built" >&2; exit 2; }

echo "== ddsperf ping/pong, loopback profile, ${size} B samples, ${duration} s per run"
# ddsperf's default mode (listener: handled on the receive thread, like derivlab's real-time
# estimator and monitor), as fast as it goes: the reference of the targets.
read -r l50 l99 lcnt _ < <(ddsperf_rt listener)
one_way=$(half "$l50")
echo "ddsperf listener:    ${lcnt} round trips, round trip p50 ${l50} us, p99 ${l99} us -> one-way ${one_way} us (the reference)"
read -r rt50 rt99 rtcnt _ < <(ddsperf_rt waitset)
echo "ddsperf waitset:     ${rtcnt} round trips, round trip p50 ${rt50} us, p99 ${rt99} us -> one-way $(half "$rt50") us"
# Both at the lab's rate: a ping every 1 ms, so the threads sleep between samples as in the
# lab and every sample pays a wake-up.
read -r w1k50 w1k99 _ w1kworst < <(ddsperf_rt waitset 1kHz)
echo "ddsperf waitset 1kHz:  round trip p50 ${w1k50} us, p99 ${w1k99} us (worst second ${w1kworst} us) -> one-way $(half "$w1k50") us"
read -r l1k50 l1k99 _ l1kworst < <(ddsperf_rt listener 1kHz)
echo "ddsperf listener 1kHz: round trip p50 ${l1k50} us, p99 ${l1k99} us (worst second ${l1kworst} us) -> one-way $(half "$l1k50") us"

echo "== relay: source (1 kHz) -> relay -> sink, three processes, the lab's types and QoS, no service work, ${duration} s"
export DERIVLAB_DOMAIN=56
"$bin/derivlab_dds_relay" sink --duration $((duration + 4)) >"$work/sink.log" 2>&1 & sink=$!; pids+=($sink)
"$bin/derivlab_dds_relay" relay --duration $((duration + 4)) >"$work/relay.log" 2>&1 & relay=$!; pids+=($relay)
sleep 1
"$bin/derivlab_dds_relay" source --duration "$duration" >"$work/source.log" 2>&1 || { echo "error: relay source failed; logs in $work" >&2; trap - EXIT; exit 1; }
wait "$sink" || { echo "error: relay sink failed; logs in $work" >&2; trap - EXIT; exit 1; }
wait "$relay" || true
cat "$work/sink.log"
read -r r50 r99 < <(awk '/^relay hop/ { for (i = 1; i <= NF; i++) { if ($i == "p50" && !a) a = $(i+1); else if ($i == "p99" && !b) b = $(i+1) } print a, b; exit }' "$work/sink.log")

echo "== derivlab plant (1 kHz, real time) -> estimator (M = 1, T = 50 ms) -> monitor, ${duration} s"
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
awk -v n="$count" -v a="$p50" -v b="$p99" -v c="$pmax" -v o="$one_way" -v e="$e50" -v f="$e99" -v l="$l1k50" -v r="$r50" -v rq="$r99" 'BEGIN {
  printf "derivlab: %d estimates, estimator hop p50 %.1f us, p99 %.1f us, max %.1f us\n", n, a * 1e6, b * 1e6, c * 1e6
  printf "derivlab: of which measurement published -> estimate published p50 %.1f us, p99 %.1f us\n", e * 1e6, f * 1e6
  printf "ratio to ddsperf one-way median: p50 %.2fx (target <= 1.5x), p99 %.2fx (target <= 3x)\n", a * 1e6 / o, b * 1e6 / o
  printf "for reading it: relay (the same path, no service work) p50 %.2fx, p99 %.2fx of the one-way median;\n", r / o, rq / o
  printf "  derivlab / relay: p50 %.2fx, p99 %.2fx; ddsperf listener round trip at 1 kHz (two deliveries, two processes) %.1f us\n", a * 1e6 / r, b * 1e6 / rq, l }'
echo "(logs and report: $work)"
trap - EXIT
cleanup
