#!/usr/bin/env bash
# Installs articulad as a systemd service on a capture rig (docs/SERVICE.md):
# the built binaries, the default config (an existing one is kept), the unit,
# the udev rules (an existing, edited copy is kept), the `articula` system
# account, then reloads systemd and udev. Safe to run again after a rebuild:
# it replaces binaries, unit and docs, keeps site files, creates nothing twice.
#
#   sudo deploy/install-service.sh [--prefix DIR] [--build-dir DIR]
#   DESTDIR=/tmp/stage deploy/install-service.sh ...   (no root needed)
#
# --prefix     where bin/ and share/doc/ go (default /usr/local); the unit's
#              ExecStart follows it. /etc paths do not move.
# --build-dir  the CMake build tree (default: build/ beside deploy/).
# DESTDIR      stage everything below this directory instead of /, as for
#              packaging: no account is created, systemd and udev are left
#              alone.
# It does not enable or start the service; it says how.
set -euo pipefail

say() { echo "install-service: $*"; }
die() {
  echo "install-service: $*" >&2
  exit 1
}

source_dir="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
prefix=/usr/local
build_dir="$source_dir/build"
while [ $# -gt 0 ]; do
  case "$1" in
    --prefix)
      [ $# -ge 2 ] || die "--prefix needs a directory"
      prefix="$2"
      shift 2
      ;;
    --build-dir)
      [ $# -ge 2 ] || die "--build-dir needs a directory"
      build_dir="$2"
      shift 2
      ;;
    -h | --help)
      sed -n '2,18s/^# \{0,1\}//p' "${BASH_SOURCE[0]}"
      exit 0
      ;;
    *) die "unknown argument '$1' (see --help)" ;;
  esac
done
# The prefix goes into the unit's ExecStart, so it must be a plain absolute path.
[[ "$prefix" =~ ^/[A-Za-z0-9._/+-]*$ ]] || die "--prefix must be an absolute path of plain characters, got '$prefix'"
prefix="${prefix%/}"
[ -n "$prefix" ] || die "--prefix / is not supported (binaries would go to /bin)"
destdir="${DESTDIR:-}"
destdir="${destdir%/}"

if [ -z "$destdir" ] && [ "$(id -u)" -ne 0 ]; then
  die "must run as root to install into the system (sudo $0 ...); to stage into a directory instead, set DESTDIR"
fi

daemon_bin="$build_dir/daemon/articulad"
cli_bin="$build_dir/clients/cli/articula"
for b in "$daemon_bin" "$cli_bin"; do
  [ -x "$b" ] || die "no built $b; build first: cmake --build $build_dir --target articulad articula"
done

# put MODE SRC DST: installs SRC as DST (parent directories made), saying whether anything changed.
put() {
  local mode="$1" src="$2" dst="$3"
  if [ -f "$dst" ] && cmp -s "$src" "$dst"; then
    chmod "$mode" "$dst"
    say "up to date: $dst"
  else
    install -D -m "$mode" "$src" "$dst"
    say "installed: $dst"
  fi
}
# keep_or_put MODE SRC DST: like put, but a DST that exists is the site's and stays.
keep_or_put() {
  local mode="$1" src="$2" dst="$3"
  if [ -e "$dst" ]; then
    if cmp -s "$src" "$dst"; then
      say "up to date: $dst"
    else
      say "kept: $dst differs from $src (site files are never overwritten; compare and merge by hand)"
    fi
  else
    install -D -m "$mode" "$src" "$dst"
    say "installed: $dst"
  fi
}

work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT

# Binaries and documentation, below the prefix.
put 0755 "$daemon_bin" "$destdir$prefix/bin/articulad"
put 0755 "$cli_bin" "$destdir$prefix/bin/articula"
put 0644 "$source_dir/docs/SERVICE.md" "$destdir$prefix/share/doc/articula/SERVICE.md"

# Site files: the config and the udev rules carry local choices (rig ID,
# endpoints, the devices' USB IDs) and are never overwritten.
keep_or_put 0644 "$source_dir/deploy/articulad.yaml" "$destdir/etc/articula/articulad.yaml"
keep_or_put 0644 "$source_dir/deploy/99-articula.rules" "$destdir/etc/udev/rules.d/99-articula.rules"

# The unit, with its /usr/local paths moved to the prefix. Local changes go in
# drop-ins (systemctl edit articulad), so it is replaced.
sed "s#/usr/local/#$prefix/#g" "$source_dir/deploy/articulad.service" >"$work/articulad.service"
put 0644 "$work/articulad.service" "$destdir/etc/systemd/system/articulad.service"

if [ -n "$destdir" ]; then
  say "staged below $destdir; not done there: the articula account, systemctl daemon-reload, udevadm reload"
  exit 0
fi

# The account the unit runs as: no login, no home of its own (its state is
# /var/lib/articula, made by systemd), in the device groups of the udev rules.
for g in video plugdev; do
  if ! getent group "$g" >/dev/null; then
    groupadd --system "$g"
    say "created group $g"
  fi
done
if getent passwd articula >/dev/null; then
  usermod --append --groups video,plugdev articula
  say "user articula exists (groups video, plugdev ensured)"
else
  useradd --system --user-group --groups video,plugdev --home-dir /var/lib/articula --no-create-home \
    --shell /usr/sbin/nologin --comment "Articula capture daemon" articula
  say "created system user articula"
fi

if command -v systemctl >/dev/null 2>&1 && [ -d /run/systemd/system ]; then
  systemctl daemon-reload
  say "systemd reloaded"
  if systemctl is-active --quiet articulad; then
    say "articulad is running the old binary: systemctl restart articulad"
  else
    say "to start it now and at boot: systemctl enable --now articulad"
  fi
else
  say "systemd is not running here: no daemon-reload"
fi
if command -v udevadm >/dev/null 2>&1 && [ -d /run/udev ]; then
  udevadm control --reload
  # Apply the rules to devices already plugged in.
  udevadm trigger --action=change --subsystem-match=video4linux --subsystem-match=usb
  say "udev rules reloaded"
else
  say "udev is not running here: no rules reload"
fi
