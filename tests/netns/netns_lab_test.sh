#!/bin/bash
# The lab across several hosts, on one machine: every host is a network namespace of its own,
# joined by veth pairs to a bridge in one more namespace (10.213.0.0/24, no route out). Each
# service runs in its host's namespace with the real lab's Cyclone DDS profile
# (deploy/cyclonedds/lab-network.xml: multicast SPDP discovery on the host's interface, named
# through DERIVLAB_DDS_INTERFACE), started directly with the configs its lab file lists. The
# same lab on loopback (deploy/cyclonedds/loopback.xml) is the reference.
#
#   netns_lab_test.sh chen       Chen A/B lab: plant on h1, est-m1/est-m2 on h2, monitor on h3;
#                                loopback vs hosts, then 5 % and 20 % packet loss on h2, then a
#                                2 s partition of h2
#   netns_lab_test.sh chen-secure  the Chen A/B lab with DDS Security: plant h1, est-m1 h2, est-m2
#                                h3, monitor h4, each as its role's identity; an operator's
#                                set-variant from h5; a stranger on h6 without credentials (a
#                                recorder, a set-variant): nothing reaches it, it changes nothing
#   netns_lab_test.sh chen-secure-cost  (by hand) hop latency and CPU, plain vs secured
#   netns_lab_test.sh pendulum   the lockstep pendulum lab (deploy/lab/pendulum-lockstep.textproto):
#                                plant on h1, estimators on h2, diagnosis and controller on h3,
#                                monitor and `derivlab lab events` on h4; loopback vs hosts vs
#                                5 % and 20 % loss on h2 until the stabilisation: the same results
#                                bit for bit; then h2 cut off for 2 s while the pole is balanced:
#                                the controller fails over or stops safely
#   netns_lab_test.sh pendulum-partition   (by hand) h2 cut off for 2 s while the pole is balanced:
#                                the controller's backup switch and safe stop
#
# Needs root and `ip netns`; without them it fails (exit 1) and says why. Environment:
# DERIVLAB_BIN_DIR (the built executables), DERIVLAB_NETNS_DOMAIN (DDS domain of the loopback
# reference runs), DERIVLAB_NETNS_KEEP=1 keeps the work folder. Namespaces and links are named
# after this process (dlnet-<case>-<pid>-...) and removed on every way out; a namespace left
# by a run that was killed (its pid is gone) is removed by the next run.
set -euo pipefail

CASE=${1:?usage: netns_lab_test.sh chen|chen-secure|chen-secure-cost|pendulum|pendulum-partition}
SRC=$(cd "$(dirname "$0")/../.." && pwd)
BIN=${DERIVLAB_BIN_DIR:-$SRC/build/bin}
DOMAIN=${DERIVLAB_NETNS_DOMAIN:-150}
PY=/usr/bin/python3
CHECK="$SRC/tests/netns/netns_check.py"
LOOPBACK_URI="file://$SRC/deploy/cyclonedds/loopback.xml"
# DERIVLAB_NETNS_LAB_URI (by hand) runs the hosts with another network profile, to compare.
LAB_URI=${DERIVLAB_NETNS_LAB_URI:-"file://$SRC/deploy/cyclonedds/lab-network.xml"}
PREFIX="dlnet-${CASE//-/}-$$"  # one word per case: the pid is its third field
WORK=$(mktemp -d "/tmp/derivlab-netns-$CASE.XXXXXX")
NAMESPACES=()
declare -A PID_OF=()

say() { echo "netns[$CASE]: $*"; }
fail() { echo "netns[$CASE]: FAIL: $*" >&2; exit 1; }

stop_all() {
  local name pid
  for name in "${!PID_OF[@]}"; do
    pid=${PID_OF[$name]}
    kill -TERM "$pid" 2>/dev/null || true
  done
  for name in "${!PID_OF[@]}"; do
    pid=${PID_OF[$name]}
    for _ in $(seq 100); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
    kill -KILL "$pid" 2>/dev/null || true
    wait "$pid" 2>/dev/null || true
  done
  PID_OF=()
}

cleanup() {
  local rc=$? ns
  trap - EXIT INT TERM HUP
  stop_all
  for ns in "${NAMESPACES[@]}"; do ip netns del "$ns" 2>/dev/null || true; done
  if [ "$rc" -ne 0 ] || [ "${DERIVLAB_NETNS_KEEP:-0}" = 1 ]; then
    say "work folder kept: $WORK"
  else
    rm -rf "$WORK"
  fi
  exit "$rc"
}
trap cleanup EXIT
trap 'exit 130' INT
trap 'exit 143' TERM HUP

# ---- the network ------------------------------------------------------------------------------

require_netns() {
  [ "$(id -u)" = 0 ] || fail "this test needs root: it creates network namespaces (ip netns)"
  command -v ip >/dev/null || fail "'ip' (iproute2) is not installed: cannot create network namespaces"
  command -v iptables >/dev/null || fail "'iptables' is not installed: cannot drop packets between the hosts"
  local probe="$PREFIX-probe"
  ip netns add "$probe" 2>"$WORK/netns-probe.err" ||
    fail "'ip netns add' does not work here ($(cat "$WORK/netns-probe.err")): network namespaces are required"
  ip netns del "$probe"
}

# Namespaces of runs that were killed before their trap ran (their pid is gone).
remove_stale() {
  local ns pid
  for ns in $(ip netns list | awk '{print $1}' | grep -E '^dlnet-[a-z]+-[0-9]+-' || true); do
    pid=$(echo "$ns" | cut -d- -f3)
    if ! kill -0 "$pid" 2>/dev/null; then
      say "removing stale namespace $ns"
      ip netns del "$ns" 2>/dev/null || true
    fi
  done
}

# make_hosts N: namespaces <prefix>-br (the bridge br0) and <prefix>-h1..hN; host i has the veth
# h<i>v with 10.213.0.<i>/24 and a multicast route on it (SPDP discovery), the bridge side b<i>.
# Every link is created inside its namespace, so no name ever appears in the root namespace.
make_hosts() {
  local n=$1 i br="$PREFIX-br" h
  ip netns add "$br"; NAMESPACES+=("$br")
  ip -n "$br" link set lo up
  ip -n "$br" link add br0 type bridge
  ip -n "$br" link set br0 up
  for i in $(seq "$n"); do
    h="$PREFIX-h$i"
    ip netns add "$h"; NAMESPACES+=("$h")
    ip -n "$h" link set lo up
    ip -n "$h" link add "h${i}v" type veth peer name "b$i" netns "$br"
    ip -n "$br" link set "b$i" master br0
    ip -n "$br" link set "b$i" up
    ip -n "$h" addr add "10.213.0.$i/24" dev "h${i}v"
    ip -n "$h" link set "h${i}v" up
    ip -n "$h" route add 224.0.0.0/4 dev "h${i}v"
  done
}

# drop HOST CHAIN-RULE...: iptables in host HOST's namespace, on its veth, both ways.
drop_on() {
  local host=$1; shift
  local ns="$PREFIX-$host" dev="${host}v"
  ip netns exec "$ns" iptables -A INPUT -i "$dev" "$@" -j DROP
  ip netns exec "$ns" iptables -A OUTPUT -o "$dev" "$@" -j DROP
}
undrop() {
  local ns="$PREFIX-$1"
  ip netns exec "$ns" iptables -F INPUT
  ip netns exec "$ns" iptables -F OUTPUT
}
dropped_packets() {
  ip netns exec "$PREFIX-$1" iptables -L -v -n -x | awk '$3 == "DROP" {s += $1} END {print s + 0}'
}

# ---- the services -----------------------------------------------------------------------------

# start RUN NAME HOST EXECUTABLE ARGS...: HOST "lo" = loopback profile in this namespace, else
# the lab network profile in that host's namespace on its veth. With AS=IDENTITY (a variable
# set for the call) the process runs with DDS Security as that identity of the folder $SEC
# (`derivlab security init`): DERIVLAB_SECURITY_IDENTITY, and the security fragment after the
# network profile, as security::EnvironmentFor gives them.
start() {
  local run=$1 name=$2 host=$3 exe=$4; shift 4
  local log="$WORK/$run/$name.log" uri ident=()
  if [ "$host" = lo ]; then uri=$LOOPBACK_URI; else uri=$LAB_URI; fi
  if [ -n "${AS:-}" ]; then
    uri="$uri,file://$SEC/cyclonedds-secure.xml"
    ident=(DERIVLAB_SECURITY_IDENTITY="$SEC/$AS")
  fi
  if [ "$host" = lo ]; then
    env CYCLONEDDS_URI="$uri" "${ident[@]}" DERIVLAB_DOMAIN="$DOMAIN" \
      nice -n 19 "$BIN/$exe" "$@" >"$log" 2>&1 &
  else
    ip netns exec "$PREFIX-$host" env CYCLONEDDS_URI="$uri" "${ident[@]}" DERIVLAB_DDS_INTERFACE="${host}v" \
      DERIVLAB_DOMAIN="$DOMAIN" nice -n 19 "$BIN/$exe" "$@" >"$log" 2>&1 &
  fi
  PID_OF[$name]=$!
}

# finish NAME: SIGTERM, wait for it; its exit code must be 0.
finish() {
  local name=$1 pid=${PID_OF[$1]} rc=0
  kill -TERM "$pid" 2>/dev/null || true
  wait "$pid" || rc=$?
  unset "PID_OF[$name]"
  [ "$rc" = 0 ] || { tail -n 20 "$WORK/$CURRENT_RUN/$name.log" >&2; fail "$CURRENT_RUN: $name exited with code $rc"; }
}

# await_exit NAME TIMEOUT_S [CODES]: the process ends by itself within TIMEOUT_S, with an exit
# code in CODES (default "0").
await_exit() {
  local name=$1 pid=${PID_OF[$1]} rc=0 i codes=" ${3:-0} "
  for i in $(seq $(($2 * 10))); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
  kill -0 "$pid" 2>/dev/null && { tail -n 20 "$WORK/$CURRENT_RUN/$name.log" >&2; fail "$CURRENT_RUN: $name did not end within $2 s"; }
  wait "$pid" || rc=$?
  unset "PID_OF[$name]"
  [[ "$codes" == *" $rc "* ]] || { tail -n 20 "$WORK/$CURRENT_RUN/$name.log" >&2; fail "$CURRENT_RUN: $name exited with code $rc"; }
}

# await_log RUN NAME TEXT TIMEOUT_S: TEXT appears in the service's log (start-up only).
await_log() {
  local i
  for i in $(seq $(($4 * 10))); do grep -q -- "$3" "$WORK/$1/$2.log" && return 0; sleep 0.1; done
  tail -n 20 "$WORK/$1/$2.log" >&2
  fail "$1: $2 did not log \"$3\" within $4 s"
}

# The configs a lab file lists, by process name: the test starts exactly these.
config_of() {
  local lab=$1 name=$2 rel
  rel=$(grep -E "name: \"$name\"" -A3 "$lab" | grep -oE 'config: "[^"]+"' | head -1 | cut -d'"' -f2)
  [ -n "$rel" ] || fail "$lab lists no process \"$name\""
  echo "$(dirname "$lab")/$rel"
}

CURRENT_RUN=""

# peak_rss NAME: the process's peak resident memory (VmHWM), for the log.
peak_rss() { awk '/^VmHWM:/ {print $2 " " $3}' "/proc/${PID_OF[$1]}/status" 2>/dev/null || echo "?"; }

# ---- the Chen A/B lab -------------------------------------------------------------------------

CHEN_LAB="$SRC/deploy/lab/chen-ab.textproto"

# The identity a service runs as when SECURE=1: its role's (the name security init gives it).
secure_role() { if [ "${SECURE:-0}" = 1 ]; then echo "$1"; fi; }

# chen_run RUN PLANT_HOST EST_HOST MONITOR_HOST SECONDS [HOOK]: the lab for SECONDS of wall time
# after the plant started; HOOK (a function) runs in the meantime, from the plant's start.
# EST_HOST "h2/h3" puts est-m1 on h2 and est-m2 on h3. With SECURE=1 every service runs as its
# role's identity of $SEC (plant, estimator, monitor).
chen_run() {
  local run=$1 hp=$2 he1=${3%/*} he2=${3#*/} hm=$4 secs=$5 hook=${6:-} t0
  CURRENT_RUN=$run
  mkdir -p "$WORK/$run/monitor"
  AS=$(secure_role monitor) start "$run" monitor "$hm" derivlab-monitor --config "$(config_of "$CHEN_LAB" monitor)" --out "$WORK/$run/monitor"
  AS=$(secure_role estimator) start "$run" est-m1 "$he1" derivlab-estimator --config "$(config_of "$CHEN_LAB" est-m1)"
  AS=$(secure_role estimator) start "$run" est-m2 "$he2" derivlab-estimator --config "$(config_of "$CHEN_LAB" est-m2)"
  await_log "$run" monitor "monitoring" 30
  await_log "$run" est-m1 "waiting for measurements" 30
  await_log "$run" est-m2 "waiting for measurements" 30
  sleep 1  # the lab file's start_delay_s: the readers match before the first sample
  AS=$(secure_role plant) start "$run" plant "$hp" derivlab-plant --config "$(config_of "$CHEN_LAB" plant)"
  t0=$SECONDS
  await_log "$run" est-m1 "first measurement" 30
  await_log "$run" est-m2 "first measurement" 30
  if [ -n "$hook" ]; then "$hook"; fi
  sleep $((secs - (SECONDS - t0) > 0 ? secs - (SECONDS - t0) : 0))
  finish plant
  sleep 0.5  # what is still on its way
  say "$run: peak resident memory: est-m1 $(peak_rss est-m1), est-m2 $(peak_rss est-m2), monitor $(peak_rss monitor)"
  finish est-m1
  finish est-m2
  finish monitor
  [ -s "$WORK/$run/monitor/report.json" ] || fail "$run: the monitor wrote no report.json"
  say "$run: done ($(ls "$WORK/$run" | tr '\n' ' '))"
}

# The link trouble starts once the lab runs: every estimator's first estimate reached the
# monitor (before that, discovery itself would be under test, and a volatile sample written
# before its reader matched is not lost but never owed).
await_estimates() {
  await_log "$CURRENT_RUN" monitor "new variant m1" 30
  await_log "$CURRENT_RUN" monitor "new variant m2" 30
}

LOSS=""
loss_h2() {
  await_estimates
  say "$CURRENT_RUN: dropping $LOSS of h2's packets (in and out) from now on"
  drop_on h2 -m statistic --mode random --probability "$LOSS"
}

partition_h2() {
  await_estimates
  sleep 2
  say "$CURRENT_RUN: partition: every packet of h2 dropped for 2 s"
  drop_on h2
  sleep 2
  say "$CURRENT_RUN: partition over ($(dropped_packets h2) packets dropped)"
  undrop h2
}

chen_case() {
  chen_run loopback lo lo lo 6
  make_hosts 3
  chen_run hosts h1 h2 h3 6
  "$PY" "$CHECK" chen "$WORK/loopback" "$WORK/hosts" || fail "hosts vs loopback"
  # DERIVLAB_NETNS_CHEN_LOSS (by hand) runs other loss rates; DERIVLAB_NETNS_CHEN_PARTITION=0
  # leaves the partition out.
  for LOSS in ${DERIVLAB_NETNS_CHEN_LOSS:-0.05 0.20}; do
    chen_run "loss-$LOSS" h1 h2 h3 6 loss_h2
    say "loss-$LOSS: $(dropped_packets h2) packets of h2 dropped"
    undrop h2
    "$PY" "$CHECK" chen-loss "$WORK/loopback" "$WORK/loss-$LOSS" || fail "loss $LOSS vs loopback"
  done
  [ "${DERIVLAB_NETNS_CHEN_PARTITION:-1}" = 1 ] || return 0
  chen_run partition h1 h2 h3 10 partition_h2
  "$PY" "$CHECK" chen-partition "$WORK/partition" || fail "partition"
}

# ---- the Chen A/B lab with DDS Security -------------------------------------------------------

# The secured lab with every service on a host of its own: plant h1, est-m1 h2, est-m2 h3,
# monitor h4, an operator on h5 (`lab set-variant --identity operator`), and a stranger on h6
# without credentials: a derivlab-recorder for the whole run and a `lab set-variant`.
STRANGER_CHANGE=(--id m1 --order 3)
OPERATOR_CHANGE=(--id m2 --order 3)

secure_hook() {
  await_estimates
  say "$CURRENT_RUN: set-variant ${STRANGER_CHANGE[*]} from h6 without credentials, ${OPERATOR_CHANGE[*]} from h5 as operator"
  start "$CURRENT_RUN" set-stranger h6 derivlab lab set-variant "${STRANGER_CHANGE[@]}" --timeout 5
  AS=operator start "$CURRENT_RUN" set-operator h5 derivlab lab set-variant "${OPERATOR_CHANGE[@]}" --timeout 30 \
    --security "$SEC" --identity operator
  # Refused: nobody with credentials hears the stranger, so no estimator confirms (exit 1).
  await_exit set-stranger 60 1
  await_exit set-operator 60 0
  say "$CURRENT_RUN: stranger: $(tail -n 1 "$WORK/$CURRENT_RUN/set-stranger.log")"
  say "$CURRENT_RUN: operator: $(tail -n 1 "$WORK/$CURRENT_RUN/set-operator.log")"
}

chen_secure_case() {
  local run=secure
  SEC="$WORK/sec"
  "$BIN/derivlab" security init "$SEC" >"$WORK/security-init.log" 2>&1 ||
    { cat "$WORK/security-init.log" >&2; fail "derivlab security init $SEC failed"; }
  make_hosts 6
  mkdir -p "$WORK/$run"
  printf 'name: "stranger"\n' >"$WORK/stranger.textproto"
  CURRENT_RUN=$run
  start "$run" stranger h6 derivlab-recorder --config "$WORK/stranger.textproto" --out "$WORK/$run/stranger.mcap"
  await_log "$run" stranger "recording" 30
  SECURE=1 chen_run "$run" h1 h2/h3 h4 15 secure_hook
  finish stranger
  "$BIN/derivlab" inspect "$WORK/$run/stranger.mcap" --json >"$WORK/$run/stranger.json" ||
    fail "$run: derivlab inspect $WORK/$run/stranger.mcap failed"
  "$PY" "$CHECK" chen-secure "$WORK/$run" "$(config_of "$CHEN_LAB" est-m1)" "$(config_of "$CHEN_LAB" est-m2)" \
    "${STRANGER_CHANGE[*]}" "${OPERATOR_CHANGE[*]}" || fail "secured lab"
}

# What DDS Security costs across the hosts (by hand: `netns_lab_test.sh chen-secure-cost`,
# PAIRS=3 DURATION=20): the Chen lab with plant h1, est-m1 h2, est-m2 h3, monitor h4, plain and
# secured, interleaved. Per run the monitor's hop latency (measurement published -> estimate
# received) p50 and p99, the mean over the variants, and the CPU time (user + sys) of the lab's
# processes (this shell's waited-for children), as bench/lab/security_cost.sh on loopback.
children_cpu_ticks() { awk '{print $16 + $17}' "/proc/$$/stat"; }

chen_secure_cost_case() {
  local pairs=${PAIRS:-3} secs=${DURATION:-20} i mode c0 c1 tck
  tck=$(getconf CLK_TCK)
  SEC="$WORK/sec"
  "$BIN/derivlab" security init "$SEC" >"$WORK/security-init.log" 2>&1 ||
    { cat "$WORK/security-init.log" >&2; fail "derivlab security init $SEC failed"; }
  make_hosts 4
  : >"$WORK/cost.txt"
  for i in $(seq "$pairs"); do
    for mode in plain secure; do
      c0=$(children_cpu_ticks)
      SECURE=$([ "$mode" = secure ] && echo 1 || echo 0) chen_run "$mode-$i" h1 h2/h3 h4 "$secs"
      c1=$(children_cpu_ticks)
      "$PY" - "$WORK/$mode-$i/monitor/report.json" "$mode" "$(((c1 - c0) * 100 / tck))" >>"$WORK/cost.txt" <<'PY'
import json, sys
v = json.load(open(sys.argv[1]))["variants"]
p50 = sum(x["latency_p50_s"] for x in v) / len(v) * 1e6
p99 = sum(x["latency_p99_s"] for x in v) / len(v) * 1e6
first = max(x["segments"][0]["first_seq"] for x in v)
print(f"{sys.argv[2]} {p50:.0f} {p99:.0f} {int(sys.argv[3]) / 100:.2f} {first}")
PY
      say "$mode-$i: $(tail -n 1 "$WORK/cost.txt") (p50 us, p99 us, CPU s, first estimate's seq)"
    done
  done
  "$PY" - "$WORK/cost.txt" <<'PY'
import statistics, sys
rows = [l.split() for l in open(sys.argv[1])]
def med(mode, i): return statistics.median(float(r[i]) for r in rows if r[0] == mode)
for name, i in (("hop p50 [us]", 1), ("hop p99 [us]", 2), ("lab CPU [s]", 3), ("first estimate's seq", 4)):
    a, b = med("plain", i), med("secure", i)
    print(f"median {name}: plain {a:g}, secure {b:g}" + (f", secure/plain {b / a:.2f}" if a else ""))
PY
}

# ---- the lockstep pendulum lab ----------------------------------------------------------------

PEND_LAB="$SRC/deploy/lab/pendulum-lockstep.textproto"

# pendulum_run RUN PLANT_HOST EST_HOST CONTROL_HOST MONITOR_HOST [HOOK]: one experiment, from
# the plant's first step to the controller's MODE_STOP; `derivlab lab events` records the
# experiment's events on the monitor's host.
pendulum_run() {
  local run=$1 hp=$2 he=$3 hc=$4 hm=$5 hook=${6:-} t0 name
  CURRENT_RUN=$run
  mkdir -p "$WORK/$run/monitor"
  start "$run" events "$hm" derivlab lab events --until-ended plant,diagnosis,controller --timeout 600 --json
  start "$run" monitor "$hm" derivlab-monitor --config "$(config_of "$PEND_LAB" monitor)" --out "$WORK/$run/monitor"
  for name in est est-backup; do
    start "$run" "$name" "$he" derivlab-estimator --config "$(config_of "$PEND_LAB" "$name")"
  done
  start "$run" diagnosis "$hc" derivlab-diagnosis --config "$(config_of "$PEND_LAB" diagnosis)"
  start "$run" controller "$hc" derivlab-controller --config "${CONTROLLER_CONFIG:-$(config_of "$PEND_LAB" controller)}"
  await_log "$run" monitor "monitoring" 30
  sleep 2  # the lab file's start_delay_s; the plant also waits for every reader itself
  start "$run" plant "$hp" derivlab-plant --config "$(config_of "$PEND_LAB" plant)"
  t0=$SECONDS
  if [ -n "$hook" ]; then "$hook"; fi
  if [ -n "$LIFT_AT" ]; then
    # The loss covers the side-step, the diagnosis and the swing-up (the stabilisation adds
    # only length: every lost packet costs the lockstep loop a retransmission).
    await_log "$run" controller "$LIFT_AT" 600
    say "$run: loss lifted at \"$LIFT_AT\" ($(dropped_packets "$LOSS_HOST") packets of $LOSS_HOST dropped)"
    undrop "$LOSS_HOST"
  fi
  # A lockstep plant ends with 0 or 4 (its controller ended the experiment).
  await_exit plant 600 "${PLANT_CODES:-0 4}"
  await_exit controller 60 "${CONTROLLER_CODES:-0}"
  await_exit diagnosis 60
  # `lab events --until-ended` exits 1 when one of them did not end with 0.
  await_exit events 30 "${EVENTS_CODES:-0}"
  finish est
  finish est-backup
  finish monitor
  [ -s "$WORK/$run/monitor/report.json" ] || fail "$run: the monitor wrote no report.json"
  say "$run: done, the experiment took $((SECONDS - t0)) s"
}

LOSS_HOST=""
LIFT_AT=""
loss_on() {
  await_log "$CURRENT_RUN" monitor "new variant vel-x" 60
  # Cyclone starts a volatile reader at the first heartbeat it gets from a writer: what the
  # writer sent before is not owed to it. The controller's estimate reader matches only once its
  # trajectories are computed, about when the plant starts (seconds on a loaded machine), so a
  # loss from the first estimate on can take the writer's first heartbeats and step 0's
  # estimates with them, and the lockstep loop waits for step 0 until the controller's backup
  # switch (seen in one of two runs at 5 %). The loss starts once the first steps went through.
  sleep 0.5
  say "$CURRENT_RUN: dropping $LOSS of $LOSS_HOST's packets (in and out) from now on"
  drop_on "$LOSS_HOST" -m statistic --mode random --probability "$LOSS"
}

# The comparisons are about the lockstep loop, which a lost packet only slows down. The
# controller's estimate deadline and timeout (0.5 s and 1 s of wall time: its failover policy)
# are no part of them, and a loaded machine's stall trips them with no packet lost (seen: a
# 0.5 s stall at load 15 across the hosts at 0 % loss). The comparison runs therefore use a copy of
# the controller's config with both at 10 s; the partition run keeps the lab's, to test the policy.
compare_controller_config() {
  local src out="$WORK/controller-compare.textproto"
  src=$(config_of "$PEND_LAB" controller)
  grep -qE '^estimate_deadline_s:' "$src" && grep -qE '^estimate_timeout_s:' "$src" ||
    fail "$src: no estimate_deadline_s or estimate_timeout_s line to raise for the comparisons"
  sed -E 's/^estimate_deadline_s:.*/estimate_deadline_s: 10.0/; s/^estimate_timeout_s:.*/estimate_timeout_s: 10.0/' \
    "$src" >"$out"
  echo "$out"
}

pendulum_case() {
  CONTROLLER_CONFIG=$(compare_controller_config) || fail "no comparison config for the controller"
  pendulum_run loopback lo lo lo lo
  make_hosts 4
  pendulum_run hosts h1 h2 h3 h4
  "$PY" "$CHECK" pendulum "$WORK/loopback" "$WORK/hosts" || fail "hosts vs loopback"
  # Loss on the estimators' host: the measurements in and the estimates out, in the control
  # loop. DERIVLAB_NETNS_PENDULUM_LOSS="HOST:P ..." runs other cases (each as long as the loss
  # makes it: at 20 % on h2 several minutes); DERIVLAB_NETNS_LIFT_AT="" keeps the loss to the end.
  local spec
  LIFT_AT=${DERIVLAB_NETNS_LIFT_AT-"stabilise (LQR)"}
  for spec in ${DERIVLAB_NETNS_PENDULUM_LOSS:-h2:0.05 h2:0.20}; do
    LOSS_HOST=${spec%%:*} LOSS=${spec#*:}
    pendulum_run "loss-$LOSS_HOST-$LOSS" h1 h2 h3 h4 loss_on
    [ -n "$LIFT_AT" ] || say "loss-$LOSS_HOST-$LOSS: $(dropped_packets "$LOSS_HOST") packets of $LOSS_HOST dropped"
    undrop "$LOSS_HOST"
    "$PY" "$CHECK" pendulum-loss "$WORK/loopback" "$WORK/loss-$LOSS_HOST-$LOSS" || fail "loss $LOSS on $LOSS_HOST vs loopback"
  done
  # The estimators' host cut off for 2 s while the pole is balanced (DERIVLAB_NETNS_PENDULUM_PARTITION=0
  # leaves it out): the controller fails over or stops safely, nothing crashes.
  LIFT_AT="" CONTROLLER_CONFIG=""
  [ "${DERIVLAB_NETNS_PENDULUM_PARTITION:-1}" = 1 ] || return 0
  pendulum_partition_run
  "$PY" "$CHECK" pendulum-partition "$WORK/partition" || fail "partition"
}

# What the controller does when its estimators' host is cut off for 2 s in the middle of the
# stabilisation (by hand: `netns_lab_test.sh pendulum-partition`; it prints the events).
partition_h2_stabilising() {
  await_log "$CURRENT_RUN" controller "stabilise (LQR)" 600
  sleep 1
  say "$CURRENT_RUN: partition: every packet of h2 dropped for 2 s"
  drop_on h2
  sleep 2
  say "$CURRENT_RUN: partition over ($(dropped_packets h2) packets dropped)"
  undrop h2
}

# The controller may end with 1 (a safe stop), and `lab events --until-ended` then too.
pendulum_partition_run() {
  PLANT_CODES="0 4" CONTROLLER_CODES="0 1" EVENTS_CODES="0 1" \
    pendulum_run partition h1 h2 h3 h4 partition_h2_stabilising
}

pendulum_partition_case() {
  make_hosts 4
  pendulum_partition_run
  grep -h '^{' "$WORK/partition/events.log" || true
  # Seen: the backup switch 0.5 s into the partition (the primary's deadline), the safe stop
  # 1 s in (the backup is on the same host), the plant carried on to the controller's MODE_STOP.
  grep -q '"kind":"backup_switch"' "$WORK/partition/events.log" || fail "partition: no backup switch"
  grep -q '"kind":"safe_stop"' "$WORK/partition/events.log" || fail "partition: no safe stop"
}

require_netns
remove_stale
case "$CASE" in
  chen) chen_case ;;
  chen-secure) chen_secure_case ;;
  chen-secure-cost) chen_secure_cost_case ;;
  pendulum) pendulum_case ;;
  pendulum-partition) pendulum_partition_case ;;
  *) fail "unknown case \"$CASE\" (chen, chen-secure, chen-secure-cost, pendulum, pendulum-partition)" ;;
esac
say "PASS"
