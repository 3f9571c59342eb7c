#!/usr/bin/env bash
# The daemon half of `make demo`: articulad replays the demo's session of
# the virtual rig in a loop at its recorded 200 Hz, two subscribers save a
# few meshes (PLY) and depth pictures (PNG) from its stream, `articula ctl`
# asks for its status and records a second of it, and SIGTERM stops it; its
# exit code must be 0.
#
#   deploy/demo-daemon.sh BUILD_DIR OUT_DIR SESSION.mcap
set -euo pipefail
build=$1 out=$2 session=$3
daemon=$build/daemon/articulad cli=$build/clients/cli/articula
dir=$out/daemon
rm -rf "$dir"
mkdir -p "$dir/meshes" "$dir/depth"
run=$(mktemp -d)
trap 'rm -rf "$run"; [ -n "${pid:-}" ] && kill "$pid" 2>/dev/null || true' EXIT
pub=ipc://$run/pub ctl=ipc://$run/ctl

"$daemon" --source replay --replay "$session" --loop 1 --publish "$pub" --control "$ctl" \
  --wait-subscribers 2 --hwm 100 --log-interval 2 2>"$dir/articulad.log" &
pid=$!
"$cli" subscribe "$pub" --topic mesh --count 5 -o "$dir/meshes" >"$dir/mesh_subscriber.txt" &
mesh_sub=$!
"$cli" subscribe "$pub" --topic depth --count 5 -o "$dir/depth" --format png >"$dir/depth_subscriber.txt"
wait "$mesh_sub"
"$cli" ctl "$ctl" record start "$dir/recording.mcap" >/dev/null
sleep 1
"$cli" ctl "$ctl" record stop >"$dir/record.txt"
"$cli" ctl "$ctl" status --json >"$dir/status.json"
"$cli" ctl "$ctl" status
kill -TERM "$pid"
code=0
wait "$pid" || code=$?
pid=
if [ "$code" -ne 0 ]; then
  echo "demo-daemon: articulad exited with $code (log: $dir/articulad.log)" >&2
  exit 1
fi
echo "demo-daemon: articulad stopped cleanly (exit 0); $(cat "$dir/mesh_subscriber.txt")"
echo "demo-daemon: $(head -1 "$dir/record.txt")"
echo "demo-daemon: wrote $dir/meshes/*.ply, $dir/depth/*.png, recording.mcap, status.json, articulad.log"
