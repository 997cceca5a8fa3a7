#!/usr/bin/env bash
# Dashboard benchmark (by hand, not a test):
#  1. derivlab-monitor's CPU over WINDOW seconds (default 20) with 8 variants at 1 kHz: without
#     the dashboard, with it but no page open, and with the page open in chromium;
#  2. the page's frames per second (requestAnimationFrame callbacks counted in the browser) with
#     64 variants at 1 kHz.
#   bench/dashboard/dashboard.sh       WINDOW=20 DERIVLAB_BIN=build/bin REPEAT=1 FPS_RUNS=1
# The machine is shared and loaded: REPEAT=N runs the three 8-variant cases N times, interleaved
# (no dashboard, no page, page, no dashboard, ...), and prints every run and the medians;
# FPS_RUNS=0 skips the 64-variant case; PERF_DIR=DIR records a perf profile of the monitor in
# each case (DIR/CASE.perf.data; it adds perf's own cost to the CPU figures). DERIVLAB_DOMAIN (default 141) is the DDS domain.
# Needs chromium and playwright-core, installed by the dashboard test into
# build/tests/dashboard/node (run `ctest -R dashboard_browser` once), or NODE_DIR.
source "$(dirname "$0")/../lab/common.sh"
window=${WINDOW:-20}
node_dir=${NODE_DIR:-$here/build/tests/dashboard/node}
[[ -d $node_dir/node_modules/playwright-core ]] ||
  { echo "error: no playwright-core in $node_dir (run the dashboard test once, or set NODE_DIR)" >&2; exit 2; }
chromium=${DERIVLAB_CHROMIUM:-$(command -v chromium)}
export DERIVLAB_DOMAIN=${DERIVLAB_DOMAIN:-141}
repeat=${REPEAT:-1} fps_runs=${FPS_RUNS:-1}
cp "$(dirname "$0")/fps.mjs" "$node_dir/"
free_port() { node -e 'const s=require("net").createServer();s.listen(0,"127.0.0.1",()=>{console.log(s.address().port);s.close()})'; }
cpu_ticks() { awk '{print $14 + $15}' "/proc/$1/stat" 2>/dev/null || echo 0; }
hz=$(getconf CLK_TCK)

# run CASE N_VARIANTS DASHBOARD(0/1) PAGE(none|cpu|fps)
run() {
  local name=$1 n=$2 dash=$3 page=$4 dir=$work/$1
  mkdir -p "$dir"
  {
    printf 'name: "est"\nts_s: 0.001\nsigma: 0.01\nsource: "chen"\nhealth_period_s: 1\n'
    for ((i = 0; i < n; i++)); do
      printf 'variant { id: "v%02d" channel: "x1" deriv: 1 order: %d window_s: 0.05 at: "end" }\n' "$i" $((1 + i % 3))
    done
  } >"$dir/est.textproto"
  monitor_config >"$dir/monitor.textproto"
  plant_config 0 0.01 >"$dir/plant.textproto"
  local port=0 pids_here=()
  if ((dash)); then port=$(free_port); fi
  DERIVLAB_OUT=$dir DERIVLAB_DASHBOARD_PORT=$( ((dash)) && echo "$port" ) \
    "$bin/derivlab-monitor" --config "$dir/monitor.textproto" >"$dir/monitor.log" 2>&1 &
  local mon=$!; pids+=("$mon"); pids_here+=("$mon")
  "$bin/derivlab-estimator" --config "$dir/est.textproto" >"$dir/est.log" 2>&1 &
  pids+=($!); pids_here+=($!)
  sleep 1
  "$bin/derivlab-plant" --config "$dir/plant.textproto" >"$dir/plant.log" 2>&1 &
  pids+=($!); pids_here+=($!)
  sleep 5  # discovery and the first full windows
  local browser="" load=""
  if [[ $page != none ]]; then
    # Open for the whole CPU window, which starts once the page has loaded and plots (the load,
    # /api/state and the page's files, is a cost paid once per page: reported apart).
    local l0 s0
    l0=$(cpu_ticks "$mon") s0=$(date +%s.%N)
    node "$node_dir/fps.mjs" "http://127.0.0.1:$port/" "$chromium" $((window + 3)) >"$dir/fps.txt" 2>"$dir/fps.err" &
    browser=$!
    for ((i = 0; i < 900; i++)); do
      grep -q '^loaded' "$dir/fps.txt" 2>/dev/null && break
      kill -0 "$browser" 2>/dev/null || { echo "error: the page did not load: $(tail -n 3 "$dir/fps.err")" >&2; exit 1; }
      sleep 0.1
    done
    load=$(awk -v a="$l0" -v b="$(cpu_ticks "$mon")" -v hz="$hz" -v s0="$s0" -v s1="$(date +%s.%N)" \
      'BEGIN { printf "%.2f CPU-s in %.1f s", (b - a) / hz, s1 - s0 }')
    sleep 1
  fi
  local t0 t1
  t0=$(cpu_ticks "$mon")
  if [[ -n ${PERF_DIR:-} ]]; then  # a profile of the monitor over the window (perf record -g)
    mkdir -p "$PERF_DIR"
    perf record -q -F 499 -g -o "$PERF_DIR/$name.perf.data" -p "$mon" -- sleep "$window" 2>/dev/null
  else
    sleep "$window"
  fi
  t1=$(cpu_ticks "$mon")
  [[ -n $browser ]] && wait "$browser"
  local cpu
  cpu=$(awk -v a="$t0" -v b="$t1" -v w="$window" -v hz="$hz" 'BEGIN { printf "%.1f", 100 * (b - a) / hz / w }')
  results+=("$name $cpu")
  printf '%-28s variants %3d  monitor CPU %5s %%' "$name" "$n" "$cpu"
  [[ -n $load ]] && printf '  page load: monitor %s' "$load"
  [[ -s $dir/fps.txt ]] && printf '  page: %s' "$(tail -n 1 "$dir/fps.txt")"
  printf '\n'
  for p in "${pids_here[@]}"; do kill -TERM "$p" 2>/dev/null || true; done
  for p in "${pids_here[@]}"; do wait "$p" 2>/dev/null || true; done
}

results=()
for ((r = 0; r < repeat; r++)); do
  run no-dashboard 8 0 none
  run dashboard-no-page 8 1 none
  run dashboard-page-open 8 1 cpu
done
if ((repeat > 1)); then
  for name in no-dashboard dashboard-no-page dashboard-page-open; do
    printf '%s\n' "${results[@]}" | awk -v n="$name" '$1 == n {print $2}' | sort -g |
      awk -v n="$name" '{v[NR] = $1; all = all " " $1}
        END {m = NR % 2 ? v[(NR + 1) / 2] : (v[NR / 2] + v[NR / 2 + 1]) / 2;
             printf "%-28s median monitor CPU %5.2f %% of %d runs:%s\n", n, m, NR, all}'
  done
fi
for ((r = 0; r < fps_runs; r++)); do
  run dashboard-64-variants 64 1 fps
done
