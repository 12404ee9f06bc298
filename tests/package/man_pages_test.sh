#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# Every command of each tool, found by walking its --help output (CLI11's "Subcommands:"
# lists), has a section in the man page the build generated, and the exit codes are
# documented in both the man page and the --help epilogues.
#   man_pages_test.sh MAN_DIR LINENAV LINENAVD LINENAVCTL
set -euo pipefail
man_dir=$1
shift
fail() { echo "FAIL: $*" >&2; exit 1; }

# The commands listed under "Subcommands:" in a --help text on stdin.
commands_in() {
  awk '/^Subcommands:/ { on = 1; next } on && /^$/ { on = 0 } on && NF { print $1 }'
}

checked=0
for binary in "$@"; do
  tool=$(basename "$binary")
  page=$(ls "$man_dir/$tool".[18] 2>/dev/null | head -1)
  [ -n "$page" ] || fail "no man page for $tool in $man_dir"
  # roff escapes '-' as '\-'; compare with the escapes undone.
  text=$(sed 's/\\-/-/g' "$page")
  grep -q '^\.SH "EXIT STATUS"' <<< "$text" || fail "$page has no EXIT STATUS section"
  for code in 0 1 2; do
    grep -qx "\.B $code" <<< "$text" || fail "$page documents no exit code $code"
  done
  grep -q '^\.SH OPTIONS' <<< "$text" || fail "$page has no OPTIONS section"
  grep -q -- '--version' <<< "$text" || fail "$page does not document --version"

  # Breadth-first over command paths, one --help per path.
  queue=("")
  while [ ${#queue[@]} -gt 0 ]; do
    path=${queue[0]}
    queue=("${queue[@]:1}")
    # shellcheck disable=SC2086  # the path splits into words on purpose
    help=$("$binary" $path --help)
    grep -q '^Exit status:' <<< "$help" || fail "'$tool${path:+ $path} --help' has no exit status epilogue"
    for sub in $(commands_in <<< "$help"); do
      full="${path:+$path }$sub"
      grep -q "^\.SS \"$tool $full\( \|\"\)" <<< "$text" || fail "$page has no section for '$tool $full'"
      checked=$((checked + 1))
      queue+=("$full")
    done
  done
done
[ "$checked" -gt 10 ] || fail "only $checked commands found: the --help walk is broken"
echo "PASS: $checked commands of $# tools each have their man page section and exit codes"
