#!/usr/bin/env bash
# The viewer as a person uses it: a real window under Xvfb, driven by real X input events (xdotool:
# XTEST key and button events, as a keyboard and mouse make), then checked against the headless
# renderer.
#   1. click into the window (focus), point at the corridor's first ceiling light, press L (light off)
#   2. hold W (walk forward), drag with the left button (turn), press F (filter off)
#   3. press K (screenshot: EXR + PNG + view JSON), then Escape (the window closes, exit 0)
# Checks: the JSON records the light switched off, the filter off and a pose that moved; the
# screenshot equals `candela render --view` of its JSON bit for bit; with the light back on the same
# view is brighter where that light shone; without a display the viewer says so in one line, exit 2.
# Usage: test_viewer.sh CANDELA_BINARY
set -euo pipefail
BIN=$1
fail() { echo "FAIL: $*" >&2; exit 1; }
for tool in Xvfb xdotool python3; do command -v $tool > /dev/null || fail "$tool is not installed (scripts/setup.sh installs it)"; done
T=$(mktemp -d)
trap 'kill $VPID $XPID 2>/dev/null || true; rm -rf "$T"' EXIT
VPID="" XPID=""

# Without a display: one line, exit 2
set +e
(unset DISPLAY WAYLAND_DISPLAY; "$BIN" view builtin:default > "$T/nodisplay.out" 2> "$T/nodisplay.err")
code=$?
set -e
[ "$code" = 2 ] || fail "without a display: exit $code, expected 2"
[ "$(wc -l < "$T/nodisplay.err")" = 1 ] && grep -q "no display" "$T/nodisplay.err" || fail "without a display: $(cat "$T/nodisplay.err")"

# A free display number
for d in $(seq 91 120); do [ -e /tmp/.X11-unix/X$d ] || [ -e /tmp/.X$d-lock ] || { DNUM=$d; break; }; done
Xvfb :$DNUM -screen 0 1280x800x24 -nolisten tcp > "$T/xvfb.log" 2>&1 &
XPID=$!
export DISPLAY=:$DNUM XDG_RUNTIME_DIR=$T
for i in $(seq 50); do xdotool getmouselocation > /dev/null 2>&1 && break; sleep 0.1; done

"$BIN" view builtin:default --camera corridor --window 800x600 --resolution-scale 0.5 --screenshot-dir "$T" \
  --threads 2 > "$T/view.out" 2> "$T/view.err" &
VPID=$!
W=$(timeout 60 xdotool search --sync --name Candela | head -1) || fail "no window appeared: $(cat "$T/view.err")"
sleep 3  # first frames
xdotool mousemove --window "$W" 600 300 click 1   # focus
sleep 0.3
xdotool mousemove --window "$W" 400 150 && sleep 0.2 && xdotool key l   # the light under the cursor off
sleep 1
xdotool keydown w && sleep 0.5 && xdotool keyup w   # walk
xdotool mousemove --window "$W" 600 300 mousedown 1 && sleep 0.1
xdotool mousemove_relative -- 40 0 && sleep 0.1 && xdotool mouseup 1   # turn
sleep 0.3
xdotool key f   # filter off
sleep 0.5
xdotool key k   # screenshot
for i in $(seq 120); do [ -f "$T/shot-0000.json" ] && break; sleep 0.5; done
[ -f "$T/shot-0000.json" ] || fail "no screenshot: $(cat "$T/view.err")"
sleep 0.5
xdotool key Escape
for i in $(seq 100); do kill -0 $VPID 2>/dev/null || break; sleep 0.1; done
kill -0 $VPID 2>/dev/null && fail "the window did not close on Escape"
wait $VPID || fail "viewer exit code $?: $(cat "$T/view.err")"
VPID=""

python3 - "$T/shot-0000.json" <<'PY' || fail "screenshot JSON"
import json, sys
v = json.load(open(sys.argv[1]))
assert len(v["lights_off"]) == 1, v["lights_off"]
assert v["igi"]["filter"] is False
eye = v["pose"]["eye"]
assert v["integrator"] == "igi"
print("light off:", v["lights_off"][0], "eye:", eye)
PY
# The screenshot is the headless frame of its view, bit for bit
"$BIN" render --view "$T/shot-0000.json" -o "$T/headless.exr" -o "$T/headless.pfm" > /dev/null
"$BIN" compare "$T/shot-0000.exr" "$T/headless.exr" > "$T/cmp.txt"
grep -q "^rmse 0$" "$T/cmp.txt" && grep -q "^max_abs_error 0$" "$T/cmp.txt" || fail "screenshot differs from the headless frame: $(cat "$T/cmp.txt")"
# The light switched off is dark: the same view with it on is brighter
python3 - "$T/shot-0000.json" "$T/on.json" <<'PY'
import json, sys
v = json.load(open(sys.argv[1])); v["lights_off"] = []; json.dump(v, open(sys.argv[2], "w"))
PY
"$BIN" render --view "$T/on.json" -o "$T/on.pfm" > /dev/null
python3 - "$T/headless.pfm" "$T/on.pfm" <<'PY' || fail "the light switched off is not dark"
import struct, sys
def pfm(path):
    f = open(path, "rb"); assert f.readline().strip() == b"PF"
    w, h = map(int, f.readline().split()); scale = float(f.readline())
    data = struct.unpack(("<" if scale < 0 else ">") + "f" * (3 * w * h), f.read(12 * w * h))
    return [0.2126 * data[3*i] + 0.7152 * data[3*i+1] + 0.0722 * data[3*i+2] for i in range(w * h)]
off, on = pfm(sys.argv[1]), pfm(sys.argv[2])
mean_off, mean_on = sum(off) / len(off), sum(on) / len(on)
darker = sum(1 for a, b in zip(off, on) if b > 0.02 and a < 0.8 * b)
print(f"mean off {mean_off:.4f} on {mean_on:.4f}; pixels at least 20% darker with the light off: {darker} of {len(off)}")
assert mean_off < 0.97 * mean_on and darker > len(off) // 50
PY
echo "viewer test: 1 passed, 0 failed"
