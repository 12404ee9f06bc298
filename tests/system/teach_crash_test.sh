#!/bin/sh
# SPDX-License-Identifier: MIT
# A crash while teaching: linenavd records the simulated room (the scripted driver drives
# the world's path) and is killed with SIGKILL mid-recording. The recording must then be
# refused as incomplete, `linenav record recover` must keep every frame whose index row was
# written, and the recovered recording must read back.
#   teach_crash_test.sh LINENAVD LINENAVCTL LINENAV
set -eu
linenavd=$1
linenavctl=$2
linenav=$3
work=$(mktemp -d)
pid=""
cleanup() {
  if [ -n "$pid" ]; then kill -9 "$pid" 2>/dev/null || true; fi
  rm -rf "$work"
}
trap cleanup EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }

cat > "$work/linenavd.yaml" <<CONF
camera: {uri: "sim:room", fps: 30}
robot: {port: "sim:"}
pipeline: {lock_memory: false}
status: {socket: "$work/ctl.sock"}
state: {dir: "$work/state"}
access: {path_roots: "$work"}
teach: {driver: path, record_hz: 10}
log: {sink: console, async: false, level: warn}
CONF
ctl="$linenavctl --socket $work/ctl.sock"

"$linenavd" --config "$work/linenavd.yaml" &
pid=$!
i=0
until $ctl status > /dev/null 2>&1; do
  i=$((i + 1))
  [ $i -lt 100 ] || fail "linenavd did not answer on its socket within 10 s"
  sleep 0.1
done

$ctl teach "$work/rec"
sleep 2.5
kill -9 "$pid"
wait "$pid" 2>/dev/null || true
pid=""

rec="$work/rec"
[ -f "$rec/recording.partial.yaml" ] || fail "no partial header after the crash"
[ ! -f "$rec/recording.yaml" ] || fail "recording.yaml exists although the recorder never finished"
# Whole index rows (each ends in a newline) minus the header: the frames written.
rows=$(($(wc -l < "$rec/index.csv") - 1))
echo "crash after $rows frames were written"
[ "$rows" -ge 15 ] || fail "only $rows frames written in 2.5 s at 10 Hz"

if "$linenav" sim plot --world room --out "$work/top.png" --recording "$rec" 2> "$work/err"; then
  fail "the unfinished recording was accepted"
fi
grep -q "incomplete recording" "$work/err" || fail "refusal does not say incomplete: $(cat "$work/err")"

"$linenav" record recover "$rec" | tee "$work/out"
grep -q "recovered $rows frames" "$work/out" || fail "recover kept a different number of frames than the $rows written"
"$linenav" sim plot --world room --out "$work/top.png" --recording "$rec" > /dev/null \
  || fail "the recovered recording does not read back"
if "$linenav" record recover "$rec" 2> "$work/err2"; then fail "a second recover succeeded"; fi
grep -q "complete" "$work/err2" || fail "second recover: $(cat "$work/err2")"
echo "OK: $rows frames recovered after SIGKILL"
