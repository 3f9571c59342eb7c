#!/usr/bin/env bash
# Checks deploy/99-articula.rules: with `udevadm verify` where udev has it
# (systemd 254 and later), and always with check_udev_rules.py, which knows
# udev's key and operator table and what Articula needs from the rules (see
# its header). Exit 77 (a ctest skip) only when neither can run.
#
#   check_udev_rules.sh RULES
set -euo pipefail

rules="${1:-}"
[ -f "$rules" ] || { echo "usage: check_udev_rules.sh RULES" >&2; exit 2; }
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
checked=0

if command -v udevadm >/dev/null 2>&1 && udevadm verify --help >/dev/null 2>&1; then
  # Group names are not resolved: the test machine need not have them.
  udevadm verify --resolve-names=never "$rules"
  echo "PASS: udevadm verify"
  checked=1
else
  echo "note: no udevadm verify here ($(command -v udevadm >/dev/null 2>&1 && udevadm --version || echo "udev not installed")); udev's own parser not run"
fi

if command -v python3 >/dev/null 2>&1; then
  python3 "$here/check_udev_rules.py" --self-test
  python3 "$here/check_udev_rules.py" "$rules"
  checked=1
else
  echo "note: no python3: check_udev_rules.py not run"
fi

if [ "$checked" -eq 0 ]; then
  echo "SKIP: neither udevadm verify nor python3 available; $rules was not checked"
  exit 77
fi
