#!/usr/bin/env bash
# deploy/install-service.sh staged into temporary directories with DESTDIR,
# from a stand-in build tree (two small scripts as the binaries, so the test
# needs no build of the daemon): every file lands where the unit and the docs
# say, with its mode; a second run replaces binaries but keeps an edited
# config and edited udev rules; --prefix moves the binaries and the unit's
# ExecStart with them; no account is created. Without DESTDIR the script
# refuses a user that is not root (checked as nobody when the test runs as
# root) and a build tree without binaries.
#
#   install_service_test.sh SOURCE_DIR
set -euo pipefail

source_dir="$(cd "${1:?usage: install_service_test.sh SOURCE_DIR}" && pwd)"
script="$source_dir/deploy/install-service.sh"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
chmod 0755 "$work"  # nobody must reach the script copy below
failures=0

fail() {
  echo "FAIL: $*" >&2
  failures=$((failures + 1))
}
# same FILE EXPECTED MODE: FILE exists, equals EXPECTED, has MODE.
same() {
  if [ ! -f "$1" ]; then
    fail "missing $1"
  elif ! cmp -s "$1" "$2"; then
    fail "$1 differs from $2"
  elif [ "$(stat -c %a "$1")" != "$3" ]; then
    fail "$1 has mode $(stat -c %a "$1"), expected $3"
  fi
}

build="$work/build"
mkdir -p "$build/daemon" "$build/clients/cli"
printf '#!/bin/sh\necho articulad v1\n' >"$build/daemon/articulad"
printf '#!/bin/sh\necho articula v1\n' >"$build/clients/cli/articula"
chmod 0755 "$build/daemon/articulad" "$build/clients/cli/articula"
had_user=0
getent passwd articula >/dev/null && had_user=1

# First run, default prefix.
root="$work/root"
DESTDIR="$root" "$script" --build-dir "$build" >"$work/run1.log" || { cat "$work/run1.log"; fail "first run failed"; }
same "$root/usr/local/bin/articulad" "$build/daemon/articulad" 755
same "$root/usr/local/bin/articula" "$build/clients/cli/articula" 755
same "$root/usr/local/share/doc/articula/SERVICE.md" "$source_dir/docs/SERVICE.md" 644
same "$root/etc/articula/articulad.yaml" "$source_dir/deploy/articulad.yaml" 644
same "$root/etc/systemd/system/articulad.service" "$source_dir/deploy/articulad.service" 644
same "$root/etc/udev/rules.d/99-articula.rules" "$source_dir/deploy/99-articula.rules" 644
files="$(cd "$root" && find . -type f | LC_ALL=C sort | tr '\n' ' ')"
expected="./etc/articula/articulad.yaml ./etc/systemd/system/articulad.service ./etc/udev/rules.d/99-articula.rules "
expected+="./usr/local/bin/articula ./usr/local/bin/articulad ./usr/local/share/doc/articula/SERVICE.md "
[ "$files" = "$expected" ] || fail "files staged: $files; expected: $expected"
grep -q "not done there: the articula account" "$work/run1.log" || fail "run 1 does not say what it skipped"

# Second run after a rebuild and local edits: binaries replaced, site files kept.
printf '#!/bin/sh\necho articulad v2\n' >"$build/daemon/articulad"
echo "rig_id: \"rig-7\"  # local edit" >>"$root/etc/articula/articulad.yaml"
cp "$root/etc/articula/articulad.yaml" "$work/edited.yaml"
sed 's/=="XXXX"/=="1d6b"/g' "$source_dir/deploy/99-articula.rules" >"$root/etc/udev/rules.d/99-articula.rules"
cp "$root/etc/udev/rules.d/99-articula.rules" "$work/edited.rules"
DESTDIR="$root" "$script" --build-dir "$build" >"$work/run2.log" || { cat "$work/run2.log"; fail "second run failed"; }
same "$root/usr/local/bin/articulad" "$build/daemon/articulad" 755
same "$root/etc/articula/articulad.yaml" "$work/edited.yaml" 644
same "$root/etc/udev/rules.d/99-articula.rules" "$work/edited.rules" 644
grep -q "kept: $root/etc/articula/articulad.yaml" "$work/run2.log" || fail "run 2 does not report the kept config"
grep -q "up to date: $root/usr/local/bin/articula$" "$work/run2.log" || fail "run 2 does not report articula unchanged"

# Another prefix: binaries and docs move, and so does the unit's ExecStart;
# apart from those paths the unit is the shipped one.
root2="$work/root2"
DESTDIR="$root2/" "$script" --build-dir "$build" --prefix /opt/articula/ >"$work/run3.log" ||
  { cat "$work/run3.log"; fail "--prefix run failed"; }
same "$root2/opt/articula/bin/articulad" "$build/daemon/articulad" 755
unit2="$root2/etc/systemd/system/articulad.service"
grep -qx 'ExecStart=/opt/articula/bin/articulad --config /etc/articula/articulad.yaml' "$unit2" ||
  fail "ExecStart in $unit2: $(grep '^ExecStart=' "$unit2" || echo none)"
grep -q '/usr/local' "$unit2" && fail "$unit2 still names /usr/local"
sed 's#/opt/articula/#/usr/local/#g' "$unit2" | cmp -s - "$source_dir/deploy/articulad.service" ||
  fail "$unit2 differs from the shipped unit in more than the prefix"
[ -e "$root2/usr/local" ] && fail "--prefix run still wrote below /usr/local"

# Refusals. A bad prefix and a build tree without binaries, staged (never the system).
if DESTDIR="$work/root3" "$script" --build-dir "$build" --prefix 'opt/x' >"$work/run4.log" 2>&1; then
  fail "a relative --prefix was accepted"
fi
if DESTDIR="$work/root3" "$script" --build-dir "$work/no-build" >"$work/run5.log" 2>&1; then
  fail "a build tree without binaries was accepted"
fi
grep -q "build first" "$work/run5.log" || fail "no 'build first' hint: $(cat "$work/run5.log")"
[ -e "$work/root3" ] && fail "a refused run left files in $work/root3"

# Without DESTDIR and without root: refused before anything is touched. As
# root this runs as nobody through setpriv, on a copy of the script in the
# (world-readable) work directory, as the source tree may not be readable by
# nobody; it is skipped without setpriv: the test never runs the script as
# root outside DESTDIR.
mkdir -p "$work/deploy"
cp "$script" "$work/deploy/install-service.sh"
chmod -R a+rX "$work/deploy" "$build"
as_user=()
if [ "$(id -u)" -eq 0 ]; then
  command -v setpriv >/dev/null 2>&1 && as_user=(setpriv --reuid=65534 --regid=65534 --clear-groups)
fi
if [ "$(id -u)" -ne 0 ] || [ ${#as_user[@]} -gt 0 ]; then
  if refused="$(env -u DESTDIR "${as_user[@]}" "$work/deploy/install-service.sh" --build-dir "$build" 2>&1)"; then
    fail "ran without root and without DESTDIR"
  fi
  echo "$refused" | grep -q "must run as root" || fail "refusal without root is unclear: $refused"
else
  echo "note: root and no setpriv: the refusal without root is not checked"
fi

# No account is made when staging.
if [ "$had_user" -eq 0 ] && getent passwd articula >/dev/null; then
  fail "a staged install created the articula user"
fi

if [ "$failures" -ne 0 ]; then
  echo "install_service_test: $failures failures" >&2
  exit 1
fi
echo "PASS: install-service.sh staged, re-run, --prefix and refusals as expected"
