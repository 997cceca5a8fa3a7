# Shared helpers of the lab benchmarks (sourced, not run).
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
# Hard rule: loopback only.
export CYCLONEDDS_URI=${CYCLONEDDS_URI:-file://$here/deploy/cyclonedds/loopback.xml}
bin=${DERIVLAB_BIN:-$here/build/bin}
for exe in derivlab-plant derivlab-estimator derivlab-monitor; do
  [[ -x $bin/$exe ]] || { echo "error: $bin/$exe not built (set DERIVLAB_BIN to the build's bin/)" >&2; exit 2; }
done
work=$(mktemp -d /tmp/derivlab-bench.XXXXXX)
pids=()
cleanup() { for p in "${pids[@]}"; do kill -9 "$p" 2>/dev/null || true; done; }
trap cleanup EXIT

# json_num FILE KEY [N]: the N-th (default 1st) numeric value of "KEY" in an indented JSON file.
json_num() {
  grep -o "\"$2\": [-0-9.eE+]*" "$1" | sed -n "${3:-1}p" | awk '{print $2}'
}
# rss_kb PID FIELD: VmRSS or VmHWM of a process in kB.
rss_kb() { awk -v f="$2:" '$1 == f {print $2}' "/proc/$1/status" 2>/dev/null || echo 0; }

plant_config() {  # plant_config DURATION_S SIGMA
  printf 'name: "chen"\nts_s: 0.001\nduration_s: %s\npacing: REALTIME\nnoise { sigma: %s seed: 3 }\nhealth_period_s: 1\nchen {}\n' "$1" "$2"
}
monitor_config() {
  printf 'name: "monitor"\nts_s: 0.001\nsource: "chen"\ndelay_window_s: 1\nrecord_s: 0\nplots: false\nprint_table: false\n'
}
