#!/usr/bin/env bash
# Instructions per measurement of the estimator hop's middle process (by hand, not a test):
# derivlab-estimator (one variant, M = 1, T = 0.5 s) or the bare relay (derivlab_dds_relay relay)
# under callgrind, fed by derivlab-plant (Chen, 100 Hz so that the process under valgrind keeps
# up, 20 s) and read by the relay's sink; DDS domain 208, loopback profile. Prints the
# instructions of the data listener (take, estimator work, write) per measurement handled,
# which do not move with the machine's load as times do.
#   bench/lab/hop_callgrind.sh estimator|relay      (DERIVLAB_BIN=build/bin)
source "$(dirname "$0")/common.sh"
what=${1:?usage: hop_callgrind.sh estimator|relay}
export DERIVLAB_DOMAIN=208
command -v valgrind >/dev/null || { echo "error: valgrind not installed" >&2; exit 2; }
[[ -x $bin/derivlab_dds_relay ]] || { echo "error: $bin/derivlab_dds_relay not built" >&2; exit 2; }
printf 'name: "chen"\nts_s: 0.01\nduration_s: 20\npacing: REALTIME\nnoise { sigma: 0.01 seed: 3 }\nhealth_period_s: 1\nchen {}\n' >"$work/plant.textproto"
printf 'name: "est"\nts_s: 0.01\nsigma: 0.01\nsource: "chen"\nvariant { id: "m1" channel: "x1" deriv: 1 order: 1 window_s: 0.5 }\n' >"$work/est.textproto"
"$bin/derivlab_dds_relay" sink --ts 0.01 --duration 50 >"$work/sink.log" 2>&1 &
sink=$!
pids+=($sink)
case $what in
  relay)
    valgrind --tool=callgrind --callgrind-out-file="$work/cg.out" \
      "$bin/derivlab_dds_relay" relay --ts 0.01 --duration 45 >"$work/mid.log" 2>&1 &
    listener='RunRelay.*lambda\(\)#1}>::_M_invoke' ;;
  estimator)
    valgrind --tool=callgrind --callgrind-out-file="$work/cg.out" \
      "$bin/derivlab-estimator" --config "$work/est.textproto" --duration 45 >"$work/mid.log" 2>&1 &
    listener='EstimatorNode::OnMeasurements\(\) \[' ;;
  *) echo "error: $what is not estimator or relay" >&2; exit 2 ;;
esac
mid=$!
pids+=($mid)
sleep 10  # valgrind's start and discovery
"$bin/derivlab-plant" --config "$work/plant.textproto" >"$work/plant.log" 2>&1 || { echo "error: plant failed; logs in $work" >&2; exit 1; }
wait "$mid" || true
wait "$sink" || true
n=$(awk '/^relay hop:/ { print $3; exit }' "$work/sink.log")
ir=$(callgrind_annotate --inclusive=yes "$work/cg.out" 2>/dev/null | grep -v '=>' | grep -E "$listener" | head -1 | awk '{ gsub(",", "", $1); print $1 }')
[[ -n $n && -n $ir && $n -gt 0 ]] || { echo "error: no figures; logs in $work" >&2; exit 1; }
awk -v w="$what" -v ir="$ir" -v n="$n" 'BEGIN { printf "%s: %d measurements relayed, %.0f instructions per measurement in the data listener\n", w, n, ir / n }'
echo "(callgrind output and logs: $work)"
trap - EXIT
cleanup
