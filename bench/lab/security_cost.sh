#!/usr/bin/env bash
# What DDS Security costs (by hand, not a test): the Chen A/B lab (deploy/lab/chen-ab.textproto,
# plant at 1 kHz, two estimators, monitor) run PAIRS times without and with `--security`,
# interleaved, on loopback. Per run: the monitor's hop latency (measurement published ->
# estimate received) p50 and p99, the mean over the two variants, and the CPU time (user + sys)
# of all the lab's processes.
#   bench/lab/security_cost.sh            (PAIRS=3 DURATION=20, DERIVLAB_BIN=build/bin)
source "$(dirname "$0")/common.sh"
pairs=${PAIRS:-3}
duration=${DURATION:-20}
export DERIVLAB_DOMAIN=${DERIVLAB_DOMAIN:-58}
"$bin/derivlab" security init "$work/sec" >/dev/null

run() {  # run MODE N: prints "p50_us p99_us cpu_s"
  local out=$work/$1-$2 flags=()
  [[ $1 == secure ]] && flags=(--security "$work/sec")
  local t0 t1 me=$BASHPID
  t0=$(awk '{print $14 + $15 + $16 + $17}' /proc/$me/stat)  # our children's CPU so far (ticks)
  "$bin/derivlab" lab up "$here/deploy/lab/chen-ab.textproto" --duration "$duration" --out "$out" \
    "${flags[@]}" >"$out.log" 2>&1 || { echo "error: lab run failed, see $out.log" >&2; exit 1; }
  t1=$(awk '{print $14 + $15 + $16 + $17}' /proc/$me/stat)
  local tck; tck=$(getconf CLK_TCK)
  /usr/bin/python3 - "$out/report.json" "$t0" "$t1" "$tck" <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))
v = r["variants"]
p50 = sum(x["latency_p50_s"] for x in v) / len(v) * 1e6
p99 = sum(x["latency_p99_s"] for x in v) / len(v) * 1e6
print(f"{p50:.0f} {p99:.0f} {(float(sys.argv[3]) - float(sys.argv[2])) / float(sys.argv[4]):.2f}")
PY
}

printf '%-6s %-8s %10s %10s %10s\n' pair mode p50[us] p99[us] cpu[s]
for i in $(seq 1 "$pairs"); do
  for mode in plain secure; do
    read -r p50 p99 cpu < <(run "$mode" "$i")
    printf '%-6s %-8s %10s %10s %10s\n' "$i" "$mode" "$p50" "$p99" "$cpu"
    echo "$mode $p50 $p99 $cpu" >>"$work/all.txt"
  done
done
/usr/bin/python3 - "$work/all.txt" <<'PY'
import statistics, sys
rows = [l.split() for l in open(sys.argv[1])]
def med(mode, i): return statistics.median(float(r[i]) for r in rows if r[0] == mode)
for name, i in (("hop p50", 1), ("hop p99", 2), ("lab CPU", 3)):
    a, b = med("plain", i), med("secure", i)
    print(f"median {name}: plain {a:g}, secure {b:g}, secure/plain {b / a:.2f}")
PY
