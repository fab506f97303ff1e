#!/usr/bin/env bash
# The viewer on three ranks (mpirun --oversubscribe, docs/DISTRIBUTED.md), used as a person uses it: a
# real window under Xvfb on rank 0, real X input events (xdotool), the other ranks rendering its tiles.
#   1. click into the window, point at the corridor's first ceiling light, press L (light off), walk (W)
#   2. press K (screenshot of the IGI frame), M (progressive path tracing), wait, K again, Escape
# Checks: exit 0; both screenshots equal `candela render --view` of their JSON in ONE process, bit for
# bit (the distributed frames and path passes are the single-process ones); the window itself is
# grabbed to $SHOT (default /tmp/candela-viewer-mpi.png) for a person to look at.
# Usage: test_viewer_mpi.sh CANDELA_BINARY
set -euo pipefail
BIN=$1
SHOT=${SHOT:-/tmp/candela-viewer-mpi.png}
fail() { echo "FAIL: $*" >&2; exit 1; }
for tool in Xvfb xdotool python3 mpirun ffmpeg; do command -v $tool > /dev/null || fail "$tool is not installed (scripts/setup.sh installs it)"; done
T=$(mktemp -d)
trap 'kill $VPID $XPID 2>/dev/null || true; rm -rf "$T"' EXIT
VPID="" XPID=""
for d in $(seq 121 150); do [ -e /tmp/.X11-unix/X$d ] || [ -e /tmp/.X$d-lock ] || { DNUM=$d; break; }; done
Xvfb :$DNUM -screen 0 1280x800x24 -nolisten tcp > "$T/xvfb.log" 2>&1 &
XPID=$!
export DISPLAY=:$DNUM XDG_RUNTIME_DIR=$T OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
for i in $(seq 50); do xdotool getmouselocation > /dev/null 2>&1 && break; sleep 0.1; done

timeout 240 mpirun --oversubscribe --bind-to none --mca btl_vader_single_copy_mechanism none -n 3 "$BIN" view builtin:default \
  --camera corridor --window 800x600 --resolution-scale 0.5 --screenshot-dir "$T" --threads 1 \
  > "$T/view.out" 2> "$T/view.err" &
VPID=$!
timeout 90 xdotool search --sync --name Candela > /dev/null || fail "no window appeared: $(cat "$T/view.err")"
for i in $(seq 900); do grep -q "first frame shown" "$T/view.out" && break; sleep 0.1; done
grep -q "first frame shown" "$T/view.out" || fail "no frame shown: $(cat "$T/view.err")"
# The window as it is once a frame is shown (SDL may replace the first window it made)
W=$(xdotool search --name Candela | head -1) || fail "no window after the first frame: $(cat "$T/view.err")"
xdotool mousemove --window "$W" 600 300 click 1
sleep 0.3
xdotool mousemove --window "$W" 400 150 && sleep 0.2 && xdotool key l
sleep 1
xdotool keydown w && sleep 0.5 && xdotool keyup w
sleep 1
xdotool key k
for i in $(seq 120); do [ -f "$T/shot-0000.json" ] && break; sleep 0.5; done
[ -f "$T/shot-0000.json" ] || fail "no IGI screenshot: $(cat "$T/view.err")"
xdotool key m
sleep 4
ffmpeg -loglevel error -y -f x11grab -video_size 1280x800 -i ":$DNUM" -frames:v 1 "$SHOT" || fail "cannot grab the screen"
xdotool key k
for i in $(seq 120); do [ -f "$T/shot-0001.json" ] && break; sleep 0.5; done
[ -f "$T/shot-0001.json" ] || fail "no path-tracing screenshot: $(cat "$T/view.err")"
sleep 0.5
xdotool key Escape
for i in $(seq 200); do kill -0 $VPID 2>/dev/null || break; sleep 0.1; done
kill -0 $VPID 2>/dev/null && fail "the viewer did not end on Escape"
wait $VPID || fail "viewer exit code $?: $(cat "$T/view.err")"
VPID=""
python3 - "$T/shot-0000.json" "$T/shot-0001.json" <<'PY' || fail "screenshot JSON"
import json, sys
a, b = json.load(open(sys.argv[1])), json.load(open(sys.argv[2]))
assert a["integrator"] == "igi" and len(a["lights_off"]) == 1, a
assert b["integrator"] == "path" and b["spp"] > 0 and b["lights_off"] == a["lights_off"], b
print("light off:", a["lights_off"][0], "path-tracing samples:", b["spp"])
PY
for s in shot-0000 shot-0001; do
  "$BIN" render --view "$T/$s.json" -o "$T/$s-single.exr" > /dev/null
  "$BIN" compare "$T/$s.exr" "$T/$s-single.exr" > "$T/cmp.txt"
  grep -q "^rmse 0$" "$T/cmp.txt" && grep -q "^max_abs_error 0$" "$T/cmp.txt" || fail "$s differs from one process's render: $(cat "$T/cmp.txt")"
done
echo "distributed viewer test: 1 passed, 0 failed (window grabbed to $SHOT)"
