#!/usr/bin/env bash
# The viewer as a person uses it: a real window under Xvfb, driven by real X input events (xdotool:
# XTEST key and button events, as a keyboard and mouse make), then checked against the headless
# renderer. Every step waits for an event (the first frame said on stdout, a screenshot's JSON
# written, the process gone), never for a fixed time; the one timed input is W held for half a second,
# which is what walking is.
#   1. click into the window (focus), point at the corridor's first ceiling light, press L (light
#      off), K (screenshot 0: the start pose)
#   2. hold W (walk forward), drag with the left button (turn), K (screenshot 1)
#   3. press F (filter off), K (screenshot 2), then Escape (the window closes, exit 0)
# Checks: the light is off from screenshot 0 on; screenshot 1's eye moved forward along screenshot 0's
# view direction and its direction turned; screenshot 2 has the filter off and screenshot 1's pose;
# screenshot 2 equals `candela render --view` of its JSON bit for bit; screenshots 1 and 2 differ (the
# filter changed what the viewer rendered, not just a flag), and the headless render of screenshot 2's
# view with the filter on is screenshot 1, bit for bit; with the light back on the same view is
# brighter where that light shone; without a display, or with an unknown --camera, the viewer says so in
# one line, exit 2.
# Usage: test_viewer.sh CANDELA_BINARY
set -euo pipefail
BIN=$1
fail() { echo "FAIL: $*" >&2; exit 1; }
for tool in Xvfb xdotool python3; do command -v $tool > /dev/null || fail "$tool is not installed (scripts/setup.sh installs it)"; done
T=$(mktemp -d)
trap 'kill $VPID $XPID 2>/dev/null || true; rm -rf "$T"' EXIT
VPID="" XPID=""

# wait_for SECONDS COMMAND...: polls COMMAND until it succeeds; fails early when the viewer has ended
wait_for() {
  local tries=$(( $1 * 10 )); shift
  for _ in $(seq "$tries"); do
    "$@" && return 0
    [ -z "$VPID" ] || kill -0 "$VPID" 2>/dev/null || { "$@"; return; }
    sleep 0.1
  done
  return 1
}
# shot N: K, then wait for shot-000N.json (written last, atomically: the screenshot is complete)
shot() {
  xdotool key k
  wait_for 120 test -f "$T/shot-000$1.json" || fail "no screenshot $1: $(cat "$T/view.err")"
}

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
wait_for 10 xdotool getmouselocation > /dev/null 2>&1 || fail "Xvfb did not start: $(cat "$T/xvfb.log")"

# An unknown camera: one line naming it, exit 2 (the window opens, then the viewer stops)
set +e
timeout 60 "$BIN" view builtin:default --camera nosuch --window 320x240 > "$T/nocam.out" 2> "$T/nocam.err"
code=$?
set -e
[ "$code" = 2 ] || fail "unknown camera: exit $code, expected 2: $(cat "$T/nocam.err")"
[ "$(wc -l < "$T/nocam.err")" = 1 ] && grep -q "no camera named 'nosuch'" "$T/nocam.err" || fail "unknown camera: $(cat "$T/nocam.err")"

"$BIN" view builtin:default --camera corridor --window 800x600 --resolution-scale 0.5 --screenshot-dir "$T" \
  --threads 2 > "$T/view.out" 2> "$T/view.err" &
VPID=$!
timeout 60 xdotool search --sync --name Candela > /dev/null || fail "no window appeared: $(cat "$T/view.err")"
wait_for 60 grep -q "first frame shown" "$T/view.out" || fail "no frame shown: $(cat "$T/view.err")"
# The window as it is once a frame is shown (SDL may replace the first window it made while it sets up
# its renderer: an id taken before that can be gone)
W=$(xdotool search --name Candela | head -1) || fail "no window after the first frame: $(cat "$T/view.err")"
xdotool mousemove --window "$W" 600 300 click 1   # focus
xdotool mousemove --window "$W" 400 150 key l     # the light under the cursor off
shot 0
xdotool keydown w && sleep 0.5 && xdotool keyup w   # walk: the hold is the input
xdotool mousemove --window "$W" 600 300 mousedown 1 mousemove_relative -- 40 0 mouseup 1   # turn
shot 1
xdotool key f   # filter off
shot 2
xdotool key Escape
wait_for 10 bash -c "! kill -0 $VPID 2>/dev/null" || fail "the window did not close on Escape"
wait $VPID || fail "viewer exit code $?: $(cat "$T/view.err")"
VPID=""

python3 - "$T" <<'PY' || fail "screenshot JSON"
import json, math, sys
d = sys.argv[1]
v = [json.load(open(f"{d}/shot-000{i}.json")) for i in range(3)]
for s in v:
    assert s["integrator"] == "igi", s["integrator"]
    assert len(s["lights_off"]) == 1 and s["lights_off"] == v[0]["lights_off"], s["lights_off"]
assert v[0]["igi"]["filter"] is True and v[1]["igi"]["filter"] is True, "F was not pressed yet"
assert v[2]["igi"]["filter"] is False, "F did not switch the filter off"
def sub(a, b): return [x - y for x, y in zip(a, b)]
def unit(a):
    n = math.sqrt(sum(x * x for x in a)); return [x / n for x in a]
def dot(a, b): return sum(x * y for x, y in zip(a, b))
p0, p1, p2 = (s["pose"] for s in v)
f0, f1 = unit(sub(p0["target"], p0["eye"])), unit(sub(p1["target"], p1["eye"]))
step = sub(p1["eye"], p0["eye"])
dist = math.sqrt(dot(step, step))
assert dist > 0.1, f"W did not move the eye ({dist:.3f} m)"
assert dot(unit(step), f0) > 0.9, f"the eye did not move forward ({dot(unit(step), f0):.3f})"
turn = math.acos(max(-1.0, min(1.0, dot(f0, f1))))
assert turn > 0.05, f"the drag did not turn the view ({turn:.3f} rad)"
assert p2 == p1, "the pose changed between screenshots 1 and 2"
print(f"light off: {v[0]['lights_off'][0]}; walked {dist:.2f} m, turned {turn:.3f} rad")
PY
# The screenshot is the headless frame of its view, bit for bit (for screenshot 1, below)
same() { "$BIN" compare "$1" "$2" > "$T/cmp.txt" && grep -q "^rmse 0$" "$T/cmp.txt" && grep -q "^max_abs_error 0$" "$T/cmp.txt"; }
"$BIN" render --view "$T/shot-0002.json" -o "$T/headless2.exr" -o "$T/headless2.pfm" > /dev/null
same "$T/shot-0002.exr" "$T/headless2.exr" || fail "screenshot 2 differs from the headless frame: $(cat "$T/cmp.txt")"
# The filter changed the picture: screenshots 1 and 2 (same pose) differ, and screenshot 2's view with
# the filter on is screenshot 1
same "$T/shot-0001.exr" "$T/shot-0002.exr" && fail "the filter off changed nothing in the viewer's picture"
python3 - "$T/shot-0002.json" "$T/filter-on.json" <<'PY'
import json, sys
v = json.load(open(sys.argv[1])); v["igi"]["filter"] = True; json.dump(v, open(sys.argv[2], "w"))
PY
"$BIN" render --view "$T/filter-on.json" -o "$T/filter-on.exr" > /dev/null
same "$T/filter-on.exr" "$T/shot-0001.exr" || fail "screenshot 2 with the filter on is not screenshot 1: $(cat "$T/cmp.txt")"
# The light switched off is dark: the same view with it on is brighter
python3 - "$T/shot-0002.json" "$T/on.json" <<'PY'
import json, sys
v = json.load(open(sys.argv[1])); v["lights_off"] = []; json.dump(v, open(sys.argv[2], "w"))
PY
"$BIN" render --view "$T/on.json" -o "$T/on.pfm" > /dev/null
python3 - "$T/headless2.pfm" "$T/on.pfm" <<'PY' || fail "the light switched off is not dark"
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
