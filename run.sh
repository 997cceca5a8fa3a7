#!/usr/bin/env bash
# derivlab's one entry point for a fresh Debian 12 machine (as root) or a developer checkout.
#   ./run.sh demo   install what is missing, build, run the lab demo (the main job)
#   ./run.sh test   install what is missing, build, run every test (what CI runs)
#   ./run.sh build  install what is missing and build only
#   ./run.sh deps   install the Debian packages only
set -euo pipefail

here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
build_dir=${DERIVLAB_BUILD_DIR:-$here/build}
jobs=${DERIVLAB_JOBS:-$(nproc)}

# Debian 12 packages the build, the tests and the demo need.
packages=(
  build-essential cmake pkg-config
  cyclonedds-dev cyclonedds-tools
  libeigen3-dev libprotobuf-dev protobuf-compiler
  libspdlog-dev libcli11-dev nlohmann-json3-dev libboost-dev
  googletest libgtest-dev libgmock-dev libbenchmark-dev
  gnuplot-nox
  libzstd-dev
  openssl
  prometheus-cpp-dev
  clang libclang-rt-14-dev
  pybind11-dev python3-dev python3-numpy python3-scipy python3-pytest
  libcpp-httplib-dev  # the monitor's live dashboard: its HTTP server
  chromium            # the dashboard's browser test, driven by playwright-core
)

# The check of derivlab's MCAP files by the format's reference TypeScript reader
# (tests/mcap/node) runs Node.js (18 or later) and npm: Debian's are installed only when none is
# on PATH, so a Node.js installed another way is kept.
command -v node >/dev/null || packages+=(nodejs)
command -v npm >/dev/null || packages+=(npm)

log() { printf '[run.sh] %s\n' "$*" >&2; }

deps() {
  local missing=()
  for p in "${packages[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed' || missing+=("$p")
  done
  if ((${#missing[@]} == 0)); then
    log "all ${#packages[@]} Debian packages present"
    return
  fi
  log "installing ${missing[*]}"
  if [[ $(id -u) -ne 0 ]]; then
    log "need root to install packages: run as root or install them yourself"
    exit 1
  fi
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends "${missing[@]}"
}

build() {
  deps
  # The loopback Cyclone DDS profile (hard rule: loopback only on these machines).
  export CYCLONEDDS_URI=${CYCLONEDDS_URI:-file://$here/deploy/cyclonedds/loopback.xml}
  log "configuring in $build_dir"
  cmake -S "$here" -B "$build_dir" -DCMAKE_BUILD_TYPE=RelWithDebInfo >/dev/null
  log "building with $jobs jobs"
  cmake --build "$build_dir" -j "$jobs"
}

run_tests() {
  build
  export CYCLONEDDS_URI=${CYCLONEDDS_URI:-file://$here/deploy/cyclonedds/loopback.xml}
  log "running the test suite"
  (cd "$build_dir" && ctest --output-on-failure -j "$jobs" --timeout 600)
}

demo() {
  build
  export CYCLONEDDS_URI=${CYCLONEDDS_URI:-file://$here/deploy/cyclonedds/loopback.xml}
  local out=${DERIVLAB_OUT:-$here/out}
  local bin=$build_dir/bin
  mkdir -p "$out"
  log "1/3 Chen's oscillator, first derivative, M = 1 and M = 2 (the paper's Fig. 1)"
  "$bin/derivlab" chen --out "$out/chen"
  log "    second derivative, M = 2 and M = 3 (the paper's Fig. 2)"
  "$bin/derivlab" chen --deriv 2 --orders 2,3 --ts 0.0005 --window 0.03 --out "$out/chen"
  log "2/3 the Chen A/B lab: plant, estimators M = j and M = j+1, monitor, over DDS (${DERIVLAB_LAB_S:-15} s)"
  "$bin/derivlab" lab up "$here/deploy/lab/chen-ab.textproto" --duration "${DERIVLAB_LAB_S:-15}" \
    --out "$out/lab"
  log "3/3 the inverted pendulum with a 20 % actuator loss: side-step, diagnosis, swing-up"
  "$bin/derivlab" scenario --fault actuator:0.8 --out "$out/scenario"
  log "done: tables above; CSV files and PNG plots in $out/{chen,lab,scenario}"
}

case "${1:-}" in
  demo) demo ;;
  test) run_tests ;;
  build) build ;;
  deps) deps ;;
  *)
    sed -n '2,7p' "$0"
    exit 2
    ;;
esac
