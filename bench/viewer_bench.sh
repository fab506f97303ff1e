#!/usr/bin/env bash
# The viewer's cost and latency (docs/BENCHMARKS.md, "Viewer"): on soda's office camera,
#  - `walk` at the viewer's render size and settings: frame rate without a window;
#  - the viewer under Xvfb, left still for 15 s, then F pressed 10 times 2 s apart (each press changes
#    what is rendered): its render frame rate (the UI's cost is the difference from walk), its display
#    frame rate, and the input-to-photon latency of each press (key event to the present of the first
#    frame rendered after it; the viewer measures it, --log).
# Usage: bench/viewer_bench.sh [SCENE_DIR]   (soda.json is generated there when missing)
set -euo pipefail
BIN=$(cd "$(dirname "$0")/.." && pwd)/build/candela
DIR=${1:-bench-scenes}
mkdir -p "$DIR"
[ -f "$DIR/soda.json" ] || "$BIN" generate building --preset soda -o "$DIR/soda.json" > /dev/null
T=$(mktemp -d)
trap 'kill $XPID 2>/dev/null || true; rm -rf "$T"' EXIT
# Window 960x640 at scale 0.5: frames of 480x320
"$BIN" walk "$DIR/soda.json" --camera office --frames 0:60 --resolution 480x320 --tile-size 16 --csv "$T/walk.csv" > /dev/null
for d in $(seq 91 120); do [ -e /tmp/.X11-unix/X$d ] || [ -e /tmp/.X$d-lock ] || { DNUM=$d; break; }; done
Xvfb :$DNUM -screen 0 1280x800x24 -nolisten tcp > /dev/null 2>&1 &
XPID=$!
export DISPLAY=:$DNUM XDG_RUNTIME_DIR=$T
sleep 1
"$BIN" view "$DIR/soda.json" --camera office --window 960x640 --resolution-scale 0.5 --log "$T/view.json" > /dev/null 2>&1 &
VPID=$!
W=$(timeout 60 xdotool search --sync --onlyvisible --name Candela | head -1)
sleep 15
xdotool mousemove --window "$W" 700 500 click 1
for i in $(seq 10); do sleep 2; xdotool key f; done
sleep 2
xdotool key Escape
wait $VPID
python3 - "$T/walk.csv" "$T/view.json" <<'PY'
import csv, json, sys, statistics as st
walk = [float(r["ms_total"]) for r in csv.DictReader(open(sys.argv[1]))][10:]
v = json.load(open(sys.argv[2]))
render = v["render_ms"][10:]
display = v["display_ms"][30:]
lat = sorted(v["latency_ms"])
q = lambda xs, p: sorted(xs)[min(len(xs) - 1, int(p * (len(xs) - 1) + 0.5))]
print("| measure | walk (no window) | viewer | ratio |\n|---|---|---|---|")
print(f"| render frame time median, ms | {st.median(walk):.0f} | {st.median(render):.0f} | {st.median(render) / st.median(walk):.2f} |")
print(f"| render fps median | {1000 / st.median(walk):.2f} | {1000 / st.median(render):.2f} | |")
print(f"| display fps median (UI loop) | | {1000 / st.median(display):.0f} | |")
print(f"\ninput-to-photon latency over {len(lat)} presses of F: median {st.median(lat):.0f} ms, "
      f"95th percentile {q(lat, 0.95):.0f} ms, max {lat[-1]:.0f} ms (render frame median {st.median(render):.0f} ms)")
PY
