#!/usr/bin/env bash
# Checks deploy/articulad.service with systemd's own parser (systemd-analyze),
# on a machine where articulad need not be installed. Exit 77 (a ctest skip)
# when systemd-analyze is absent.
#
#   check_unit.sh verify UNIT     every line parses, with nothing to say
#   check_unit.sh security UNIT   exposure score at most 2.5 (of 10)
#
# verify: `systemd-analyze verify` prints a warning and still exits 0 for a
# mistyped key, a bad value or an unknown device class, so any output at all
# fails the test. It also insists the ExecStart binary exists; the check runs
# on a copy whose ExecStart program is /bin/true (arguments kept), and then on
# the unit itself, of which it may only say that /usr/local/bin/articulad is
# missing (when it is).
#
# security: the offline score (systemd 250 or later) over the hardening
# settings, so that dropping one of them fails here rather than unnoticed.
set -euo pipefail

mode="${1:-}"
unit="${2:-}"
[ -f "$unit" ] || { echo "usage: check_unit.sh verify|security UNIT" >&2; exit 2; }
if ! command -v systemd-analyze >/dev/null 2>&1; then
  echo "SKIP: systemd-analyze is not installed (Debian package systemd); the unit was not checked"
  exit 77
fi

work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
name="$(basename "$unit")"
# The copy keeps the unit's name: verify derives the unit type from it.
exec_start="$(sed -n 's/^ExecStart=\([^ ]*\).*/\1/p' "$unit")"
[ -n "$exec_start" ] || { echo "FAIL: $unit has no ExecStart=" >&2; exit 1; }
sed "s#^ExecStart=$exec_start#ExecStart=/bin/true#" "$unit" >"$work/$name"

case "$mode" in
  verify)
    status=0
    output="$(systemd-analyze verify "$work/$name" 2>&1)" || status=$?
    if [ "$status" -ne 0 ] || [ -n "$output" ]; then
      echo "FAIL: systemd-analyze verify (exit $status) on $unit with ExecStart=/bin/true:" >&2
      echo "$output" >&2
      exit 1
    fi
    status=0
    output="$(systemd-analyze verify "$unit" 2>&1)" || status=$?
    missing="$name: Command $exec_start is not executable: No such file or directory"
    if [ -n "$output" ] && [ "$output" != "$missing" ]; then
      echo "FAIL: systemd-analyze verify on $unit says more than that $exec_start is missing:" >&2
      echo "$output" >&2
      exit 1
    fi
    echo "PASS: systemd-analyze verify: $unit is clean$([ -n "$output" ] && echo " (but for $exec_start, not installed here)")"
    ;;
  security)
    if ! systemd-analyze security --help 2>/dev/null | grep -q -- '--offline'; then
      echo "SKIP: systemd-analyze $(systemd-analyze --version | head -1) has no security --offline (systemd 250+)"
      exit 77
    fi
    status=0
    output="$(systemd-analyze security --offline=yes --threshold=25 "$work/$name" 2>&1)" || status=$?
    score="$(echo "$output" | grep 'Overall exposure level' || true)"
    if [ "$status" -ne 0 ]; then
      echo "$output" >&2
      echo "FAIL: above the 2.5 threshold: ${score:-no score printed}" >&2
      exit 1
    fi
    echo "PASS: $score"
    ;;
  *)
    echo "usage: check_unit.sh verify|security UNIT" >&2
    exit 2
    ;;
esac
