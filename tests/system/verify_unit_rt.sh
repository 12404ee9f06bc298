#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# Real-time scheduling, CPU pinning and mlockall under the restrictions of the systemd unit,
# without systemd as PID 1 (CI and these machines have none; on a robot the same check is
# `systemctl start linenavd` and the chrt/taskset lines below on its threads).
#
# The unit's user, limits and capabilities are applied the way systemd would apply them:
# setpriv to an unprivileged uid (nobody: the linenav user may not exist here) with an empty
# capability bounding set, no inheritable or ambient capabilities and no_new_privs, and
# prlimit with the unit's LimitRTPRIO, LimitMEMLOCK and LimitNOFILE. linenavd then teaches
# the simulated room (its teach threads and the robot port's I/O thread ask for SCHED_FIFO
# and a CPU) and the test reads every thread's policy, priority and affinity from the
# kernel, the process's locked memory and capabilities.
#
# The unit's SystemCallFilter cannot be applied without systemd; instead it is expanded
# with `systemd-analyze syscall-filter` in the unit's order, and (when strace is installed)
# every system call the daemon made during the run must be in the allowed set.
#   verify_unit_rt.sh UNIT LINENAVD LINENAVCTL [MAP]
# With MAP (a map of the simulated room), a repeat runs too and its stages are checked.
# Exit 77 (skipped) when not root: changing uid needs it. Also 77, after running every check
# it can, where the unit's limits cannot be granted (a container without CAP_SYS_RESOURCE
# whose hard RLIMIT_RTPRIO or RLIMIT_MEMLOCK is lower than the unit's): then pinning, the
# capabilities and the filter are checked, and that SCHED_FIFO and mlockall are refused
# gracefully (named in the log, the daemon running on), but not that they are granted.
set -euo pipefail
unit=$1
linenavd=$2
linenavctl=$3
map=${4:-}
[ -n "$map" ] && [ ! -f "$map/map.yaml" ] && map=""
if [ "$(id -u)" != 0 ]; then echo "SKIP: needs root to run the daemon as another user"; exit 77; fi
for tool in setpriv prlimit chrt taskset systemd-analyze; do
  command -v $tool > /dev/null || { echo "SKIP: $tool is not installed"; exit 77; }
done
fail() { echo "FAIL: $*" >&2; [ -f "$work/log" ] && { echo "--- linenavd log:"; cat "$work/log"; } >&2; exit 1; }

value() { sed -n "s/^$1=//p" "$unit" | tail -1; }
rtprio=$(value LimitRTPRIO)
memlock=$(value LimitMEMLOCK)
nofile=$(value LimitNOFILE)
bounding=$(value CapabilityBoundingSet)
[ -n "$rtprio" ] && [ -n "$memlock" ] && [ -n "$nofile" ] || fail "the unit lacks LimitRTPRIO, LimitMEMLOCK or LimitNOFILE"
[ -z "$bounding" ] || fail "CapabilityBoundingSet=$bounding: this test emulates only an empty set"
grep -q '^NoNewPrivileges=yes' "$unit" || fail "the unit does not set NoNewPrivileges=yes"
[ "$memlock" = infinity ] && memlock=unlimited
full=1
limits=(--rtprio="$rtprio:$rtprio" --memlock="$memlock:$memlock" --nofile="$nofile:$nofile")
if ! prlimit "${limits[@]}" true 2> /dev/null; then
  full=0
  limits=(--nofile="$nofile:$nofile")
  echo "note: cannot grant LimitRTPRIO=$rtprio / LimitMEMLOCK=$memlock here (hard limits $(ulimit -Hr) and" \
       "$(ulimit -Hl) kB, no CAP_SYS_RESOURCE): SCHED_FIFO and mlockall can only be checked to fail gracefully"
fi

# --- the system call filter, expanded in the unit's order -----------------------------------
declare -A expanded
expand() {  # prints the system calls of a group or a name, recursively
  local item=$1
  if [[ $item != @* ]]; then echo "$item"; return; fi
  if [ -z "${expanded[$item]+x}" ]; then
    local members
    members=$(systemd-analyze syscall-filter "$item" 2>/dev/null | sed -e 's/#.*//' | tr -s ' \t' '\n' | grep -v -x -F "$item" | grep -v '^$' || true)
    local out=""
    for m in $members; do out+="$(expand "$m")"$'\n'; done
    expanded[$item]=$out
  fi
  printf '%s' "${expanded[$item]}"
}
declare -A allowed
first=1
while IFS= read -r line; do
  list=${line#SystemCallFilter=}
  deny=0
  if [[ $list == ~* ]]; then deny=1; list=${list#\~}; fi
  if [ $first = 1 ] && [ $deny = 1 ]; then fail "a deny-list filter first: this test expects an allow list"; fi
  first=0
  for item in $list; do
    for call in $(expand "$item"); do
      if [ $deny = 1 ]; then unset "allowed[$call]"; else allowed[$call]=1; fi
    done
  done
done < <(grep '^SystemCallFilter=' "$unit")
[ ${#allowed[@]} -gt 100 ] || fail "the SystemCallFilter expanded to only ${#allowed[@]} calls"
for call in sched_setscheduler sched_setaffinity sched_getaffinity sched_getparam mlockall prctl setrlimit; do
  if [ -z "${allowed[$call]+x}" ]; then
    [ "$call" = setrlimit ] && continue  # not needed: the limits come from the unit
    fail "SystemCallFilter denies $call, which real-time stages need"
  fi
done
echo "filter: ${#allowed[@]} system calls allowed, the real-time ones among them"

# --- the daemon under the unit's user, limits and capabilities --------------------------------
work=$(mktemp -d)
pid=""
daemon=""
cleanup() {
  # The daemon first: killing strace alone would leave its traced child running.
  if [ -n "$daemon" ]; then kill -9 "$daemon" 2>/dev/null || true; fi
  if [ -n "$pid" ]; then kill -9 "$pid" 2>/dev/null || true; fi
  rm -rf "$work"
}
trap cleanup EXIT
chmod 755 "$work"
mkdir -p "$work/state" "$work/rec-root" "$work/run"  # run: the unit's RuntimeDirectory
chown 65534:65534 "$work/state" "$work/rec-root" "$work/run"
ncpu=$(nproc)
cpu1=$(( ncpu > 1 ? 1 : 0 ))
cat > "$work/linenavd.yaml" <<CONF
camera: {uri: "sim:room", fps: 30}
robot: {port: "sim:", io_thread: {cpu: $cpu1, priority: 85}}
pipeline:
  lock_memory: true
  threads:
    acquire:  {cpu: 0, priority: 60}
    extract:  {cpu: 0, priority: 50}
    match:    {cpu: $cpu1, priority: 50}
    control:  {cpu: $cpu1, priority: 70}
    watchdog: {cpu: $cpu1, priority: 80}
status: {socket: "$work/run/ctl.sock"}
state: {dir: "$work/state"}
access: {path_roots: "$work/rec-root${map:+:$(dirname "$map")}"}
teach: {driver: path, record_hz: 10}
log: {sink: console, async: false, level: info}
CONF
chmod 644 "$work/linenavd.yaml"
tracer=()
# Counting only (-c): a full trace slows the simulated robot's 5 ms loop too much.
if command -v strace > /dev/null; then tracer=(strace -f -c -U name -o "$work/trace"); fi
prlimit "${limits[@]}" \
  "${tracer[@]}" \
  setpriv --reuid=65534 --regid=65534 --clear-groups --bounding-set=-all --inh-caps=-all --ambient-caps=-all \
  --no-new-privs "$linenavd" --config "$work/linenavd.yaml" > "$work/log" 2>&1 &
pid=$!
ctl="$linenavctl --socket $work/run/ctl.sock"
for _ in $(seq 200); do $ctl status > /dev/null 2>&1 && break; sleep 0.05; done
$ctl status > /dev/null 2>&1 || fail "linenavd did not answer"
# This test's own daemon: prlimit and setpriv exec it in place, so it is $pid itself, or
# strace's child when traced. Any other linenavd of uid 65534 (another test's) is not ours.
if [ "$(cat /proc/$pid/comm 2>/dev/null)" = linenavd ]; then daemon=$pid; else daemon=$(pgrep -P "$pid" -x linenavd | head -1 || true); fi
[ -n "$daemon" ] || fail "no linenavd running as uid 65534"
$ctl teach "$work/rec-root/rec" > /dev/null || fail "teach refused"
sleep 1.5

grep -q '^CapEff:[[:space:]]*0000000000000000' "/proc/$daemon/status" || fail "the daemon has capabilities: $(grep CapEff /proc/$daemon/status)"
grep -q '^CapBnd:[[:space:]]*0000000000000000' "/proc/$daemon/status" || fail "the bounding set is not empty"
grep -q '^NoNewPrivs:[[:space:]]*1' "/proc/$daemon/status" || fail "no_new_privs is not set"
locked=$(sed -n 's/^VmLck:[[:space:]]*\([0-9]*\) kB/\1/p' "/proc/$daemon/status")
if [ $full = 1 ]; then
  [ "${locked:-0}" -gt 1000 ] || fail "mlockall did not lock memory (VmLck ${locked:-0} kB)"
else
  grep -q "mlockall refused" "$work/log" || fail "mlockall failed without saying so"
fi
echo "process: uid $(stat -c %u /proc/$daemon), no capabilities, no_new_privs, VmLck ${locked:-0} kB"

check_thread() {  # name policy priority cpu
  if [ $full = 0 ]; then set -- "$1" SCHED_OTHER 0 "$4"; fi
  local tid
  tid=$(grep -l -x "$1" /proc/$daemon/task/*/comm 2>/dev/null | head -1 | cut -d/ -f5)
  [ -n "$tid" ] || fail "no thread $1"
  local sched affinity
  sched=$(chrt -p "$tid")
  affinity=$(taskset -pc "$tid" | sed 's/.*: //')
  echo "thread $1 ($tid): $(echo "$sched" | tr '\n' ' ') cpus $affinity"
  # Matched in the shell, not with `echo | grep -q`: under pipefail, grep -q exiting at its first
  # match can kill echo with SIGPIPE and fail a check that held (CI saw "runs SCHED_OTHER,
  # expected SCHED_OTHER").
  [[ $sched == *"policy: $2"* ]] || fail "$1 runs ${sched%%$'\n'*}, expected $2"
  [[ $sched == *"priority: $3" ]] || fail "$1 has ${sched##*$'\n'}, expected priority $3"
  [ "$affinity" = "$4" ] || fail "$1 runs on cpus $affinity, expected $4"
}
check_thread arcos-io SCHED_FIFO 85 "$cpu1"
check_thread ln-teach-acq SCHED_FIFO 60 0
check_thread ln-recorder SCHED_FIFO 50 0
check_thread ln-drive SCHED_FIFO 70 "$cpu1"
if grep -qi "cannot pin" "$work/log"; then fail "linenavd could not pin a thread"; fi
if [ $full = 1 ]; then
  if grep -qi "refused" "$work/log"; then fail "linenavd reported a refusal"; fi
else
  grep -q "SCHED_FIFO priority 85 refused.*RLIMIT_RTPRIO" "$work/log" || fail "the SCHED_FIFO refusal is not reported"
fi
$ctl idle > /dev/null || fail "idle refused"
if [ -n "$map" ]; then
  $ctl repeat "$map" > /dev/null || fail "repeat refused"
  sleep 2
  check_thread ln-acquire SCHED_FIFO 60 0
  check_thread ln-extract SCHED_FIFO 50 0
  check_thread ln-match SCHED_FIFO 50 "$cpu1"
  check_thread ln-control SCHED_FIFO 70 "$cpu1"
  check_thread ln-watchdog SCHED_FIFO 80 "$cpu1"
  $ctl idle > /dev/null || fail "idle refused after the repeat"
fi
kill -TERM "$daemon"
wait "$pid" 2>/dev/null || true
pid=""
daemon=""

if [ -f "$work/trace" ]; then
  calls=$(awk 'NR > 2 && $1 ~ /^[a-z0-9_]+$/ && $1 != "total" { print $1 }' "$work/trace" | sort -u)
  # Calls strace saw before the daemon started (prlimit's and setpriv's own) are not the daemon's.
  denied=""
  for call in $calls; do
    if [ -z "${allowed[$call]+x}" ]; then denied+=" $call"; fi
  done
  setup=" setresuid setresgid setgroups capset"  # setpriv's own, before it executes linenavd
  for call in $setup; do denied=${denied// $call/}; done
  [ -z "$denied" ] || fail "the daemon made system calls the unit's filter denies:$denied"
  echo "strace: $(echo "$calls" | wc -l) distinct system calls made by the daemon, all allowed by the filter"
else
  echo "strace not installed: only the filter's expansion was checked"
fi
if [ $full = 0 ]; then
  echo "SKIP (partial): pinning, the capabilities and the filter hold under the unit's settings; SCHED_FIFO and" \
       "mlockall could not be granted here, so only their graceful refusal was checked"
  exit 77
fi
echo "PASS: SCHED_FIFO, pinning and mlockall work under the unit's user, limits and capabilities"
