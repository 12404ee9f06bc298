#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# The conventions every linenav tool keeps (tools/common/cli.hpp), checked on the binaries:
#   cli_conventions_test.sh LINENAV LINENAVD LINENAVCTL COMPLETION_DIR WORK CMAKE CHECK_JSON VERSION
set -euo pipefail
linenav=$1 linenavd=$2 linenavctl=$3 completions=$4 work=$5 cmake=$6 check_json=$7 version=$8
fail() { echo "FAIL: $*" >&2; exit 1; }
rm -rf "$work"
mkdir -p "$work"

# run EXPECTED_RC CMD...: runs CMD with stdout/stderr in $work/out, $work/err; checks the code.
run() {
  local expected=$1
  shift
  local rc=0
  "$@" > "$work/out" 2> "$work/err" || rc=$?
  [ "$rc" -eq "$expected" ] || fail "'$*' exited $rc, expected $expected; stderr: $(cat "$work/err")"
}
err_has() { grep -qF -- "$1" "$work/err" || fail "stderr lacks \"$1\": $(cat "$work/err")"; }
json() {  # json KEYS [EQUALS]: stdout is one JSON object with these keys
  "$cmake" -DFILE="$work/out" "-DKEYS=$1" "-DEQUALS=${2:-}" -P "$check_json" || fail "bad JSON from the last command"
}

# --version: project version and commit, exit 0, the same form in all three tools.
for binary in "$linenav" "$linenavd" "$linenavctl"; do
  tool=$(basename "$binary")
  run 0 "$binary" --version
  grep -Eq "^$tool ${version//./\\.} \(commit ([0-9a-f]{7,40}(-modified)?|unknown), " "$work/out" \
    || fail "$tool --version: $(cat "$work/out")"
done

# Mistyped commands and options: named, with the closest one, at every level; exit 2.
run 2 "$linenav" mapp build
err_has "linenav: unknown command 'mapp'; did you mean 'map'?"
run 2 "$linenav" map biuld rec map
err_has "linenav map: unknown command 'biuld'; did you mean 'build'?"
run 2 "$linenav" sim recrod
err_has "linenav sim: unknown command 'recrod'; did you mean 'record'?"
run 2 "$linenav" camera ifno sim:corridor
err_has "linenav camera: unknown command 'ifno'; did you mean 'info'?"
run 2 "$linenav" xyzzy
err_has "linenav: unknown command 'xyzzy'; the commands are"
run 2 "$linenav" demo --josn
err_has "linenav demo: unknown option '--josn'; did you mean '--json'?"
run 2 "$linenav" --log-levle debug demo
err_has "linenav: unknown option '--log-levle'; did you mean '--log-level'?"
run 2 "$linenav" map
err_has "linenav map: a command is required: 'build', 'show', 'merge' or 'route'"
run 2 "$linenav" map build
err_has "linenav map build: RECORDING is required"
run 2 "$linenav" demo --fps 500
err_has "linenav demo: --fps"
run 2 "$linenavctl" stauts
err_has "linenavctl: unknown command 'stauts'; did you mean 'status'?"
run 2 "$linenavd" --chekc
err_has "linenavd: unknown option '--chekc'; did you mean '--check'?"
# A camera address nobody knows: a device error (3), the known schemes named.
run 3 "$linenav" camera info foo:bar
err_has "unknown scheme 'foo'"

# Exit codes in every --help epilogue.
for cmd in "$linenav" "$linenav map build" "$linenav sim robot" "$linenavd" "$linenavctl" "$linenavctl status"; do
  # shellcheck disable=SC2086
  run 0 $cmd --help
  grep -q '^Exit status:' "$work/out" || fail "'$cmd --help' has no exit status"
  grep -q '^  2  unknown ' "$work/out" || fail "'$cmd --help' does not document exit code 2"
done

# --json on reporting commands: one JSON object on stdout, progress (if any) on stderr.
run 0 "$linenav" sim view --world corridor --pose 2,0,0 --out "$work/view.png" --json
json "out;width;height;world;pose.x;collision" "width=640;height=480"
run 0 "$linenav" sim plot --world room --out "$work/top.png" --json
json "out;width;height;world;path_m"
run 0 "$linenav" sim record --world corridor --frames 40 --out "$work/rec" --json
json "recording;frames;completed;distance_m" "frames=40"
grep -q 'sim record: ' "$work/err" || fail "sim record showed no progress: $(cat "$work/err")"
run 0 "$linenav" camera info "sim:corridor" --json
json "device;description;width;intrinsics.fx;first_frame;counters.completed" "first_frame=ok"
run 0 "$linenav" camera grab "sim:corridor" --frames 3 --out "$work/grab.png" --json
json "device;received;frames_per_s;counters;out" "received=3"
run 0 "$linenav" camera grab "sim:corridor" --lines --out "$work/grab_lines.png" --json
json "segments;extract_ms;out" "received=1"
grep -Eq '"segments":[1-9][0-9]' "$work/out" || fail "camera grab --lines found fewer than 10 segments: $(cat "$work/out")"
run 0 "$linenav" robot info sim: --json
json "port;name;class;subclass;battery_v;pose.theta;motors_enabled;sonar_m" "motors_enabled=OFF"

# map build / map show / record import: JSON, and progress as plain lines off a terminal.
run 0 "$linenav" map build "$work/rec" "$work/map" --json
json "recording;map;frames;key_images;edges;keys" "frames=40"
grep -q '^map build: 100% (40/40 frames)' "$work/err" || fail "map build: no final progress line: $(cat "$work/err")"
if grep -q $'\r' "$work/err"; then fail "map build wrote '\\r' into non-terminal output"; fi
run 0 "$linenav" map show "$work/map" --out "$work/sheet.png" --json
json "map;key_images;edges;sheet;intrinsics.fx;params.source;keys;graph;path.length_m" \
  "path.source=ground_truth;path.poses=40"
cat > "$work/calib.yaml" <<'YAML'
%YAML:1.0
---
image_width: 640
image_height: 480
camera_matrix: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 500., 0., 320., 0., 500., 240., 0., 0., 1. ]
distortion_coefficients: !!opencv-matrix
   rows: 1
   cols: 5
   dt: d
   data: [ 0., 0., 0., 0., 0. ]
YAML
run 0 "$linenav" record import --images "$work/rec/frames" --intrinsics "$work/calib.yaml" --out "$work/imported" --json
json "images;recording;frames;intrinsics.fx;distortion_kept;poses;rate_hz" "frames=40;distortion_kept=OFF"
grep -q '^record import: 100% (40/40 frames)' "$work/err" || fail "record import: no final progress line: $(cat "$work/err")"
# record upgrade reports as JSON too: the imported recording made format 1 again as format 1
# wrote it (index.csv without the frame size and checksum columns, recording.yaml without
# manifest and seal), then checked and upgraded.
cp -r "$work/imported" "$work/format1"
sed -i 's/,[^,]*,[^,]*$//' "$work/format1/index.csv"
sed -i '/^manifest:/,$d; s/^format: 2$/format: 1\nframes: 40/' "$work/format1/recording.yaml"
run 0 "$linenav" record upgrade "$work/format1" --json
json "recording;frames;from_format;format" "frames=40;from_format=1;format=2"
# The taught path of a recording without poses comes from its odometry.
run 0 "$linenav" map show "$work/map" --recording "$work/imported" --out "$work/sheet2.png" --json
json "path.length_m" "path.source=odometry;path.poses=40"
# Runs: none yet, and a directory that is not a run named.
run 0 "$linenav" run list "$work/state" --json
json "state_dir;runs"
run 1 "$linenav" run show "$work/map" --out "$work/run.png"
err_has "run.json: missing"
# Forced onto a bar (what a terminal gets): redrawn in place with '\r'.
run 0 env LINENAV_PROGRESS=bar "$linenav" map build "$work/rec" "$work/map2"
grep -q $'\r  map build \[' "$work/err" || fail "LINENAV_PROGRESS=bar drew no bar: $(cat -A "$work/err" | head -3)"
grep -q '^40 frames -> [0-9]* key images' "$work/out" || fail "map build's text report changed: $(cat "$work/out")"

# The bash completion: commands, options, nested commands, for each tool.
complete_words() {  # complete_words TOOL WORD...: the candidates for the last word
  local tool=$1
  shift
  bash -c 'source "$1"; shift; COMP_WORDS=("$@"); COMP_CWORD=$(($# - 1)); _"${COMP_WORDS[0]}"; echo "${COMPREPLY[*]}"' \
    _ "$completions/$tool" "$tool" "$@"
}
[ "$(complete_words linenav ma)" = "map" ] || fail "completion of 'linenav ma': $(complete_words linenav ma)"
[ "$(complete_words linenav map b)" = "build" ] || fail "completion of 'linenav map b': $(complete_words linenav map b)"
[ "$(complete_words linenav --log-level debug sim rec)" = "record" ] \
  || fail "completion after an option's value: $(complete_words linenav --log-level debug sim rec)"
[ "$(complete_words linenav demo --js)" = "--json" ] || fail "completion of 'linenav demo --js': $(complete_words linenav demo --js)"
[ "$(complete_words linenavctl sta)" = "status" ] || fail "completion of 'linenavctl sta': $(complete_words linenavctl sta)"
[ "$(complete_words linenavd --che)" = "--check" ] || fail "completion of 'linenavd --che': $(complete_words linenavd --che)"
echo "PASS"
