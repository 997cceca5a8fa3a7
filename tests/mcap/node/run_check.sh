#!/usr/bin/env bash
# Installs the reference TypeScript reader (npm ci, pinned by package-lock.json) into a folder
# of the build tree, writes the sample file with the C++ writer and runs check.mjs on it; then
# has the reference TypeScript writer copy it (rewrite.mjs) and checks the copy with derivlab's
# reader.
#   run_check.sh SOURCE_DIR NODE_DIR SAMPLE_PROGRAM WORK_DIR
# Fails (never skips) when node or npm is missing or the registry cannot be reached.
set -euo pipefail
src=$1 node_dir=$2 sample=$3 work=$4

for tool in node npm; do
  if ! command -v "$tool" >/dev/null; then
    echo "error: $tool not found on PATH: the reference reader check needs Node.js 18+ and npm" >&2
    exit 1
  fi
done

# npm ci again whenever the lock file changed since the last install.
mkdir -p "$node_dir"
if ! cmp -s "$src/package-lock.json" "$node_dir/package-lock.json" ||
   [[ ! -d $node_dir/node_modules/@mcap/core ]]; then
  cp "$src/package.json" "$src/package-lock.json" "$node_dir/"
  if ! (cd "$node_dir" && npm ci --no-audit --no-fund --loglevel=error); then
    rm -f "$node_dir/package-lock.json"
    echo "error: npm ci in $node_dir failed: the npm registry must be reachable to install" \
         "@mcap/core and @foxglove/omgidl-serialization (see the npm output above)" >&2
    exit 1
  fi
fi
cp "$src/check.mjs" "$src/rewrite.mjs" "$node_dir/"

mkdir -p "$work"
"$sample" "$work/reference.mcap" "$work/reference.json"
node "$node_dir/check.mjs" "$work/reference.mcap" "$work/reference.json"
node "$node_dir/rewrite.mjs" "$work/reference.mcap" "$work/rewritten.mcap"
"$sample" --check "$work/rewritten.mcap"
