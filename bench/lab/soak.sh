#!/usr/bin/env bash
# Soak benchmark (by hand, not a test): the Chen lab at 1 kHz for DURATION seconds (default
# 3600) with one estimator hosting 8 variants, checking that no service's resident memory keeps
# growing and that nothing is lost on the reliable estimate stream.
#   bench/lab/soak.sh      DURATION=3600 WARMUP=300 OUT=out/soak DERIVLAB_BIN=build/bin
# Plant (Chen, real time), estimator (8 variants: j = 1 and 2, M = j and j + 1, T = 50 and
# 100 ms) and monitor (every estimate, no aligned record, no plots) run on DDS domain
# $DERIVLAB_DOMAIN (default 219, used by nothing else). Every SAMPLE_S seconds (default 5) the
# VmRSS of the three processes (from /proc) goes to OUT/rss.csv; every PROGRESS_S seconds
# (default 60) a progress line is printed. At the end:
#   - VmRSS of each process at WARMUP s (after start-up, the first full windows, the monitor's
#     bounded latency store filling) and at the end, the drift (end minus warm-up) and the peak
#     after warm-up; drift above DRIFT_MAX_KB (default 1024 = 1 MB) fails;
#   - from the monitor's final report.json (OUT/report.json), per variant: estimates received
#     against the ones expected (the estimator's last output number per variant = received +
#     sequence gaps; and the plant's samples against the estimator's input), sequence gaps,
#     source gaps, deadline misses, liveliness losses; and the DDS counters of every service
#     (sample lost/rejected, input gaps). Anything lost fails.
#   - OUT/rss.png: VmRSS over time; below it the allocated bytes and receive-buffer pages.
#   - beside VmRSS, per process, from /proc/PID/smaps: the resident part of the [heap], of
#     glibc's thread arenas, of the anonymous mappings of n x 1028 kB (Cyclone's 1 MiB receive
#     buffers, Sizing/ReceiveBufferSize, while glibc serves them by mmap) and of all anonymous
#     memory; and glibc's allocated bytes (mallinfo2 in use + mmapped, written by the preloaded
#     libderivlab_mallstat.so, see mallstat.c; MALLSTAT_SO= runs without it). Allocated bytes
#     growing by more than DRIFT_MAX_KB after the warm-up (the median of the last minute against
#     that of the first minute) fail: a leak or a growing container.
# Exit status: 0 all good, 1 something lost or drift too large, 2 set-up error.
source "$(dirname "$0")/common.sh"
duration=${DURATION:-3600}
warmup=${WARMUP:-300}
sample_s=${SAMPLE_S:-5}
progress_s=${PROGRESS_S:-60}
drift_max_kb=${DRIFT_MAX_KB:-1024}
out=${OUT:-out/soak}
export DERIVLAB_DOMAIN=${DERIVLAB_DOMAIN:-219}
pyth=/usr/bin/python3
(( warmup < duration )) || { echo "error: WARMUP=$warmup must be below DURATION=$duration" >&2; exit 2; }
mkdir -p "$out"
out=$(cd "$out" && pwd)
rm -f "$out/rss.csv" "$out/report.json" "$out/rss.png" "$out"/mallstat-*.csv
mallstat_so=${MALLSTAT_SO-$bin/../bench/lab/libderivlab_mallstat.so}
if [[ -n $mallstat_so && ! -f $mallstat_so ]]; then
  echo "error: $mallstat_so not built (target derivlab_mallstat; MALLSTAT_SO= runs without it)" >&2; exit 2
fi
# preload NAME: the environment that makes a service write glibc's heap figures to OUT.
preload() {
  [[ -n $mallstat_so ]] && echo "LD_PRELOAD=$mallstat_so DERIVLAB_MALLSTAT=$out/mallstat-$1.csv DERIVLAB_MALLSTAT_PERIOD_S=$sample_s"
  return 0
}
# smaps_kb PID: resident kB of the main heap ([heap]), of glibc's thread arenas (anonymous
# read-write mappings starting on a 64 MiB boundary), of the other anonymous mappings of n x
# 1028 kB (mmap'd Cyclone receive buffers, 1 MiB each, which the kernel may merge into one
# mapping when adjacent) and of all anonymous memory.
smaps_kb() {
  awk '/^[0-9a-f]+-[0-9a-f]+ / {
         split($1, r, "-"); a = r[1]; n = length(a)
         kind = ($6 == "[heap]") ? "h" : (NF > 5 ? "" : \
                (substr(a, n - 5) == "000000" && index("048c", substr(a, n - 6, 1)) && $2 == "rw-p") ? "a" : "m")
         next }
       $1 == "Size:" { size = $2 }
       $1 == "Rss:" { if (kind == "h") h += $2; else if (kind == "a") ar += $2
                      else if (kind == "m" && size % 1028 == 0) b += $2 }
       $1 == "Anonymous:" { an += $2 }
       END { printf "%d,%d,%d,%d", h, ar, b, an }' "/proc/$1/smaps" 2>/dev/null || echo ",,,"
}
# alloc_kb NAME: glibc's allocated kB (in use in arenas + mmapped chunks), newest sample.
alloc_kb() {
  [[ -n $mallstat_so ]] || { echo ""; return; }
  tail -n 1 "$out/mallstat-$1.csv" 2>/dev/null | awk -F, 'NF >= 6 && $1 != "t_s" { print $4 + $6 }'
}

{
  printf 'name: "est"\nts_s: 0.001\nsigma: 0.01\nsource: "chen"\nhealth_period_s: 1\n'
  i=0
  for deriv in 1 2; do
    for order in $deriv $((deriv + 1)); do
      for window in 0.05 0.1; do
        printf 'variant { id: "v%d" channel: "x1" deriv: %d order: %d window_s: %s }\n' "$i" "$deriv" "$order" "$window"
        i=$((i + 1))
      done
    done
  done
} >"$work/est.textproto"
{ monitor_config; printf 'report_period_s: 5\n'; } >"$work/monitor.textproto"
plant_config "$duration" 0.01 >"$work/plant.textproto"

echo "soak: ${duration} s at 1 kHz, 8 variants, DDS domain $DERIVLAB_DOMAIN, warm-up ${warmup} s, out $out, logs $work"
env $(preload monitor) "$bin/derivlab-monitor" --config "$work/monitor.textproto" --out "$work/monitor" >"$work/monitor.log" 2>&1 & mon=$!; pids+=($mon)
env $(preload estimator) "$bin/derivlab-estimator" --config "$work/est.textproto" >"$work/est.log" 2>&1 & est=$!; pids+=($est)
sleep 3
env $(preload plant) "$bin/derivlab-plant" --config "$work/plant.textproto" >"$work/plant.log" 2>&1 & plant=$!; pids+=($plant)
t0=$(date +%s)

mb() { awk -v k="$1" 'BEGIN { printf "%.1f", k / 1024 }'; }
cols=t_s,plant_kb,estimator_kb,monitor_kb
for n in plant estimator monitor; do cols+=",${n}_heap_rss_kb,${n}_arenas_rss_kb,${n}_rbuf_rss_kb,${n}_anon_kb,${n}_alloc_kb"; done
echo "$cols" >"$out/rss.csv"
next_progress=0
while kill -0 "$plant" 2>/dev/null; do
  t=$(( $(date +%s) - t0 ))
  p=$(rss_kb $plant VmRSS); e=$(rss_kb $est VmRSS); m=$(rss_kb $mon VmRSS)
  # The plant may have ended between the check and the read: keep only complete rows.
  if [[ -n $p && -n $e && -n $m && $p != 0 ]]; then
    extra=""
    for n in plant:$plant estimator:$est monitor:$mon; do
      extra+=",$(smaps_kb ${n#*:}),$(alloc_kb ${n%%:*})"
    done
    echo "$t,$p,$e,$m$extra" >>"$out/rss.csv"
    if (( t >= next_progress )); then
      printf 'soak: %5d s  RSS MB  plant %s  estimator %s  monitor %s\n' "$t" "$(mb $p)" "$(mb $e)" "$(mb $m)"
      next_progress=$(( next_progress + progress_s ))
    fi
  fi
  kill -0 $est 2>/dev/null && kill -0 $mon 2>/dev/null ||
    { echo "error: estimator or monitor ended early (logs $work)" >&2; exit 1; }
  # The service counters that matter are those before the plant's stop (afterwards the
  # estimator's readers and writers miss deadlines by design): keep the newest running report.
  cp "$work/monitor/report.json" "$work/running.json" 2>/dev/null || true
  sleep "$sample_s"
done
wait $plant || { echo "error: the plant failed (log $work/plant.log)" >&2; exit 1; }
# The plant announced its stop: let the last estimates arrive, then the final report.
sleep 2
kill -TERM $est $mon 2>/dev/null || true
wait $est $mon 2>/dev/null || true
cp "$work/monitor/report.json" "$out/report.json" ||
  { echo "error: the monitor wrote no report.json (log $work/monitor.log)" >&2; exit 1; }

gnuplot <<EOF || echo "warning: gnuplot failed, no rss.png" >&2
set terminal pngcairo size 1000,900
set output "$out/rss.png"
set datafile separator ","
set title "derivlab soak: resident memory (VmRSS), Chen 1 kHz, 8 variants, ${duration} s"
set xlabel "t [s]"
set ylabel "VmRSS [MB]"
set key top left
set grid
set arrow from $warmup, graph 0 to $warmup, graph 1 nohead dashtype 2
set multiplot layout 2,1
plot "$out/rss.csv" using 1:(\$2/1024) with lines lw 2 lc 1 title "plant", \
     "" using 1:(\$3/1024) with lines lw 2 lc 2 title "estimator (8 variants)", \
     "" using 1:(\$4/1024) with lines lw 2 lc 3 title "monitor"
set title "glibc's allocated bytes (dashed) and the resident part of the 1 MiB receive-buffer maps (solid)"
set ylabel "MB"
plot "$out/rss.csv" using 1:(\$9/1024) with lines dt 2 lw 2 lc 1 title "plant allocated", \
     "" using 1:(\$14/1024) with lines dt 2 lw 2 lc 2 title "estimator allocated", \
     "" using 1:(\$19/1024) with lines dt 2 lw 2 lc 3 title "monitor allocated", \
     "" using 1:(\$7/1024) with lines lw 1 lc 1 notitle, \
     "" using 1:(\$12/1024) with lines lw 1 lc 2 notitle, \
     "" using 1:(\$17/1024) with lines lw 1 lc 3 notitle
unset multiplot
EOF

status=0
"$pyth" - "$out/rss.csv" "$out/report.json" "$warmup" "$drift_max_kb" "$work/running.json" <<'EOF' || status=$?
import csv, json, sys
rss_csv, report_json, warmup, drift_max_kb, running_json = sys.argv[1], sys.argv[2], float(sys.argv[3]), float(sys.argv[4]), sys.argv[5]
def num(x):
    return float(x) if x not in (None, "") else None
rows = [{k: num(v) for k, v in r.items()} for r in csv.DictReader(open(rss_csv))]
bad = []
after = [r for r in rows if r["t_s"] >= warmup]
if not after:
    sys.exit(f"error: {rss_csv}: no sample after the warm-up of {warmup:.0f} s")
w, end = after[0], after[-1]
names = ["plant", "estimator", "monitor"]
print(f"\nresident memory (VmRSS, MB) at {w['t_s']:.0f} s (after warm-up) and at the end ({end['t_s']:.0f} s):")
print(f"{'process':<12} {'start':>8} {'warm-up':>8} {'end':>8} {'drift':>8} {'peak after warm-up':>19}")
for name in names:
    k = f"{name}_kb"
    drift = end[k] - w[k]
    peak = max(r[k] for r in after)
    print(f"{name:<12} {rows[0][k] / 1024:8.1f} {w[k] / 1024:8.1f} {end[k] / 1024:8.1f} {drift / 1024:+8.2f} {peak / 1024:19.1f}")
    if drift > drift_max_kb:
        bad.append(f"{name}: VmRSS drift {drift:.0f} kB after warm-up above {drift_max_kb:.0f} kB")
# Where the resident memory sits, and what the program holds: glibc's allocated bytes grow
# with a leak or a growing container; pages the allocator keeps or a receive buffer touches
# move VmRSS with the allocated bytes flat.
parts = [("alloc", "allocated (glibc)"), ("anon", "anonymous RSS"), ("heap_rss", "[heap] RSS"),
         ("arenas_rss", "thread arenas RSS"), ("rbuf_rss", "1 MiB maps RSS")]
print(f"\nafter warm-up, MB: value at warm-up -> end (drift) [min..max]")
for name in names:
    print(f"{name}:")
    for key, label in parts:
        k = f"{name}_{key}_kb"
        vals = [r.get(k) for r in after if r.get(k) is not None]
        if not vals or w.get(k) is None or end.get(k) is None:
            print(f"  {label:<19} -")
            continue
        drift = end[k] - w[k]
        print(f"  {label:<19} {w[k] / 1024:6.2f} -> {end[k] / 1024:6.2f} ({drift / 1024:+.2f}) "
              f"[{min(vals) / 1024:.2f}..{max(vals) / 1024:.2f}]")
        if key == "alloc":
            # Buffers come and go (a receive buffer of 1 MiB is replaced by a new one before the
            # old one is freed; a large block may be freed and allocated again): judge the
            # median of the first and of the last minute, which a leak or a growing container
            # raises as well.
            first = sorted(r[k] for r in after if r["t_s"] < w["t_s"] + 60 and r.get(k) is not None)
            last = sorted(r[k] for r in after if r["t_s"] > end["t_s"] - 60 and r.get(k) is not None)
            med_drift = last[len(last) // 2] - first[len(first) // 2]
            print(f"  {'':<19} median of the first minute {first[len(first) // 2] / 1024:.2f}, of the last "
                  f"minute {last[len(last) // 2] / 1024:.2f} ({med_drift / 1024:+.2f})")
            if med_drift > drift_max_kb:
                bad.append(f"{name}: allocated bytes grew by {med_drift:.0f} kB after warm-up "
                           f"(median of the first and last minute), above {drift_max_kb:.0f} kB")

rep = json.load(open(report_json))
try:
    running = json.load(open(running_json))
except (OSError, ValueError):
    running = {}
if not rep.get("final_summary", True):
    bad.append(f"{report_json}: not the monitor's final report (final_summary false)")
svc = {s["service"]: s for s in rep.get("services", [])}
plant_out = svc.get("chen", {}).get("samples_out")
est = svc.get("est", {})
est_in, est_out = est.get("samples_in"), est.get("samples_out")
mon_in = svc.get("monitor", {}).get("samples_in")
reader = rep.get("estimate_reader", {})
print(f"\nmeasurements: plant published {plant_out}, estimator received {est_in} (input gaps {est.get('gaps')})")
print(f"estimates:    estimator published {est_out}, monitor received {mon_in} "
      f"(DDS sample lost {reader.get('samples_lost')}, rejected {reader.get('samples_rejected')})")
if None in (plant_out, est_in, est_out, mon_in):
    bad.append("the final report lacks the health of chen, est or monitor")
else:
    if est_out != mon_in:
        bad.append(f"estimates: the monitor received {mon_in} of the {est_out} the estimator published")
    if est.get("gaps", 0) != 0:
        bad.append(f"measurements: {est['gaps']} missing inside the estimator's input stream")
    if est_in != plant_out:
        # Volatile durability: samples published before the writer matched the estimator's reader
        # are not delivered; with no gap inside the stream, that is where the difference lies.
        print(f"  ({plant_out - est_in} measurement(s) not received, with no gap inside the stream: "
              "published before the plant's writer matched the estimator, or after its reader ended)")
for key in ("samples_lost", "samples_rejected"):
    if reader.get(key, 0) != 0:
        bad.append(f"monitor estimate reader: DDS {key} {reader[key]}")
print(f"\n{'variant':<8} {'j':>2} {'M':>2} {'T[ms]':>6} {'received':>9} {'expected':>9} {'seq gaps':>9} "
      f"{'src gaps':>9} {'dl miss':>8} {'liv lost':>8}")
variants = rep.get("variants", [])
if len(variants) != 8:
    bad.append(f"{len(variants)} variants reached the monitor, not 8")
for v in variants:
    # The estimator numbers its outputs 1, 2, ... without gaps and publishes one per input
    # sample: expected are as many as the estimator's inputs.
    expected = est_in if est_in is not None else v["received"] + v["sequence_gaps"]
    print(f"{v['id']:<8} {v['deriv']:>2} {v['order']:>2} {v['window_s'] * 1e3:6.0f} {v['received']:>9} {expected:>9} "
          f"{v['sequence_gaps']:>9} {v['source_gaps']:>9} {v['deadline_misses']:>8} {v['liveliness_lost']:>8}")
    for key in ("sequence_gaps", "source_gaps", "deadline_misses"):
        if v[key] != 0:
            bad.append(f"variant {v['id']}: {key} {v[key]}")
    if v["received"] != expected:
        bad.append(f"variant {v['id']}: received {v['received']} estimates, expected {expected}")
print("\nservice counters at the last report before the plant's stop"
      f" (t = {running.get('uptime_s', float('nan')):.0f} s of the monitor):")
print(f"{'service':<8} {'in':>9} {'out':>9} {'gaps':>5} {'dl req':>6} {'dl off':>6} {'lost':>5} {'liv lost':>8}")
for s in running.get("services", []):
    print(f"{s['service']:<8} {s['samples_in']:>9} {s['samples_out']:>9} {s['gaps']:>5} {s['deadline_missed']:>6} "
          f"{s['deadline_missed_offered']:>6} {s['samples_lost']:>5} {s['liveliness_lost']:>8}")
    for key in ("gaps", "samples_lost", "liveliness_lost", "deadline_missed", "deadline_missed_offered"):
        if s.get(key, 0) != 0:
            bad.append(f"service {s['service']}: {key} {s[key]} (before the plant's stop)")
if bad:
    print("\nFAIL:\n  " + "\n  ".join(bad))
    sys.exit(1)
print(f"\npass: nothing lost, VmRSS drift after warm-up within {drift_max_kb:.0f} kB for every process")
EOF
echo "files: $out/rss.csv $out/report.json $out/rss.png (logs $work)"
exit $status
