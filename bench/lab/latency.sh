#!/usr/bin/env bash
# Latency benchmark (by hand, not a test), two parts, on loopback DDS (domains 204-207):
#
# 1. derivlab's estimator hop against the bare relay, PAIRS interleaved pairs (default 5). The
#    hop is measurement published by the plant -> estimate received by the monitor: two DDS
#    deliveries across three processes at 1 kHz. The relay (derivlab_dds_relay, built with the
#    benchmarks) is that path with the lab's types and QoS and none of the services' work
#    (source -> relay -> sink), so "derivlab / relay" is what derivlab adds. Each pair runs both
#    for DURATION seconds (default 20), the relay first in odd pairs and derivlab first in even
#    ones, so a drift of the machine's load does not favour one side. Printed: each pair's hop
#    p50/p99 and their ratios, then the median ratio of the p50s and of the p99s (targets:
#    p50 <= 1.1x, p99 <= 1.5x).
#    LAB_RELAY=1 (default) adds a third run to each pair: the relay role in the estimator's
#    place inside the lab (derivlab-plant -> relay -> derivlab-monitor). "derivlab / relay in
#    the lab" is then what derivlab-estimator adds over the bare DDS path, "relay in the lab /
#    relay" what the rest of the lab adds (the plant's ground-truth stream to the monitor and
#    the monitor's work, on the same cores).
# 2. The closed loop in real time on the pendulum lab (`derivlab scenario --realtime`, LOOP_RUNS
#    runs, default 3): plant -> estimator -> controller -> plant, from the plant's publication of
#    measurement k to its receipt of the controller's command for step k (one clock, the
#    plant's; TimingStats "loop_latency"), p50/p99/max per run, beside the ROS 2 pendulum demo's
#    published figures and what machine each figure is from.
#
#   bench/lab/latency.sh                        (DERIVLAB_BIN=build/bin)
#   PAIRS=5 DURATION=20 LOOP_RUNS=3 bench/lab/latency.sh
#   DDSPERF=1 bench/lab/latency.sh              (also Cyclone's ddsperf ping/pong, for reading)
# The machine is whatever runs this: on a shared machine the figures move with its load (the
# script prints the load average before and after each part).
source "$(dirname "$0")/common.sh"
duration=${DURATION:-20}
pairs=${PAIRS:-5}
loop_runs=${LOOP_RUNS:-3}
relay_domain=204
lab_domain=205
loop_domain=206
ddsperf_domain=207
py=/usr/bin/python3

[[ -x $bin/derivlab_dds_relay ]] || { echo "error: $bin/derivlab_dds_relay not built" >&2; exit 2; }
for exe in derivlab derivlab-controller derivlab-diagnosis; do
  [[ -x $bin/$exe ]] || { echo "error: $bin/$exe not built (the closed loop needs it)" >&2; exit 2; }
done
fail() { echo "error: $1; logs in $work" >&2; trap - EXIT; cleanup; exit 1; }
load() { cut -d' ' -f1-3 /proc/loadavg; }

# run_relay DIR: source (1 kHz) -> relay -> sink; prints "p50 p99 max count" of the hop in us.
run_relay() {
  local d=$1
  mkdir -p "$d"
  DERIVLAB_DOMAIN=$relay_domain "$bin/derivlab_dds_relay" sink --duration $((duration + 4)) >"$d/sink.log" 2>&1 &
  local sink=$!
  pids+=($sink)
  DERIVLAB_DOMAIN=$relay_domain "$bin/derivlab_dds_relay" relay --duration $((duration + 4)) >"$d/relay.log" 2>&1 &
  local relay=$!
  pids+=($relay)
  sleep 1
  DERIVLAB_DOMAIN=$relay_domain "$bin/derivlab_dds_relay" source --duration "$duration" >"$d/source.log" 2>&1 ||
    fail "relay source failed"
  wait "$sink" || fail "relay sink failed"
  wait "$relay" || true
  awk '/^relay hop/ { for (i = 1; i <= NF; i++) {
      if ($i == "p50" && !a) a = $(i+1); else if ($i == "p99" && !b) b = $(i+1); else if ($i == "max" && !c) c = $(i+1)
      if ($i == "hop:") n = $(i+1) }
    sub(",", "", a); sub(",", "", b); sub(";", "", c); print a, b, c, n; exit }' "$d/sink.log"
}

# run_derivlab DIR: plant (1 kHz, real time) -> estimator (M = 1, T = 50 ms) -> monitor; prints
# "p50 p99 max count e50" in us (e50: measurement published -> estimate published).
run_derivlab() {
  local d=$1
  mkdir -p "$d"
  monitor_config >"$d/monitor.textproto"
  plant_config "$duration" 0.01 >"$d/plant.textproto"
  printf 'name: "est"\nts_s: 0.001\nsigma: 0.01\nsource: "chen"\nvariant { id: "m1" channel: "x1" deriv: 1 order: 1 window_s: 0.05 }\n' >"$d/est.textproto"
  DERIVLAB_DOMAIN=$lab_domain "$bin/derivlab-monitor" --config "$d/monitor.textproto" --out "$d/out" >"$d/monitor.log" 2>&1 &
  local mon=$!
  pids+=($mon)
  if [[ ${RELAY_IN_LAB:-0} == 1 ]]; then
    DERIVLAB_DOMAIN=$lab_domain "$bin/derivlab_dds_relay" relay --duration $((duration + 6)) >"$d/est.log" 2>&1 &
  else
    DERIVLAB_DOMAIN=$lab_domain "$bin/derivlab-estimator" --config "$d/est.textproto" >"$d/est.log" 2>&1 &
  fi
  local est=$!
  pids+=($est)
  sleep 2
  DERIVLAB_DOMAIN=$lab_domain "$bin/derivlab-plant" --config "$d/plant.textproto" >"$d/plant.log" 2>&1 || fail "plant failed"
  sleep 1
  kill -TERM "$mon"; wait "$mon" || true
  kill -TERM "$est"; wait "$est" || true
  local report=$d/out/report.json
  [[ -f $report ]] || fail "no monitor report in $d"
  awk -v a="$(json_num "$report" latency_p50_s)" -v b="$(json_num "$report" latency_p99_s)" \
      -v c="$(json_num "$report" latency_max_s)" -v n="$(json_num "$report" latency_count)" \
      -v e="$(json_num "$report" estimator_latency_p50_s)" \
      'BEGIN { printf "%.1f %.1f %.1f %d %.1f\n", a * 1e6, b * 1e6, c * 1e6, n, e * 1e6 }'
}

# run_lab_relay DIR: run_derivlab with the relay role in derivlab-estimator's place.
run_lab_relay() {
  RELAY_IN_LAB=1 run_derivlab "$1"
}

if [[ ${DDSPERF:-0} == 1 ]]; then
  # For reading only: Cyclone's own one delivery between two processes that never sleep.
  echo "== ddsperf ping/pong (listener, 256 B, as fast as it goes), ${duration} s"
  ddsperf -i $ddsperf_domain -D $((duration + 3)) pong >"$work/pong.log" 2>&1 &
  pids+=($!)
  sleep 1
  ddsperf -i $ddsperf_domain -D "$duration" ping size 256 >"$work/ping.log" 2>&1 || true
  awk '/ 50% / { for (i = 1; i <= NF; i++) if ($i == "50%") m = $(i+1); sub("us", "", m); v[++n] = m + 0 }
    END { if (!n) { print "ddsperf: no figures"; exit }
      for (i = 2; i <= n; i++) for (j = i; j > 1 && v[j-1] > v[j]; j--) { t = v[j]; v[j] = v[j-1]; v[j-1] = t }
      printf "ddsperf round trip: median of per-second medians %.1f us (one-way %.1f us)\n", v[int((n+1)/2)], v[int((n+1)/2)] / 2 }' "$work/ping.log"
fi

lab_relay=${LAB_RELAY:-1}
echo "== hop (measurement published -> estimate received), ${pairs} interleaved pairs of ${duration} s, load $(load)"
printf '%-5s %-9s %22s %28s %16s %26s\n' pair first "relay p50/p99/max (us)" "derivlab p50/p99/max (us)" "ratio p50 / p99" \
  "$( ((lab_relay)) && echo "relay in the lab p50/p99")"
: >"$work/pairs.txt"
for ((i = 1; i <= pairs; i++)); do
  l50=nan l99=nan
  if ((i % 2 == 1)); then
    read -r r50 r99 rmax rn < <(run_relay "$work/pair$i/relay")
    ((lab_relay)) && read -r l50 l99 _ _ _ < <(run_lab_relay "$work/pair$i/lab-relay")
    read -r d50 d99 dmax dn de < <(run_derivlab "$work/pair$i/derivlab")
    first=relay
  else
    read -r d50 d99 dmax dn de < <(run_derivlab "$work/pair$i/derivlab")
    ((lab_relay)) && read -r l50 l99 _ _ _ < <(run_lab_relay "$work/pair$i/lab-relay")
    read -r r50 r99 rmax rn < <(run_relay "$work/pair$i/relay")
    first=derivlab
  fi
  echo "$r50 $r99 $d50 $d99 $de $rn $dn $l50 $l99" >>"$work/pairs.txt"
  awk -v i="$i" -v f="$first" -v a="$r50" -v b="$r99" -v c="$rmax" -v d="$d50" -v e="$d99" -v g="$dmax" \
      -v l="$l50" -v m="$l99" 'BEGIN {
    printf "%-5d %-9s %22s %28s %16s %26s\n", i, f, sprintf("%.1f / %.1f / %.0f", a, b, c), sprintf("%.1f / %.1f / %.0f", d, e, g),
      sprintf("%.2fx / %.2fx", d / a, e / b), l == "nan" ? "" : sprintf("%.1f / %.1f", l, m) }'
done
awk 'function median(a, n,   i, j, t) {
       for (i = 2; i <= n; i++) for (j = i; j > 1 && a[j-1] > a[j]; j--) { t = a[j]; a[j] = a[j-1]; a[j-1] = t }
       return n % 2 ? a[(n+1)/2] : (a[n/2] + a[n/2+1]) / 2 }
  { n++; p50[n] = $3 / $1; p99[n] = $4 / $2; r50[n] = $1; d50[n] = $3; r99[n] = $2; d99[n] = $4; e50[n] = $5
    if ($8 != "nan") { q50[n] = $3 / $8; q99[n] = $4 / $9; s50[n] = $8 / $1; s99[n] = $9 / $2 } }
  END {
    m50 = median(p50, n); m99 = median(p99, n)
    printf "median over %d pairs: relay p50 %.1f us, p99 %.1f us; derivlab p50 %.1f us, p99 %.1f us (published -> estimate published p50 %.1f us)\n",
      n, median(r50, n), median(r99, n), median(d50, n), median(d99, n), median(e50, n)
    printf "median ratio derivlab / relay: p50 %.2fx (target <= 1.1x: %s), p99 %.2fx (target <= 1.5x: %s)\n",
      m50, m50 <= 1.1 ? "met" : "NOT met", m99, m99 <= 1.5 ? "met" : "NOT met"
    if (n in q50) {
      printf "median ratio derivlab / relay in the lab (the estimator'"'"'s own share): p50 %.2fx, p99 %.2fx\n", median(q50, n), median(q99, n)
      printf "median ratio relay in the lab / relay (the rest of the lab'"'"'s share): p50 %.2fx, p99 %.2fx\n", median(s50, n), median(s99, n)
    } }' "$work/pairs.txt"
echo "(load after the pairs: $(load))"

echo "== closed loop in real time: pendulum lab, plant -> estimator -> controller -> plant, ${loop_runs} run(s), load $(load)"
for ((i = 1; i <= loop_runs; i++)); do
  d=$work/loop$i
  mkdir -p "$d"
  rc=0
  DERIVLAB_DOMAIN=$loop_domain "$bin/derivlab" scenario --realtime --fault actuator:0.8 --json --no-plot \
    --domain $loop_domain --out "$d" >"$d/scenario.json" 2>"$d/scenario.log" || rc=$?
  $py - "$d/scenario.json" "$i" "$rc" <<'EOF' || fail "closed-loop run $i gave no timing figures"
import json, sys
path, run, rc = sys.argv[1], sys.argv[2], int(sys.argv[3])
j = json.load(open(path))
timing = j.get("timing", {})
loop = timing.get("plant", {}).get("loop_latency")
last = timing.get("plant", {}).get("command_delivery")
age = timing.get("controller", {}).get("estimate_age")
if not loop or not loop.get("count"):
    sys.exit(1)
fmt = lambda v: "n/a" if v is None else f"{v:.0f}"
print(f"run {run}: loop latency p50 {fmt(loop['p50'])} us, p99 {fmt(loop['p99'])} us, max {fmt(loop['max'])} us "
      f"over {loop['count']} commands; of which the command's own delivery p50 {fmt(last['p50'])} us; "
      f"estimate age at the controller p50 {age['p50'] * 1e3:.0f} us; scenario exit {rc}")
EOF
done
echo "(load after the loop: $(load))"
cpu=$(awk -F': ' '/^model name/ { print $2; exit }' /proc/cpuinfo)
kernel="$(uname -r), $(uname -v | grep -q PREEMPT_RT && echo "PREEMPT_RT" || echo "no real-time (PREEMPT_RT) kernel")"
cat <<EOF
== beside the ROS 2 pendulum demo (pendulum_control, rttest), figures as published:
  this machine:  $(nproc) CPU(s), ${cpu}, Linux ${kernel}; loop latency above (p50/p99/max)
  ROS 2 kilted tutorial party, pendulum_demo on Ubuntu Noble amd64, Cyclone DDS (tester's machine,
    kernel not stated): mean 70.8 us, max 243 us
    (https://github.com/ros2/kilted_tutorial_party/issues/226; Fast DDS, same setup: mean 72.1 us, max 226 us, #227)
  ros2-realtime-demo/pendulum, rttest statistics in its pull request 73 (the demo "built in a RT
    target", RT settings): mean 62.3 us, max 79.5 us (https://github.com/ros2-realtime-demo/pendulum/pull/73)
  ROS 2 docs, "Understanding real-time programming" (docs.ros.org/en/humble/Tutorials/Demos/Real-Time-Programming.html;
    machine not stated, the page blames a non-real-time scheduler for the max): mean 19.9 us, max 2752 us
  Not the same quantity: rttest's "latency" is how late the demo's 1 kHz update loop woke after
  its deadline, inside one process; derivlab's loop latency is three processes and three DDS
  deliveries (plant -> estimator -> controller -> plant) plus the estimator's and controller's work.
(logs and reports: $work)
EOF
trap - EXIT
cleanup
