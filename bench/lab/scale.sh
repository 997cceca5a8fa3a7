#!/usr/bin/env bash
# Scale benchmark (by hand, not a test): the largest number of variants ONE derivlab-estimator
# process runs at 1 kHz with zero deadline misses over DURATION seconds (default 60), trying
# increasing counts; plus resident memory (VmRSS now / VmHWM peak, from /proc) of every service.
#   bench/lab/scale.sh                 COUNTS="16 32 64 96 128" DURATION=60 DERIVLAB_BIN=build/bin
#   BATCH=1 COUNTS="64 256 1000" bench/lab/scale.sh    the estimator publishes EstimateBatch
#   OUT=out/scale (default): scale.json there, one entry per count:
#     [{variants, duration_s, deadline_misses, estimates_missing, cpu_estimator, cpu_monitor,
#       rss_estimator_mb, rss_monitor_mb, ...}] (deadline misses: estimator requested + offered +
#     monitor per variant; estimates missing: sequence gaps at the monitor; CPU in % of one core)
# Per count: plant (Chen, 1 kHz, real time) + one estimator hosting N variants (M = 1 and M = 2
# alternating, T = 50 ms) + the monitor (reading every estimate). Deadline misses are counted
# where DDS counts them, in the estimator (requested: its measurement reader; offered: its
# estimate writer, per variant instance), and end to end by the monitor (per variant, no
# estimate within StreamDeadlineS(Ts) = 50 ms). A count passes when all are zero, every variant
# reached the monitor and no estimate went missing. The first 3 s after the plant started
# (discovery, first full windows) and the run's end are left out: the counts are the differences
# between two of the monitor's report.json snapshots DURATION seconds apart.
source "$(dirname "$0")/common.sh"
counts=${COUNTS:-"16 32 64 96 128"}
duration=${DURATION:-60}
export DERIVLAB_DOMAIN=${DERIVLAB_DOMAIN:-55}
batch=${BATCH:-0}
out=${OUT:-out/scale}
mkdir -p "$out"
json_entries=()
first_fail=""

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
warmup=3
mode=$([[ $batch == 1 ]] && echo BATCH || echo PER_VARIANT)
echo "estimator publishing $mode, ${duration} s per count"
printf '%-8s %-10s %-10s %-10s %-6s %-6s %-10s %-16s %-16s %-16s %-14s %-13s %s\n' variants est_dl_req est_dl_off mon_dlmiss gaps seen lat_p50_us "est RSS/peak MB" "mon RSS/peak MB" "plant RSS/peak MB" "CPU% e/m/p" "B/var e/m" result
cpu_ticks() { awk '{print $14 + $15}' "/proc/$1/stat" 2>/dev/null || echo 0; }
mb() { awk -v k="$1" 'BEGIN { printf "%.1f", k / 1024 }'; }
for n in $counts; do
  dir=$work/n$n; mkdir -p "$dir"
  {
    printf 'name: "est"\nts_s: 0.001\nsigma: 0.01\nsource: "chen"\nhealth_period_s: 1\npublish: %s\n' "$mode"
    for ((i = 0; i < n; i++)); do
      printf 'variant { id: "v%03d" channel: "x1" deriv: 1 order: %d window_s: 0.05 }\n' "$i" $((1 + i % 2))
    done
  } >"$dir/est.textproto"
  # The monitor rewrites report.json every second: two snapshots bracket the measured interval.
  { monitor_config; printf 'report_period_s: 1\n'; } >"$dir/monitor.textproto"
  plant_config $((warmup + duration + 5)) 0.01 >"$dir/plant.textproto"
  "$bin/derivlab-monitor" --config "$dir/monitor.textproto" --out "$dir/out" >"$dir/monitor.log" 2>&1 & mon=$!; pids+=($mon)
  "$bin/derivlab-estimator" --config "$dir/est.textproto" >"$dir/est.log" 2>&1 & est=$!; pids+=($est)
  sleep 3
  "$bin/derivlab-plant" --config "$dir/plant.textproto" >"$dir/plant.log" 2>&1 & plant=$!; pids+=($plant)
  # Start-up (discovery, the first full windows) is left out: measure from warmup s on.
  sleep $warmup
  cp "$dir/out/report.json" "$dir/a.json" 2>/dev/null || echo '{}' >"$dir/a.json"
  est_t0=$(cpu_ticks $est); mon_t0=$(cpu_ticks $mon); plant_t0=$(cpu_ticks $plant)
  sleep $((duration / 2))
  est_rss=$(rss_kb $est VmRSS); mon_rss=$(rss_kb $mon VmRSS); plant_rss=$(rss_kb $plant VmRSS)
  sleep $((duration - duration / 2))
  cp "$dir/out/report.json" "$dir/b.json" 2>/dev/null || echo '{}' >"$dir/b.json"
  hz=$(getconf CLK_TCK)
  est_ticks=$(( $(cpu_ticks $est) - est_t0 )); mon_ticks=$(( $(cpu_ticks $mon) - mon_t0 ))
  cpu=$(awk -v e=$est_ticks -v m=$mon_ticks -v p=$(( $(cpu_ticks $plant) - plant_t0 )) \
        -v hz="$hz" -v d="$duration" 'BEGIN { printf "%.0f/%.0f/%.0f", 100 * e / hz / d, 100 * m / hz / d, 100 * p / hz / d }')
  cpu_e=$(awk -v t=$est_ticks -v hz="$hz" -v d="$duration" 'BEGIN { printf "%.1f", 100 * t / hz / d }')
  cpu_m=$(awk -v t=$mon_ticks -v hz="$hz" -v d="$duration" 'BEGIN { printf "%.1f", 100 * t / hz / d }')
  est_hwm=$(rss_kb $est VmHWM); mon_hwm=$(rss_kb $mon VmHWM); plant_hwm=$(rss_kb $plant VmHWM)
  kill -TERM $plant $mon $est 2>/dev/null || true
  wait $plant $mon $est 2>/dev/null || true
  a=$dir/a.json; b=$dir/b.json
  delta() { echo $(( ${2:-0} - ${1:-0} )); }
  dl_req=$(delta "$(svc_field "$a" est deadline_missed)" "$(svc_field "$b" est deadline_missed)")
  dl_off=$(delta "$(svc_field "$a" est deadline_missed_offered)" "$(svc_field "$b" est deadline_missed_offered)")
  mon_dl=$(delta "$(sum_key "$a" deadline_misses)" "$(sum_key "$b" deadline_misses)")
  gaps=$(delta "$(sum_key "$a" sequence_gaps)" "$(sum_key "$b" sequence_gaps)")
  seen=$(count_key "$b" deadline_misses)
  p50=$(json_num "$b" latency_p50_s); p50=${p50:-nan}
  result=FAIL
  if [[ $(svc_field "$b" est deadline_missed) != "" && $dl_req == 0 && $dl_off == 0 && $mon_dl == 0 && $gaps == 0 && $seen == "$n" ]]; then
    result=pass; best=$n
  elif [[ -z $first_fail ]]; then
    first_fail=$n
  fi
  # Resident bytes per variant (whole process, mid-run, divided by the variant count).
  bpv=$(awk -v e="$est_rss" -v m="$mon_rss" -v n="$n" 'BEGIN { printf "%.0f/%.0f", e * 1024 / n, m * 1024 / n }')
  printf '%-8s %-10s %-10s %-10s %-6s %-6s %-10s %-16s %-16s %-16s %-14s %-13s %s\n' "$n" "$dl_req" "$dl_off" "$mon_dl" "$gaps" "$seen" \
    "$(awk -v p="$p50" 'BEGIN { printf "%.0f", p * 1e6 }')" "$(mb $est_rss)/$(mb $est_hwm)" "$(mb $mon_rss)/$(mb $mon_hwm)" \
    "$(mb $plant_rss)/$(mb $plant_hwm)" "$cpu" "$bpv" "$result"
  json_entries+=("$(printf '{"variants": %d, "publish": "%s", "duration_s": %d, "deadline_misses": %d, "estimates_missing": %d, "variants_seen": %d, "cpu_estimator": %s, "cpu_monitor": %s, "rss_estimator_mb": %s, "rss_monitor_mb": %s, "bytes_per_variant_estimator": %s, "bytes_per_variant_monitor": %s, "pass": %s}' \
    "$n" "$mode" "$duration" $((dl_req + dl_off + mon_dl)) "$gaps" "$seen" "$cpu_e" "$cpu_m" "$(mb $est_rss)" "$(mb $mon_rss)" \
    "${bpv%/*}" "${bpv#*/}" "$([[ $result == pass ]] && echo true || echo false)")")
done
{
  echo "["
  for ((i = 0; i < ${#json_entries[@]}; i++)); do
    printf '  %s%s\n' "${json_entries[$i]}" "$([[ $i -lt $((${#json_entries[@]} - 1)) ]] && echo , || true)"
  done
  echo "]"
} >"$out/scale.json"
echo "first failing count: ${first_fail:-none}; wrote $out/scale.json"
echo "largest variant count with zero deadline misses over ${duration} s at 1 kHz: $best (target >= 64)"
echo "(columns: deadline misses during the ${duration} s in the estimator's measurement reader (requested) and"
echo " estimate writer (offered), and per variant at the monitor; estimates missing at the monitor; variants"
echo " seen; whole-run latency p50 of variant 0; resident memory mid-run / peak; CPU of estimator/monitor/plant
 during the interval, % of one core. Logs: $work)"
trap - EXIT
cleanup
