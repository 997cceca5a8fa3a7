#!/usr/bin/env bash
# Runs the Chen A/B lab with the live dashboard and drives the page with chromium
# (dashboard.test.mjs); then checks that the monitor's final report shows the hot swap made
# from the page.
#   run_test.sh SOURCE_DIR NODE_DIR BIN_DIR REPO_DIR WORK_DIR
# Fails (never skips) when node, npm or chromium is missing or the registry cannot be reached.
set -euo pipefail
src=$1 node_dir=$2 bin=$3 repo=$4 work=$5

for tool in node npm; do
  command -v "$tool" >/dev/null || { echo "error: $tool not found on PATH (Node.js 20+ and npm)" >&2; exit 1; }
done
chromium=${DERIVLAB_CHROMIUM:-$(command -v chromium || true)}
[[ -x $chromium ]] || { echo "error: chromium not found (Debian package chromium; or set DERIVLAB_CHROMIUM)" >&2; exit 1; }

mkdir -p "$node_dir"
if ! cmp -s "$src/package-lock.json" "$node_dir/package-lock.json" ||
   [[ ! -d $node_dir/node_modules/playwright-core ]]; then
  cp "$src/package.json" "$src/package-lock.json" "$node_dir/"
  if ! (cd "$node_dir" && npm ci --no-audit --no-fund --loglevel=error); then
    rm -f "$node_dir/package-lock.json"
    echo "error: npm ci in $node_dir failed: the npm registry must be reachable to install playwright-core" >&2
    exit 1
  fi
fi
cp "$src/dashboard.test.mjs" "$node_dir/"

rm -rf "$work"
mkdir -p "$work"
port=$(node -e 'const s=require("net").createServer();s.listen(0,"127.0.0.1",()=>{console.log(s.address().port);s.close()})')
"$bin/derivlab" lab up "$repo/deploy/lab/chen-ab.textproto" --duration 300 --dashboard "$port" \
  --out "$work/lab" >"$work/lab.log" 2>&1 &
lab_pid=$!
stop_lab() {
  if kill -0 "$lab_pid" 2>/dev/null; then
    kill -INT "$lab_pid" 2>/dev/null || true
    wait "$lab_pid" || true
  fi
}
trap stop_lab EXIT

status=0
node "$node_dir/dashboard.test.mjs" --url "http://127.0.0.1:$port/" --token-file "$work/lab/dashboard.token" \
  --chromium "$chromium" --out "$work" || status=$?
stop_lab
trap - EXIT
if ((status != 0)); then
  echo "---- lab output (last 60 lines) ----" >&2
  tail -n 60 "$work/lab.log" >&2
  exit "$status"
fi
# The monitor's final report: m1 ran with M = 1, then (changed from the page) with M = 2.
node -e '
  const r = JSON.parse(require("fs").readFileSync(process.argv[1], "utf8"));
  const m1 = r.variants.find((v) => v.id === "m1");
  if (!m1) { console.error("report.json has no variant m1"); process.exit(1); }
  const orders = m1.segments.map((s) => s.order);
  if (!orders.includes(1) || !orders.includes(2) || m1.order !== 2) {
    console.error("report.json: m1 segments have orders " + JSON.stringify(orders) + ", final order " + m1.order +
                  " (expected M=1 then M=2)");
    process.exit(1);
  }
  console.log("report.json: m1 segments with orders " + JSON.stringify(orders));
' "$work/lab/report.json"
echo "screenshot: $work/dashboard.png"
