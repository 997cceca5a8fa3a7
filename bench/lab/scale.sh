#!/usr/bin/env bash
# Scale benchmark (by hand, not a test): the largest number of variants ONE derivlab-estimator
# process runs at 1 kHz with zero deadline misses over DURATION seconds (default 60), trying
# increasing counts; plus resident memory (VmRSS now / VmHWM peak, from /proc) of every service.
#   bench/lab/scale.sh                 COUNTS="16 32 64 96 128" DURATION=60 DERIVLAB_BIN=build/bin
# Per count: plant (Chen, 1 kHz, real time) + one estimator hosting N variants (M = 1 and M = 2
# alternating, T = 50 ms) + the monitor (reading every estimate). Deadline misses are counted
# where DDS counts them, in the estimator (requested: its measurement reader; offered: its
# estimate writer, per variant instance), and end to end by the monitor (per variant, no
# estimate within StreamDeadlineS(Ts) = 50 ms). A count passes when all are zero, every variant
# reached the monitor and no estimate went missing.
source "$(dirname "$0")/common.sh"
counts=${COUNTS:-"16 32 64 96 128"}
duration=${DURATION:-60}
export DERIVLAB_DOMAIN=55

# svc_field REPORT SERVICE FIELD: FIELD of SERVICE's entry in the report's "services" list.
svc_field() {
  awk -v svc="\"service\": \"$2\"" -v key="\"$3\":" '
    /"services": \[/ { in_s = 1; next }
    in_s && /^  \]/ { in_s = 0 }
    in_s && /^    \{/ { buf = ""; found = 0; val = "" }
    in_s { if (index($0, svc)) found = 1; if ($1 == key) { val = $2; sub(",", "", val) } }
    in_s && /^    \}/ { if (found) print val }' "$1"
}
sum_key() { grep -o "\"$2\": [0-9]*" "$1" | awk '{s += $2} END {print s + 0}'; }
count_key() { grep -c "\"$2\":" "$1" || true; }

best=0
printf '%-6s %-8s %-10s %-10s %-10s %-8s %-8s %-16s %-16s %-16s %s\n' variants est_dl_req est_dl_off mon_dlmiss gaps seen lat_p50us "est RSS/peak MB" "mon RSS/peak MB" "plant RSS/peak MB" result
for n in $counts; do
  dir=$work/n$n; mkdir -p "$dir"
  {
    printf 'name: "est"\nts_s: 0.001\nsigma: 0.01\nsource: "chen"\nhealth_period_s: 1\n'
    for ((i = 0; i < n; i++)); do
      printf 'variant { id: "v%03d" channel: "x1" deriv: 1 order: %d window_s: 0.05 }\n' "$i" $((1 + i % 2))
    done
  } >"$dir/est.textproto"
  monitor_config >"$dir/monitor.textproto"
  plant_config "$duration" 0.01 >"$dir/plant.textproto"
  "$bin/derivlab-monitor" --config "$dir/monitor.textproto" --out "$dir/out" >"$dir/monitor.log" 2>&1 & mon=$!; pids+=($mon)
  "$bin/derivlab-estimator" --config "$dir/est.textproto" >"$dir/est.log" 2>&1 & est=$!; pids+=($est)
  sleep 3
  "$bin/derivlab-plant" --config "$dir/plant.textproto" >"$dir/plant.log" 2>&1 & plant=$!; pids+=($plant)
  # Resident memory in the middle of the run and the peak just before the end.
  sleep $((duration / 2))
  est_rss=$(rss_kb $est VmRSS); mon_rss=$(rss_kb $mon VmRSS); plant_rss=$(rss_kb $plant VmRSS)
  sleep $((duration / 2 - 2))
  est_hwm=$(rss_kb $est VmHWM); mon_hwm=$(rss_kb $mon VmHWM); plant_hwm=$(rss_kb $plant VmHWM)
  wait $plant || true
  sleep 1.5   # one more health sample from the estimator, then stop
  kill -TERM $mon; wait $mon || true
  kill -TERM $est; wait $est || true
  r=$dir/out/report.json
  if [[ ! -f $r ]]; then echo "n=$n: no report (logs in $dir)"; continue; fi
  dl_req=$(svc_field "$r" est deadline_missed); dl_off=$(svc_field "$r" est deadline_missed_offered)
  mon_dl=$(sum_key "$r" deadline_misses); gaps=$(sum_key "$r" sequence_gaps)
  seen=$(count_key "$r" deadline_misses)
  p50=$(json_num "$r" latency_p50_s)
  result=FAIL
  if [[ ${dl_req:-x} == 0 && ${dl_off:-x} == 0 && $mon_dl == 0 && $gaps == 0 && $seen == "$n" ]]; then
    result=pass; best=$n
  fi
  mb() { awk -v k="$1" 'BEGIN { printf "%.1f", k / 1024 }'; }
  printf '%-6s %-10s %-10s %-10s %-8s %-8s %-8s %-16s %-16s %-16s %s\n' "$n" "${dl_req:-?}" "${dl_off:-?}" "$mon_dl" "$gaps" "$seen" \
    "$(awk -v p="$p50" 'BEGIN { printf "%.0f", p * 1e6 }')" "$(mb $est_rss)/$(mb $est_hwm)" "$(mb $mon_rss)/$(mb $mon_hwm)" \
    "$(mb $plant_rss)/$(mb $plant_hwm)" "$result"
done
echo "largest variant count with zero deadline misses over ${duration} s at 1 kHz: $best (target >= 64)"
echo "(logs and reports: $work)"
trap - EXIT
cleanup
