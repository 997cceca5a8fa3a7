#!/bin/sh
# derivlab-healthcheck [FILE MAX_AGE_S]
# The compose healthcheck of every derivlab container. Healthy when the service (the container's
# PID 1) is alive and running, not stopped (SIGSTOP, state T) or a zombie, and, when FILE is
# given, FILE exists and was modified within the last MAX_AGE_S seconds (a service's periodic
# output, e.g. the monitor's report.json).
set -u
state=$(awk '/^State:/ {print $2}' /proc/1/status 2>/dev/null)
case "$state" in
  R | S | D) ;;
  *) echo "service (pid 1) is in state '${state:-gone}'"; exit 1 ;;
esac
if [ $# -ge 1 ]; then
  file=$1
  max_age_s=${2:-10}
  if [ ! -e "$file" ]; then echo "$file does not exist yet"; exit 1; fi
  age_s=$(( $(date +%s) - $(stat -c %Y "$file") ))
  if [ "$age_s" -gt "$max_age_s" ]; then echo "$file is ${age_s} s old (limit ${max_age_s} s)"; exit 1; fi
fi
echo "ok: $(cat /proc/1/comm) $state"
