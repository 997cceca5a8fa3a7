#!/usr/bin/env bash
# Instructions per sample of the estimator kernels (valgrind's callgrind), which do not move with
# the machine's load as times do. Each figure is (Ir(2N) - Ir(N)) / N of two runs of
# derivlab_kernel_count, so start-up and design costs cancel, less the same for making the
# signal alone (path none). Needs valgrind.
#   bench/estimator/callgrind.sh [build dir, default build] [N, default 20000]
# Prints a Markdown table: path, n+1, M, instructions per sample (for alone64/shared64/bank64*: per
# sample and variant, i.e. divided by 64).
set -euo pipefail
build=${1:-build}
n=${2:-20000}
bin=$build/bin/derivlab_kernel_count
[[ -x $bin ]] || { echo "no $bin: cmake --build $build --target derivlab_kernel_count" >&2; exit 1; }
command -v valgrind >/dev/null || { echo "valgrind is not installed" >&2; exit 1; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
count() {  # count <path> <taps> <M> <samples>: total instructions of one run
  valgrind --tool=callgrind --callgrind-out-file="$tmp/out" "$bin" "$@" >/dev/null 2>"$tmp/err" ||
    { cat "$tmp/err" >&2; exit 1; }
  sed -n 's/^summary: *//p' "$tmp/out"
}
echo "| path | n+1 | M | instructions per sample |"
echo "|---|---|---|---|"
base=$(( $(count none 51 1 $((2 * n))) - $(count none 51 1 "$n") ))
run() {  # run <path> <taps> <M> [divisor]
  local a b
  a=$(count "$1" "$2" "$3" "$n")
  b=$(count "$1" "$2" "$3" $((2 * n)))
  echo "| $1 | $2 | $3 | $(awk -v a="$a" -v b="$b" -v z="$base" -v n="$n" -v d="${4:-1}" 'BEGIN { printf "%.1f", (b - a - z) / n / d }') |"
}
for taps in ${TAPS:-51 251 1001}; do
  for m in ${ORDERS:-1 2 3}; do
    for path in stream direct_loop filter_direct filter_moments; do run $path "$taps" "$m"; done
  done
done
for path in alone64 shared64 bank64 bank64_span; do run $path 51 3 64; done
