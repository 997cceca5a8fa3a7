#!/usr/bin/env bash
# tests/deploy/compose_test.sh: the docker-compose lab, run for real on this machine.
#
# On a Debian 12 machine of the project's kind (root, no systemd, no image registry, Debian's
# archive reachable through apt, loopback traffic only) it:
#   1. installs docker.io, docker-compose and debootstrap when missing;
#   2. validates both compose files (`docker-compose config -q`, plus the checks the schema check
#      does not make: host network, loopback profile, restart policy, healthcheck, no bridge);
#   3. starts a Docker engine by hand (no bridge, no iptables, its own data root, socket and pid
#      file), as /work/shared/CONTAINERS.md shows;
#   4. makes the debian:bookworm base image with debootstrap when the engine has none (the
#      rootfs tarball is cached in $DERIVLAB_CACHE_DIR, default /var/cache/derivlab);
#   5. builds the lab image with docker-compose and checks it (size, non-root, no compiler);
#   6. brings the host-network lab up (domain 100) and checks from outside the containers that
#      the monitor receives estimates from both estimator variants;
#   7. crashes one estimator (SIGKILL of the container's main process from the host, as a crash
#      would) and checks that the restart policy brings it back and that the monitor receives
#      its estimates again;
#   8. tears the lab down and checks the monitor's final report on the volume;
#   9. brings the pendulum lab (compose profile "pendulum": REALTIME plant with a 20 % actuator
#      loss, two estimators, diagnosis, controller, monitor) up on its own domain (domain + 1),
#      waits for its one experiment to end and checks that controller and plant exited 0, that
#      the diagnosis found the actuator loss and sized it near f_a = 0.8, that the controller
#      finished its stabilisation, then stops the lab and checks the monitor's report of the
#      pendulum variants;
#  10. stops the engine by its pid file.
# It cleans up on every exit path. A step that cannot run fails the test with a plain message:
# a deployment that did not run is never reported as passed. It prints each phase's time and
# the image sizes.
#
# Environment: DERIVLAB_CACHE_DIR (rootfs cache), DERIVLAB_COMPOSE_DOMAIN (default 100; the
# pendulum lab runs on the next domain),
# DERIVLAB_KEEP_WORK=1 (keep the work folder with logs and reports),
# DERIVLAB_COMPOSE_STOP_AFTER=image (steps 1 to 5 only: install, validate, build and check the
# image, then stop the engine; ctest runs this part beside other tests, then the labs alone),
# DERIVLAB_COMPOSE_JOBS (compile jobs of the image build; default: the builder's core count.
# It is a build argument, so runs that share the layer cache must give the same value),
# DERIVLAB_COMPOSE_SOURCE: what to build and run: "worktree" (default: the checkout this script
# is in), "head" (the committed tree, `git archive HEAD`, for a checkout where others have
# uncommitted work in progress) or a folder holding a derivlab source tree.
set -euo pipefail

repo=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
# Hard rule: every DDS process started here uses the loopback profile.
export CYCLONEDDS_URI=${CYCLONEDDS_URI:-file://$repo/deploy/cyclonedds/loopback.xml}

cache_dir=${DERIVLAB_CACHE_DIR:-/var/cache/derivlab}
rootfs_tar=$cache_dir/debian-bookworm-minbase.tar
domain=${DERIVLAB_COMPOSE_DOMAIN:-100}
engine_root=/var/lib/derivlab-docker
engine_exec_root=/run/derivlab-docker
engine_sock=/run/derivlab-docker.sock
engine_pidfile=/run/derivlab-docker.pid
project=derivlab-compose-test
tag=compose-test
image=derivlab:$tag
image_uid=10001
# The lab of deploy/lab/chen-ab.textproto: the estimator variants the monitor compares, the
# estimator container the test crashes and the variant that container publishes.
variants=(m1 m2)
crash_service=est-m2
crash_variant=m2
# The lab of deploy/lab/pendulum.textproto (profile "pendulum", project $project-pendulum): its
# own DDS domain, its services, the one-shot ones whose clean end (exit 0) the test waits for,
# the variants its monitor compares and the actuator gain of its plant's fault.
pendulum_domain=$((domain + 1))
pendulum_project=$project-pendulum
pendulum_services=(pendulum-monitor pendulum-est pendulum-est-backup pendulum-diagnosis
                   pendulum-controller pendulum-plant)
pendulum_oneshots=(pendulum-diagnosis pendulum-controller pendulum-plant)
pendulum_variants=(diag-x diag-phi vel-x vel-phi fig4-phi vel-x-slow vel-phi-slow)
pendulum_fault_gain=0.8
# The host's `derivlab lab events` (the build's, ctest passes DERIVLAB_BIN_DIR) follows the
# pendulum lab's LabEvents on its domain: the results are read there, not from the logs.
derivlab_cli=${DERIVLAB_BIN_DIR:-$repo/build/bin}/derivlab
events_pid=

work=$(mktemp -d /tmp/derivlab-compose-test.XXXXXX)
case ${DERIVLAB_COMPOSE_SOURCE:-worktree} in
  worktree) src=$repo ;;
  head)
    src=$work/src
    mkdir -p "$src"
    # umask 022: the same file modes as a checkout, so docker's build cache matches.
    git -C "$repo" -c tar.umask=0022 archive --format=tar HEAD | tar -C "$src" -x ||
      { echo "[compose-test] FAILED: cannot export HEAD of $repo" >&2; exit 1; }
    ;;
  *) src=$(cd "$DERIVLAB_COMPOSE_SOURCE" && pwd) ||
       { echo "[compose-test] FAILED: no source tree $DERIVLAB_COMPOSE_SOURCE" >&2; exit 1; } ;;
esac
compose_files=(-f "$src/docker/docker-compose.yaml" -f "$src/docker/docker-compose.host.yaml")
reports=$work/reports
pendulum_reports=$work/pendulum-reports

log() { printf '[compose-test] %s\n' "$*"; }
fail() {
  printf '[compose-test] FAILED: %s\n' "$*" >&2
  exit 1
}
now() { date +%s.%N; }
elapsed() { awk -v a="$1" -v b="$(now)" 'BEGIN { printf "%.1f", b - a }'; }

# ---- phase timing ----------------------------------------------------------------------------
phase_names=()
phase_secs=()
phase_name=""
phase_t0=""
phase() {
  end_phase
  phase_name=$1
  phase_t0=$(now)
  log "== $phase_name"
}
end_phase() {
  if [[ -n $phase_name ]]; then
    phase_names+=("$phase_name")
    phase_secs+=("$(elapsed "$phase_t0")")
    log "   $phase_name: $(elapsed "$phase_t0") s"
  fi
  phase_name=""
}
print_timings() {
  end_phase
  log "phase timings (s):"
  local i
  for i in "${!phase_names[@]}"; do
    printf '[compose-test]   %-28s %8s\n' "${phase_names[$i]}" "${phase_secs[$i]}"
  done
  printf '[compose-test]   %-28s %8s\n' total "$(elapsed "$t_start")"
}

# ---- cleanup, on every exit path -------------------------------------------------------------
engine_started=0
lab_up=0
pendulum_up=0
# teardown LABEL COMPOSE_ARRAY RC: a lab's last log lines when the test failed (RC != 0), then
# `down` (COMPOSE_ARRAY: the name of the array holding its docker-compose command).
teardown() {
  local -n cmd=$2
  if (($3 != 0)); then
    log "$1 logs (last 40 lines per service):"
    "${cmd[@]}" logs --no-color --tail 40 2>&1 | sed 's/^/    /'
  fi
  log "tearing the $1 down"
  "${cmd[@]}" down --remove-orphans >/dev/null 2>&1
}
cleanup() {
  local rc=$?
  set +e
  [[ -n $events_pid ]] && kill "$events_pid" 2>/dev/null
  ((lab_up)) && teardown lab compose "$rc"
  ((pendulum_up)) && teardown "pendulum lab" compose_pendulum "$rc"
  if ((engine_started)); then
    stop_engine
  fi
  if ((rc != 0)) || [[ ${DERIVLAB_KEEP_WORK:-0} == 1 ]]; then
    log "work folder kept for inspection: $work"
  else
    rm -rf "$work"
  fi
  if ((rc == 0)); then
    log "PASSED"
  else
    log "FAILED (exit $rc)"
  fi
  exit "$rc"
}
trap cleanup EXIT
trap 'exit 130' INT TERM

# The engine is stopped by its pid file, never by name; the pid must be our dockerd.
stop_engine() {
  local pid
  pid=$(cat "$engine_pidfile" 2>/dev/null) || return 0
  if [[ -z $pid || $(cat "/proc/$pid/comm" 2>/dev/null) != dockerd ]]; then
    return 0
  fi
  log "stopping the engine (pid $pid)"
  kill -TERM "$pid"
  local i
  for ((i = 0; i < 60; i++)); do
    [[ -d /proc/$pid ]] || break
    sleep 0.5
  done
  if [[ -d /proc/$pid ]]; then
    log "engine did not stop in 30 s: SIGKILL pid $pid"
    kill -KILL "$pid"
  fi
  engine_started=0
}

# report_has_variants LABEL REPORT VARIANT...: succeeds when every VARIANT has estimates in the
# monitor's REPORT (its report.json); prints one line per variant.
report_has_variants() {
  python3 - "$@" <<'EOF'
import json, sys
label, path, ids = sys.argv[1], sys.argv[2], sys.argv[3:]
by_id = {v.get("id"): v for v in json.load(open(path)).get("variants", [])}
ok = True
for vid in ids:
    v = by_id.get(vid)
    if not v or not v.get("received"):
        print(f"  variant {vid}: no estimates in the {label}", file=sys.stderr)
        ok = False
        continue
    print(f"[compose-test] {label}: variant {vid} (M = {v.get('order')}): received {v['received']},"
          f" rmse {v.get('rmse')}, delay measured {v.get('delay_measured_s')} s"
          f" / predicted {v.get('delay_predicted_s')} s")
sys.exit(0 if ok else 1)
EOF
}

# Waits until "$@" succeeds, polling every 1 s for at most $timeout_s seconds.
wait_for() {
  local timeout_s=$1 what=$2
  shift 2
  local t0
  t0=$(date +%s)
  until "$@"; do
    if (($(date +%s) - t0 >= timeout_s)); then
      fail "timed out after ${timeout_s} s waiting for $what"
    fi
    sleep 1
  done
}

t_start=$(now)
case ${DERIVLAB_COMPOSE_SOURCE:-worktree} in
  worktree) log "source: the working tree $repo" ;;
  head) log "source: HEAD $(git -C "$repo" rev-parse --short HEAD) of $repo, exported to $src" ;;
  *) log "source: $src" ;;
esac

# ---- 1. packages -----------------------------------------------------------------------------
case ${DERIVLAB_COMPOSE_STOP_AFTER:-} in
  "" | image) ;;
  *) fail "DERIVLAB_COMPOSE_STOP_AFTER=$DERIVLAB_COMPOSE_STOP_AFTER: the only stop point is \"image\"" ;;
esac
[[ ${DERIVLAB_COMPOSE_JOBS:-1} =~ ^[1-9][0-9]*$ ]] ||
  fail "DERIVLAB_COMPOSE_JOBS=$DERIVLAB_COMPOSE_JOBS is not a number of compile jobs"
phase "packages"
[[ $(id -u) -eq 0 ]] || fail "must run as root (it starts a Docker engine)"
needed=(docker.io docker-compose debootstrap)
missing=()
for p in "${needed[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed' || missing+=("$p")
done
if ((${#missing[@]})); then
  log "installing ${missing[*]}"
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq || fail "apt-get update failed: Debian's archive is not reachable"
  apt-get install -y -qq --no-install-recommends "${missing[@]}" >"$work/apt.log" 2>&1 ||
    fail "apt-get install ${missing[*]} failed: $(tail -n 3 "$work/apt.log")"
fi
# Debian's docker.io client (the engine's own version); another `docker` earlier in PATH may be
# a newer client that insists on BuildKit.
docker_cli=/usr/bin/docker
[[ -x $docker_cli ]] || fail "$docker_cli (package docker.io) is missing"
command -v dockerd >/dev/null || fail "dockerd (package docker.io) is missing"
command -v docker-compose >/dev/null || fail "docker-compose is missing"
export DOCKER_HOST=unix://$engine_sock
export DOCKER_BUILDKIT=0 COMPOSE_DOCKER_CLI_BUILD=0
export DERIVLAB_TAG=$tag DERIVLAB_DOMAIN=$domain DERIVLAB_REPORTS_DIR=$reports
export DERIVLAB_PENDULUM_DOMAIN=$pendulum_domain DERIVLAB_PENDULUM_REPORTS_DIR=$pendulum_reports
docker() { "$docker_cli" "$@"; }
compose=(docker-compose -p "$project" "${compose_files[@]}")
compose_pendulum=(docker-compose -p "$pendulum_project" "${compose_files[@]}" --profile pendulum)

# ---- 2. validate the compose files -----------------------------------------------------------
phase "validate compose files"
for files in "-f $src/docker/docker-compose.yaml" "${compose_files[*]}"; do
  for profile in "" "--profile pendulum"; do
    # shellcheck disable=SC2086
    DOCKER_HOST=unix:///nonexistent docker-compose $files $profile config -q ||
      fail "docker-compose config -q rejects $files $profile"
  done
done
DOCKER_HOST=unix:///nonexistent "${compose[@]}" config >"$work/host-config.yaml" ||
  fail "docker-compose config failed for the host-network lab"
DOCKER_HOST=unix:///nonexistent docker-compose -f "$src/docker/docker-compose.yaml" config \
  >"$work/lab-config.yaml" || fail "docker-compose config failed for the lab network"
# The schema check accepts nonsense such as `restart: sometimes`: check what the labs rely on.
# `config` lists every service, whatever its profile. It also writes the Chen lab's services
# (those in no profile: what a plain `up` starts) to chen-services.
python3 - "$work/host-config.yaml" "$work/lab-config.yaml" "$src/deploy" "$domain" "$pendulum_domain" \
  "$work/chen-services" "${pendulum_oneshots[*]}" "${pendulum_services[*]}" <<'EOF' ||
import re, sys, yaml
host = yaml.safe_load(open(sys.argv[1]))
lab = yaml.safe_load(open(sys.argv[2]))
deploy, domain, pendulum_domain, chen_out = sys.argv[3], sys.argv[4], sys.argv[5], sys.argv[6]
oneshots, pendulum = set(sys.argv[7].split()), set(sys.argv[8].split())
errors = []
need = {"plant", "est-m1", "est-m2", "monitor"} | pendulum
for name, cfg in (("host-network", host), ("lab-network", lab)):
    services = cfg.get("services", {})
    missing = need - set(services)
    if missing:
        errors.append(f"{name}: services {sorted(missing)} missing")
    for s, c in services.items():
        env = c.get("environment", {})
        if c.get("profiles") == ["metrics"]:
            continue  # Prometheus: no DDS, no derivlab config
        if s in pendulum:
            if c.get("profiles") != ["pendulum"]:
                errors.append(f"{name}: {s}: profiles {c.get('profiles')!r}, not [pendulum]")
            if str(env.get("DERIVLAB_DOMAIN")) != pendulum_domain:
                errors.append(f"{name}: {s}: DDS domain {env.get('DERIVLAB_DOMAIN')!r}, not the pendulum lab's {pendulum_domain}")
        elif c.get("profiles"):
            errors.append(f"{name}: {s}: in profiles {c['profiles']}: a plain `up` would not start it")
        elif str(env.get("DERIVLAB_DOMAIN")) != domain:
            errors.append(f"{name}: {s}: DDS domain {env.get('DERIVLAB_DOMAIN')!r}, not the Chen lab's {domain}")
        if s in oneshots:
            # One experiment, ended by the service itself: a restart would start another.
            if c.get("restart") != "no":
                errors.append(f"{name}: {s}: restart policy {c.get('restart')!r}: a one-shot service must not restart")
        elif c.get("restart") not in ("unless-stopped", "on-failure", "always"):
            errors.append(f"{name}: {s}: restart policy {c.get('restart')!r} does not restart a crash")
        # The DDS service name (DERIVLAB_SERVICE_NAME overrides the config's) must be the name
        # the other configs use for it (source, controller, variant owners) and the healthcheck's.
        cmd = c.get("command", [])
        if "--config" in cmd:
            path = cmd[cmd.index("--config") + 1].replace("/etc/derivlab", deploy, 1)
            m = re.search(r'^name: "([^"]*)"', open(path).read(), re.M)
            if not m or m.group(1) != env.get("DERIVLAB_SERVICE_NAME"):
                errors.append(f"{name}: {s}: DERIVLAB_SERVICE_NAME {env.get('DERIVLAB_SERVICE_NAME')!r}"
                              f" is not the name {m.group(1) if m else None!r} in {path}")
        else:
            errors.append(f"{name}: {s}: no --config in its command")
        if not c.get("healthcheck", {}).get("test"):
            errors.append(f"{name}: {s}: no healthcheck")
        if not any(str(v).endswith(":/etc/derivlab:ro") for v in c.get("volumes", [])):
            errors.append(f"{name}: {s}: deploy/ is not mounted read-only at /etc/derivlab")
for s, c in host["services"].items():
    uri = c.get("environment", {}).get("CYCLONEDDS_URI", "")
    if c.get("network_mode") != "host":
        errors.append(f"host-network: {s}: network_mode {c.get('network_mode')!r}, not host")
    if "networks" in c:
        errors.append(f"host-network: {s}: joins networks {c['networks']}")
    if c.get("build", {}).get("network") != "host":
        errors.append(f"host-network: {s}: build network {c.get('build', {}).get('network')!r}, not host")
    if not uri.endswith("/cyclonedds/loopback.xml") and c.get("profiles") != ["metrics"]:
        errors.append(f"host-network: {s}: CYCLONEDDS_URI {uri!r} is not the loopback profile")
for s, c in lab["services"].items():
    uri = c.get("environment", {}).get("CYCLONEDDS_URI", "")
    if c.get("profiles") == ["metrics"]:
        continue
    if c.get("network_mode") == "host" or not uri.endswith("/cyclonedds/lab-network.xml"):
        errors.append(f"lab-network: {s}: not on the lab network profile ({uri!r})")
for m in ("monitor", "pendulum-monitor"):
    if m in host["services"] and not any(
            str(v).split(":")[1:2] == ["/var/lib/derivlab/reports"] for v in host["services"][m].get("volumes", [])):
        errors.append(f"host-network: {m}: reports folder not on a mounted volume")
with open(chen_out, "w") as f:
    f.writelines(s + "\n" for s, c in host["services"].items() if not c.get("profiles"))
for e in errors:
    print("  " + e, file=sys.stderr)
sys.exit(1 if errors else 0)
EOF
  fail "compose files do not hold what the labs rely on"
log "both compose files valid, with and without profile pendulum; every host-network service:" \
  "network_mode host, loopback profile; pendulum lab on domain $pendulum_domain"

# ---- 3. the engine ---------------------------------------------------------------------------
phase "start engine"
if [[ -s $engine_pidfile ]]; then
  old=$(cat "$engine_pidfile")
  if [[ $(cat "/proc/$old/comm" 2>/dev/null) == dockerd ]]; then
    fail "a derivlab engine already runs (pid $old, $engine_sock): another compose test? stop it first"
  fi
  rm -f "$engine_pidfile"
fi
mkdir -p "$engine_root" "$engine_exec_root"
setsid dockerd --bridge=none --iptables=false --ip6tables=false --ip-masq=false \
  --data-root "$engine_root" --exec-root "$engine_exec_root" \
  -H "unix://$engine_sock" --pidfile "$engine_pidfile" >"$work/dockerd.log" 2>&1 &
engine_started=1
engine_up() { docker version >/dev/null 2>&1; }
t0=$(date +%s)
until engine_up; do
  if ! kill -0 $! 2>/dev/null; then
    fail "dockerd exited at start: $(tail -n 5 "$work/dockerd.log")"
  fi
  (($(date +%s) - t0 < 60)) || fail "dockerd did not answer on $engine_sock within 60 s"
  sleep 0.5
done
log "engine $(docker version -f '{{.Server.Version}}') up, pid $(cat "$engine_pidfile"), storage $(docker info -f '{{.Driver}}')"

# ---- 4. the base image -----------------------------------------------------------------------
phase "base image"
if docker image inspect debian:bookworm >/dev/null 2>&1; then
  log "debian:bookworm present in the engine"
else
  if [[ ! -s $rootfs_tar ]]; then
    mirror=$(awk '/^URIs:/ {print $2; exit}' /etc/apt/sources.list.d/debian.sources 2>/dev/null || true)
    if [[ -z $mirror ]]; then
      mirror=$(awk '$1 == "deb" {print $2; exit}' /etc/apt/sources.list 2>/dev/null || true)
    fi
    [[ -n $mirror ]] || fail "no Debian mirror in /etc/apt/sources.list*: cannot debootstrap the base image"
    log "debootstrap --variant=minbase bookworm from $mirror"
    debootstrap --variant=minbase bookworm "$work/rootfs" "$mirror" >"$work/debootstrap.log" 2>&1 ||
      fail "debootstrap from $mirror failed (mirror not reachable?): $(tail -n 3 "$work/debootstrap.log")"
    # Same apt sources as the host (bookworm, -updates, -security), as the official image has.
    if [[ -f /etc/apt/sources.list.d/debian.sources ]]; then
      cp /etc/apt/sources.list.d/debian.sources "$work/rootfs/etc/apt/sources.list.d/"
      rm -f "$work/rootfs/etc/apt/sources.list"
    fi
    rm -rf "$work/rootfs/var/cache/apt/archives/"*.deb "$work/rootfs/var/lib/apt/lists/"*
    mkdir -p "$cache_dir"
    tar --numeric-owner -C "$work/rootfs" -cf "$rootfs_tar.tmp" . && mv "$rootfs_tar.tmp" "$rootfs_tar"
    rm -rf "$work/rootfs"
    log "rootfs cached: $rootfs_tar ($(du -m "$rootfs_tar" | cut -f1) MB)"
  else
    log "rootfs from the cache: $rootfs_tar"
  fi
  docker import --change 'CMD ["bash"]' "$rootfs_tar" debian:bookworm >/dev/null ||
    fail "docker import of $rootfs_tar failed"
fi

# ---- 5. the lab image ------------------------------------------------------------------------
phase "build images"
# Each output line stamped with the time it arrived, to time the Dockerfile's steps.
stamp() { while IFS= read -r line; do printf '%(%s)T %s\n' -1 "$line"; done; }
build_rc=0
# --force-rm: a failed step's container is removed too (the legacy builder keeps it, and the
# check for containers left in the engine at the end would then fail the next run).
build_args=(--force-rm)
[[ -n ${DERIVLAB_COMPOSE_JOBS:-} ]] && build_args+=(--build-arg "DERIVLAB_JOBS=$DERIVLAB_COMPOSE_JOBS")
"${compose[@]}" build "${build_args[@]}" 2>&1 | stamp >"$work/build.log" || build_rc=$?
if ((build_rc != 0)) || ! grep -q "Successfully tagged $image" "$work/build.log"; then
  grep -E '^[0-9]+ Step ' "$work/build.log" | tail -n 3 | cut -d' ' -f2- | sed 's/^/    /'
  fail "docker-compose build failed: $(tail -n 15 "$work/build.log" | cut -d' ' -f2-)"
fi
# The slow steps (the first service's build; the others reuse its cached layers).
awk '$2 == "Step" { if (step != "") { d = $1 - t; if (d >= 5) printf "    %4d s  %s\n", d, step }
                    t = $1; step = substr($0, index($0, $2), 90) }
     /Successfully tagged/ { if (step != "") { d = $1 - t; if (d >= 5) printf "    %4d s  %s\n", d, step }
                             step = "" }' "$work/build.log"
grep -E '^[0-9]+ (build packages|runtime packages)' "$work/build.log" | cut -d' ' -f2- | sort -u |
  cut -c1-200 | sed 's/^/    /' || true
# Tag the build stage's last layer (the id printed before the runtime stage's FROM), so that
# pruning dangling images at the end keeps this build's layer cache and drops older builds'.
build_stage_id=$(awk '$2 == "--->" && NF == 3 && $3 ~ /^[0-9a-f]+$/ { id = $3 }
  $2 == "Step" && / : FROM debian:bookworm$/ && id != "" { print id; exit }' "$work/build.log")
[[ -n $build_stage_id ]] && docker tag "$build_stage_id" "derivlab-build:$tag" ||
  fail "cannot find the build stage's image in the build log"

phase "check image"
size_mb() { docker image inspect -f '{{.Size}}' "$1" | awk '{printf "%.0f", $1 / 1e6}'; }
log "image sizes: debian:bookworm $(size_mb debian:bookworm) MB, build stage $(size_mb "derivlab-build:$tag") MB," \
  "$image $(size_mb "$image") MB"
docker history --format '{{.Size}}\t{{.CreatedBy}}' "$image" | awk -F'\t' '$1 !~ /^0B$/' |
  head -n 6 | cut -c1-110 | sed 's/^/    layer /'
uid=$(docker run --rm --network none --entrypoint id "$image" -u) || fail "cannot run $image"
[[ $uid == "$image_uid" ]] || fail "$image runs as uid $uid, not the non-root user $image_uid"
docker run --rm --network none --entrypoint sh "$image" -c '
  for c in cc gcc g++ c++ clang cmake ld as make; do
    if command -v "$c" >/dev/null; then echo "$c"; exit 1; fi
  done' >"$work/compilers" || fail "the runtime image has build tools: $(cat "$work/compilers")"
for exe in derivlab-plant derivlab-estimator derivlab-monitor derivlab-health derivlab-diagnosis \
  derivlab-controller; do
  docker run --rm --network none "$image" "$exe" --help >/dev/null || fail "$exe --help fails in $image"
done
log "$image: runs as uid $uid, no compiler or build tool, each service's --help works"
if [[ ${DERIVLAB_COMPOSE_STOP_AFTER:-} == image ]]; then
  phase "stop engine"
  stop_engine
  print_timings
  exit 0
fi

# ---- 6. the lab, host network ----------------------------------------------------------------
phase "lab up"
mkdir -p "$reports"
chown "$image_uid:$image_uid" "$reports"
lab_up=1
"${compose[@]}" up -d --no-build >"$work/up.log" 2>&1 || fail "docker-compose up failed: $(tail -n 10 "$work/up.log")"
networks=$(docker network ls --format '{{.Name}}' | sort | tr '\n' ' ')
[[ $networks == "host none " ]] || fail "the engine has networks '$networks': the host-network lab must create none"
# The Chen lab's services: those a plain `up` starts (`config --services` lists every profile's).
mapfile -t services <"$work/chen-services"
# Container ids, once (docker-compose is slow to start); a restart keeps the container's id.
declare -A cids
for s in "${services[@]}"; do
  cid=$("${compose[@]}" ps -q "$s")
  [[ -n $cid ]] || fail "service $s has no container"
  cids[$s]=$cid
  mode=$(docker inspect -f '{{.HostConfig.NetworkMode}}' "$cid")
  [[ $mode == host ]] || fail "service $s runs with network mode $mode"
  docker inspect -f '{{range .Config.Env}}{{println .}}{{end}}' "$cid" |
    grep -qx "CYCLONEDDS_URI=file:///etc/derivlab/cyclonedds/loopback.xml" ||
    fail "service $s does not run with the loopback Cyclone DDS profile"
done
n=$(docker ps -q --filter "label=com.docker.compose.project=$project" | wc -l)
((n == ${#services[@]})) || fail "a plain up started $n containers, not the Chen lab's ${#services[@]}"
log "services up, all on the host network with the loopback profile: ${services[*]}"

all_healthy() {
  local s st
  for s in "${services[@]}"; do
    st=$(docker inspect -f '{{.State.Status}}/{{if .State.Health}}{{.State.Health.Status}}{{end}}' "${cids[$s]}")
    [[ $st == running/healthy ]] || return 1
  done
}
wait_for 90 "every service healthy" all_healthy
log "every service healthy"

# The monitor prints its table every second (stdout, so `docker logs`): one row per variant,
#   variant ch j M T[ms] received RMSE delay(3 words) noise(3 words) dlmiss latency gaps live family params
# monitor_rows VARIANT [SINCE]: "<received> <live>" of each row of VARIANT printed since SINCE
# (unix time; default: the whole log), oldest first.
monitor_rows() {
  docker logs ${2:+--since "$2"} "${cids[monitor]}" 2>/dev/null |
    awk -v id="$1" '$1 == id && $6 ~ /^[0-9]+$/ { print $6, $17 }'
}
# The newest row of VARIANT: "<received> <live>", or "0 none" before the first one.
monitor_row() {
  local row
  row=$(monitor_rows "$1" | tail -n 1)
  echo "${row:-0 none}"
}
received() { monitor_row "$1" | cut -d' ' -f1; }
# Succeeds when the monitor received more than $2 estimates of variant $1 and sees it alive.
receiving() {
  local n live
  read -r n live <<<"$(monitor_row "$1")"
  ((n > $2)) && [[ $live == alive ]]
}
phase "estimates of both variants"
for v in "${variants[@]}"; do
  wait_for 90 "the monitor to receive estimates of variant $v" receiving "$v" 0
  log "monitor received $(received "$v") estimates of variant $v"
done

# ---- 7. crash one estimator ------------------------------------------------------------------
phase "crash and restart"
crash_cid=${cids[$crash_service]}
pid_before=$(docker inspect -f '{{.State.Pid}}' "$crash_cid")
restarts_before=$(docker inspect -f '{{.RestartCount}}' "$crash_cid")
[[ $pid_before -gt 0 ]] || fail "$crash_service has no main process"
log "SIGKILL to $crash_service's main process (host pid $pid_before, $(cat "/proc/$pid_before/comm"))"
kill -KILL "$pid_before"
t_crash=$(now)
restarted() {
  local st
  st=$(docker inspect -f '{{.State.Running}} {{.RestartCount}} {{.State.Pid}}' "$crash_cid")
  read -r running count pid <<<"$st"
  [[ $running == true && $count -gt $restarts_before && $pid -ne $pid_before && $pid -gt 0 ]]
}
wait_for 60 "the restart policy to bring $crash_service back" restarted
log "$crash_service restarted by its policy in $(elapsed "$t_crash") s" \
  "(restart count $(docker inspect -f '{{.RestartCount}}' "$crash_cid"))"
# Every estimate the killed process sent is in the monitor's tables printed 1 s after the crash
# and later (delivery takes milliseconds; it prints one table a second), so a count growing
# past the first of those tables can only come from the restarted process.
since=$(awk -v t="$t_crash" 'BEGIN { printf "%.3f", t + 1.0 }')
back_again() {
  local rows first last
  rows=$(monitor_rows "$crash_variant" "$since")
  [[ -n $rows ]] || return 1
  first=$(head -n 1 <<<"$rows")
  last=$(tail -n 1 <<<"$rows")
  ((${last% *} > ${first% *})) && [[ ${last#* } == alive ]] || return 1
  log "monitor receives variant $crash_variant again $(elapsed "$t_crash") s after the crash:" \
    "${first% *} estimates in its first table 1 s after the crash, now ${last% *}"
  states=$(cut -d' ' -f2 <<<"$rows" | uniq | tr '\n' ' ')
  log "monitor's liveliness of $crash_variant since then: $states"
}
wait_for 90 "the monitor to receive estimates of variant $crash_variant again" back_again
wait_for 60 "$crash_service healthy again" all_healthy

# ---- 8. teardown -----------------------------------------------------------------------------
phase "lab down"
"${compose[@]}" logs --no-color >"$work/lab.log" 2>&1 || true
"${compose[@]}" down --remove-orphans >"$work/down.log" 2>&1 || fail "docker-compose down failed"
lab_up=0
left=$(docker ps -aq --filter "label=com.docker.compose.project=$project")
[[ -z $left ]] || fail "containers left after down: $left"
[[ -s $reports/report.json ]] || fail "no report.json on the monitor's volume after the run"
report_has_variants "final report" "$reports/report.json" "${variants[@]}" ||
  fail "the final report.json lacks estimates of a variant"
# The recorder's file, closed on its SIGTERM: every Chen stream is in it, and it reads whole.
[[ -s $reports/run.mcap ]] || fail "no run.mcap from the recorder on the reports volume"
[[ -x $derivlab_cli ]] || fail "no $derivlab_cli to inspect the recording (build the derivlab target)"
"$derivlab_cli" inspect --json "$reports/run.mcap" >"$work/inspect.json" 2>"$work/inspect.err" ||
  fail "derivlab inspect failed on the compose recording: $(tail -n 3 "$work/inspect.err")"
/usr/bin/python3 - "$work/inspect.json" <<'PY' || fail "the compose recording lacks a stream"
import json, sys
d = json.load(open(sys.argv[1]))
n = {c["topic"]: c["messages"] for c in d["channels"]}
missing = [t for t in ("derivlab/measurement", "derivlab/ground_truth", "derivlab/estimate") if n.get(t, 0) == 0]
print("    recording: " + ", ".join(f"{t} {n.get(t, 0)}" for t in sorted(n)))
sys.exit(1 if missing else 0)
PY
ls "$reports" | sed 's/^/    reports: /'

# ---- 9. the pendulum lab ---------------------------------------------------------------------
# deploy/lab/pendulum.textproto as containers: profile "pendulum", its own compose project and
# DDS domain. Naming its services starts them only (not the Chen lab's).
phase "pendulum lab"
mkdir -p "$pendulum_reports"
chown "$image_uid:$image_uid" "$pendulum_reports"
[[ -x $derivlab_cli ]] || fail "no $derivlab_cli to follow the pendulum lab's events (build the derivlab target)"
# Started before the services, so it hears their events while they run (events are
# transient-local: a reader that matches a running service late still gets its earlier ones; a
# service's events leave with it); returns once the three one-shot services published their end.
DERIVLAB_DOMAIN=$pendulum_domain "$derivlab_cli" lab events --until-ended diagnosis,controller,plant \
  --timeout 300 --json >"$work/pendulum-events.jsonl" 2>"$work/pendulum-events.err" &
events_pid=$!
pendulum_up=1
t_pendulum=$(now)
"${compose_pendulum[@]}" up -d --no-build "${pendulum_services[@]}" >"$work/pendulum-up.log" 2>&1 ||
  fail "docker-compose --profile pendulum up failed: $(tail -n 10 "$work/pendulum-up.log")"
declare -A pcids
for s in "${pendulum_services[@]}"; do
  cid=$("${compose_pendulum[@]}" ps -q "$s")
  [[ -n $cid ]] || fail "pendulum service $s has no container"
  pcids[$s]=$cid
  mode=$(docker inspect -f '{{.HostConfig.NetworkMode}}' "$cid")
  [[ $mode == host ]] || fail "pendulum service $s runs with network mode $mode"
  env=$(docker inspect -f '{{range .Config.Env}}{{println .}}{{end}}' "$cid")
  grep -qx "CYCLONEDDS_URI=file:///etc/derivlab/cyclonedds/loopback.xml" <<<"$env" ||
    fail "pendulum service $s does not run with the loopback Cyclone DDS profile"
  grep -qx "DERIVLAB_DOMAIN=$pendulum_domain" <<<"$env" ||
    fail "pendulum service $s is not on the pendulum lab's DDS domain $pendulum_domain"
done
left=$(docker ps -q --filter "label=com.docker.compose.project=$pendulum_project" \
  --filter "label=com.docker.compose.service=plant")
[[ -z $left ]] || fail "the pendulum profile started the Chen lab's plant too"
networks=$(docker network ls --format '{{.Name}}' | sort | tr '\n' ' ')
[[ $networks == "host none " ]] || fail "the engine has networks '$networks': the host-network lab must create none"
log "pendulum lab up on domain $pendulum_domain: ${pendulum_services[*]}"

# The plant runs one experiment (side-step, swing-up, 5 s of stabilisation: 9.6 s of plant
# time, real time) and ends on the controller's MODE_STOP; the controller ends after it.
experiment_over() {
  local s
  for s in pendulum-controller pendulum-plant; do
    [[ $(docker inspect -f '{{.State.Status}}' "${pcids[$s]}") == exited ]] || return 1
  done
}
wait_for 120 "the pendulum controller and plant to end their experiment" experiment_over
log "pendulum controller and plant ended $(elapsed "$t_pendulum") s after up"
for s in "${pendulum_oneshots[@]}"; do
  read -r st code restarts <<<"$(docker inspect -f '{{.State.Status}} {{.State.ExitCode}} {{.RestartCount}}' "${pcids[$s]}")"
  [[ $st == exited ]] || fail "$s is still $st after the experiment ended"
  ((code == 0)) || fail "$s exited with code $code: $(docker logs --tail 5 "${pcids[$s]}" 2>&1 | tr '\n' ' ')"
  ((restarts == 0)) || fail "$s was restarted $restarts time(s): a one-shot service must not restart"
done
log "diagnosis, controller and plant exited 0, none restarted"
docker logs "${pcids[pendulum-diagnosis]}" >"$work/pendulum-diagnosis.log" 2>&1
docker logs "${pcids[pendulum-controller]}" >"$work/pendulum-controller.log" 2>&1
docker logs "${pcids[pendulum-plant]}" >"$work/pendulum-plant.log" 2>&1
# Their results as they published them on derivlab/lab_event: the watcher exits 0 once all
# three ended with code 0 (and names any that did not).
events_rc=0
wait "$events_pid" || events_rc=$?
events_pid=
((events_rc == 0)) || fail "derivlab lab events: not every one-shot service ended cleanly (rc $events_rc): $(tr '\n' ' ' <"$work/pendulum-events.err")"
python3 - "$work/pendulum-events.jsonl" "$pendulum_fault_gain" <<'EOF2' || fail "the pendulum lab's events do not show the expected run"
import json, sys
events = [json.loads(line) for line in open(sys.argv[1]) if line.strip()]
gain = float(sys.argv[2])
def of(source, kind):
    return [e for e in events if e["source"] == source and e["kind"] == kind]
ok = True
def check(cond, what):
    global ok
    print(f"[compose-test] events: {'ok' if cond else 'FAILED'}: {what}")
    ok = ok and cond
reports = of("diagnosis", "fault_report")
check(len(reports) == 1, f"the diagnosis published one fault decision ({len(reports)})")
if reports:
    r = reports[0]
    check(r.get("fault") == "actuator", f"it found the actuator loss: {r.get('text')}")
    check(r.get("value") is not None and abs(r["value"] - gain) <= 0.1 * gain,
          f"sized f_a = {r.get('value')} within 10 % of {gain}")
phases = [e.get("mode") for e in of("controller", "phase")]
check("swing-up" in phases and "stabilise" in phases, f"the controller swung up and stabilised: {phases}")
check(not of("controller", "safe_stop") and not of("plant", "rail_hit"), "no safe stop, no rail hit")
for s in ("diagnosis", "controller", "plant"):
    end = of(s, "ended")
    check(len(end) == 1 and end[0]["code"] == 0, f"{s} ended with code 0: {end[0]['text'] if end else 'no end'}")
sys.exit(0 if ok else 1)
EOF2
log "pendulum lab events: $(wc -l <"$work/pendulum-events.jsonl") heard, all as expected"

# The monitor and the estimators run until stopped; the monitor writes its report then.
"${compose_pendulum[@]}" stop >"$work/pendulum-stop.log" 2>&1 || fail "docker-compose stop of the pendulum lab failed"
"${compose_pendulum[@]}" logs --no-color >"$work/pendulum-lab.log" 2>&1 || true
"${compose_pendulum[@]}" down --remove-orphans >"$work/pendulum-down.log" 2>&1 ||
  fail "docker-compose down of the pendulum lab failed"
pendulum_up=0
left=$(docker ps -aq --filter "label=com.docker.compose.project=$pendulum_project")
[[ -z $left ]] || fail "pendulum containers left after down: $left"
left=$(docker ps -aq)
[[ -z $left ]] || fail "containers left in the engine after both labs went down: $left"
[[ -s $pendulum_reports/report.json ]] || fail "no report.json in the pendulum monitor's reports folder"
report_has_variants "pendulum report" "$pendulum_reports/report.json" "${pendulum_variants[@]}" ||
  fail "the pendulum monitor's report.json lacks estimates of a pendulum variant"
ls "$pendulum_reports" | sed 's/^/    pendulum reports: /'

# ---- 10. the engine --------------------------------------------------------------------------
phase "stop engine"
# Older builds' untagged layers; this build's stay cached (tagged) for the next run.
docker image prune -f >/dev/null 2>&1 || true
stop_engine
[[ ! -S $engine_sock ]] || log "note: $engine_sock left behind by dockerd"
print_timings
