#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# `linenav robot info` and `linenav robot drive` against `linenav sim robot` on a free
# loopback port (the simulator binds port 0 and prints the port it got).
set -euo pipefail
linenav="$1"
work=$(mktemp -d)
sim_pid=""
cleanup() {
  if [ -n "$sim_pid" ]; then kill "$sim_pid" 2>/dev/null || true; wait "$sim_pid" 2>/dev/null || true; fi
  rm -rf "$work"
}
trap cleanup EXIT
fail() { echo "FAIL: $*"; echo "--- simulator output:"; cat "$work/sim.txt"; exit 1; }

"$linenav" sim robot --listen tcp:127.0.0.1:0 >"$work/sim.txt" 2>&1 &
sim_pid=$!
for _ in $(seq 200); do
  grep -q "listening on" "$work/sim.txt" && break
  sleep 0.05
done
addr=$(sed -n 's/^simulated Pioneer listening on //p' "$work/sim.txt")
[ -n "$addr" ] || fail "the simulator did not report its address"
case "$addr" in tcp:127.0.0.1:*) ;; *) fail "unexpected address '$addr'" ;; esac

"$linenav" robot info "$addr" >"$work/info.txt" 2>&1 || { cat "$work/info.txt"; fail "robot info exited non-zero"; }
cat "$work/info.txt"
for expected in "robot $addr" "name: linenav-sim" "class: Pioneer" "subclass: p3dx-sh" "battery: 12.8 V" \
                "pose: x 0.000 m, y 0.000 m, theta 0.0 deg" "motors: disabled" "sonar: 16 readings"; do
  grep -qF "$expected" "$work/info.txt" || fail "robot info output lacks '$expected'"
done

"$linenav" robot drive "$addr" --v 0.2 --w 0 --for 1s >"$work/drive.txt" 2>&1 || { cat "$work/drive.txt"; fail "robot drive exited non-zero"; }
cat "$work/drive.txt"
moved=$(sed -n 's/^  moved \([0-9.]*\) m.*/\1/p' "$work/drive.txt")
[ -n "$moved" ] || fail "robot drive did not report the distance moved"
# 1 s at up to 0.2 m/s with a 0.3 m/s^2 ramp and the stop: between 0.05 and 0.3 m.
awk -v m="$moved" 'BEGIN { exit !(m > 0.05 && m < 0.3) }' || fail "moved $moved m, expected 0.05..0.3 m"

# A port nobody listens on fails with a one-line reason and a non-zero status.
kill -INT "$sim_pid"
wait "$sim_pid" || fail "the simulator did not exit cleanly on SIGINT"
sim_pid=""
grep -q "simulated Pioneer stopped: 2 sessions" "$work/sim.txt" || fail "the simulator did not count two sessions"
if "$linenav" robot info "$addr" >"$work/refused.txt" 2>&1; then fail "robot info succeeded with no robot"; fi
grep -q "cannot connect" "$work/refused.txt" || { cat "$work/refused.txt"; fail "no clear error for a refused connection"; }
# The pty form: a symlink to the slave side that the driver opens like /dev/ttyUSB0.
"$linenav" sim robot --pty "$work/robot-tty" >"$work/sim.txt" 2>&1 &
sim_pid=$!
for _ in $(seq 200); do
  [ -L "$work/robot-tty" ] && break
  sleep 0.05
done
[ -L "$work/robot-tty" ] || fail "sim robot --pty did not create its symlink"
"$linenav" robot info "$work/robot-tty" >"$work/info-pty.txt" 2>&1 || { cat "$work/info-pty.txt"; fail "robot info over the pty exited non-zero"; }
grep -qF "name: linenav-sim" "$work/info-pty.txt" || fail "robot info over the pty lacks the robot name"
kill -TERM "$sim_pid"
wait "$sim_pid" || fail "the pty simulator did not exit cleanly on SIGTERM"
sim_pid=""
[ ! -e "$work/robot-tty" ] || fail "the pty symlink was left behind"
echo "PASS"
