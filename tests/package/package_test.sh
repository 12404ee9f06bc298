#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# Builds the Debian package from this build tree with CPack, then checks it as a lab would
# meet it: what `dpkg-deb -c` lists (binaries, libraries, headers, the CMake package, the
# conffile, the systemd unit and every other file of systemd/, man pages, completions,
# README and licence), the control fields and conffiles, and the tools run from a root the
# package was unpacked into with `dpkg -x`. Our libraries are static, so the tools run from
# there without LD_LIBRARY_PATH; ldd shows they load no linenav library.
#   package_test.sh BUILD_DIR WORK_DIR VERSION SOURCE_DIR CPACK
set -euo pipefail
# Output is matched with here-strings, not `cmd | grep -q`: under pipefail grep -q leaving at its
# first match can kill the writer with SIGPIPE and turn a held check (or a found fault) around.
build=$1 work=$2 version=$3 source=$4 cpack=$5
fail() { echo "FAIL: $*" >&2; exit 1; }

rm -rf "$work"
mkdir -p "$work"
start=$(date +%s)
"$cpack" -G DEB --config "$build/CPackConfig.cmake" -B "$work/out" > "$work/cpack.log" 2>&1 \
  || { cat "$work/cpack.log"; fail "cpack failed"; }
debs=("$work"/out/linenav_"$version"_*.deb)
[ -f "${debs[0]}" ] || { cat "$work/cpack.log"; fail "no linenav_${version}_*.deb in $work/out"; }
deb=${debs[0]}
echo "built $(basename "$deb") ($(( $(stat -c %s "$deb") / 1024 )) KiB) in $(( $(date +%s) - start )) s"

dpkg-deb -c "$deb" | awk '{ print $1, $2, $6 }' > "$work/contents.txt"
has() {  # has REGEX WHAT: a packaged path (./usr/...) matches REGEX
  grep -Eq " \./$1\$" "$work/contents.txt" || fail "the package lacks $2 ($1)"
}
has 'usr/bin/linenav' "the linenav tool"
has 'usr/bin/linenavd' "the daemon"
has 'usr/bin/linenavctl' "the client"
has 'usr/lib/([a-z0-9_]+-linux-gnu/)?liblinenav_core\.a' "the core library"
has 'usr/lib/([a-z0-9_]+-linux-gnu/)?liblinenav_pipeline\.a' "the pipeline library"
has 'usr/include/linenav/core/spsc_ring\.hpp' "the headers"
has 'usr/include/linenav/pipeline/map/navigator\.hpp' "the Navigator header"
has 'usr/lib/([a-z0-9_]+-linux-gnu/)?cmake/linenav/linenavConfig\.cmake' "the CMake package"
has 'usr/lib/([a-z0-9_]+-linux-gnu/)?cmake/linenav/linenavTargets\.cmake' "the CMake targets"
has 'etc/linenav/linenavd\.yaml' "the configuration"
has 'usr/lib/systemd/system/linenavd\.service' "the systemd unit"
has 'usr/share/man/man1/linenav\.1(\.gz)?' "linenav(1)"
has 'usr/share/man/man8/linenavd\.8(\.gz)?' "linenavd(8)"
has 'usr/share/man/man1/linenavctl\.1(\.gz)?' "linenavctl(1)"
for tool in linenav linenavd linenavctl; do
  has "usr/share/bash-completion/completions/$tool" "the bash completion of $tool"
done
has 'usr/share/doc/linenav/README\.md' "the README the unit's Documentation= names"
has 'usr/share/doc/linenav/copyright' "the licence where Debian looks for it"
# Whatever systemd/ installs (the unit, the sysusers.d, tmpfiles.d and udev files) is in the
# package under its own name, the sysusers.d and tmpfiles.d files as linenav.conf (the name
# those directories expect).
for f in "$source"/systemd/*; do
  name=$(basename "$f")
  case "$name" in
    CMakeLists.txt) continue ;;
    *.sysusers.conf) installed="sysusers\.d/${name%%.sysusers.conf}\.conf" ;;
    *.tmpfiles.conf) installed="tmpfiles\.d/${name%%.tmpfiles.conf}\.conf" ;;
    *) installed="$name" ;;
  esac
  grep -Eq "/$installed\$" "$work/contents.txt" || fail "systemd/$name is not in the package (as $installed)"
done
grep -q '^-rwxr-xr-x root/root ' <<< "$(grep -E ' \./usr/bin/linenav$' "$work/contents.txt")" \
  || fail "usr/bin/linenav is not an executable owned by root: $(grep -E ' \./usr/bin/linenav$' "$work/contents.txt")"
if grep -Eq ' \./(usr/local|home|tmp|work)/' "$work/contents.txt"; then
  fail "the package installs outside the system prefix: $(grep -E ' \./(usr/local|home|tmp|work)/' "$work/contents.txt" | head -3)"
fi

[ "$(dpkg-deb -f "$deb" Package)" = linenav ] || fail "Package is not linenav"
[ "$(dpkg-deb -f "$deb" Version)" = "$version" ] || fail "Version is $(dpkg-deb -f "$deb" Version), not $version"
depends=$(dpkg-deb -f "$deb" Depends)
for lib in libopencv libaravis libc6; do
  grep -q "$lib" <<< "$depends" || fail "Depends lacks $lib: $depends"
done
mkdir -p "$work/control"
dpkg-deb -e "$deb" "$work/control"
grep -qx /etc/linenav/linenavd.yaml "$work/control/conffiles" || fail "/etc/linenav/linenavd.yaml is not a conffile"
for script in postinst prerm postrm; do
  [ -x "$work/control/$script" ] || fail "no executable $script"
  sh -n "$work/control/$script" || fail "$script does not parse"
done
if grep -q 'systemctl \(enable\|start\|restart\)' <<< "$(grep -v '^[[:space:]]*#' "$work/control/postinst")"; then
  fail "postinst starts or enables linenavd: only an operator may"
fi

root="$work/root"
dpkg -x "$deb" "$root"
for tool in linenav linenavd linenavctl; do
  out=$("$root/usr/bin/$tool" --version) || fail "$tool --version exited non-zero"
  grep -Eq "^$tool ${version//./\\.} \(commit ([0-9a-f]{7,40}(-modified)?|unknown), " <<< "$out" \
    || fail "$tool --version: '$out'"
  echo "$out"
  if grep -Eq 'linenav|not found' <<< "$(ldd "$root/usr/bin/$tool")"; then
    fail "$tool loads a linenav library or misses one: $(ldd "$root/usr/bin/$tool" | grep -E 'linenav|not found')"
  fi
done
cmp -s "$root/etc/linenav/linenavd.yaml" "$source/conf/linenavd.yaml" || fail "the packaged configuration differs from conf/linenavd.yaml"
grep -q "is valid" <<< "$("$root/usr/bin/linenavd" --check --config "$root/etc/linenav/linenavd.yaml")" \
  || fail "the packaged daemon refuses the packaged configuration"
page=$(ls "$root"/usr/share/man/man1/linenav.1*)
case "$page" in
  *.gz) gzip -dc "$page" > "$work/linenav.1" ;;
  *) cp "$page" "$work/linenav.1" ;;
esac
grep -q '^\.TH "LINENAV" "1"' "$work/linenav.1" || fail "the packaged linenav(1) is not a man page"
bash -n "$root/usr/share/bash-completion/completions/linenav" || fail "the packaged completion does not parse"
echo "PASS: $(wc -l < "$work/contents.txt") entries, Depends: $depends"
