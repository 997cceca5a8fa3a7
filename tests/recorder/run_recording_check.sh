#!/usr/bin/env bash
# Records a short Chen A/B lab with `derivlab lab up --record` (DDS domain 114) and has the
# format's reference TypeScript reader decode every message with the recorded omgidl schema
# (recording.mjs), as Foxglove does. The reader (pinned by tests/mcap/node/package-lock.json)
# is installed with `npm ci` into NODE_DIR.
#   run_recording_check.sh SOURCE_DIR BIN_DIR NODE_DIR WORK_DIR
# Fails (never skips) when node or npm is missing or the registry cannot be reached.
set -euo pipefail
src=$1 bin=$2 node_dir=$3 work=$4

for tool in node npm; do
  if ! command -v "$tool" >/dev/null; then
    echo "error: $tool not found on PATH: the recording check needs Node.js 18+ and npm" >&2
    exit 1
  fi
done
lock=$src/tests/mcap/node/package-lock.json
mkdir -p "$node_dir"
if ! cmp -s "$lock" "$node_dir/package-lock.json" || [[ ! -d $node_dir/node_modules/@mcap/core ]]; then
  cp "$src/tests/mcap/node/package.json" "$lock" "$node_dir/"
  if ! (cd "$node_dir" && npm ci --no-audit --no-fund --loglevel=error); then
    rm -f "$node_dir/package-lock.json"
    echo "error: npm ci in $node_dir failed: the npm registry must be reachable" >&2
    exit 1
  fi
fi
cp "$src/tests/recorder/recording.mjs" "$node_dir/"

rm -rf "$work"
mkdir -p "$work"
DERIVLAB_DOMAIN=114 "$bin/derivlab" lab up "$src/deploy/lab/chen-ab.textproto" --duration 4 \
  --out "$work/out" --record "$work/run.mcap" > "$work/lab.log" 2>&1 || {
  cat "$work/lab.log"
  echo "error: the recorded lab failed (log above)" >&2
  exit 1
}
node "$node_dir/recording.mjs" "$work/run.mcap"
