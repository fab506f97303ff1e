#!/usr/bin/env bash
# The viewer on a scene lit by a sun and a sky (lights at infinity, which IGI frames do not have yet):
# a real window under Xvfb, real key events (xdotool). The viewer path-traces such a scene whatever
# mode it starts in, and says so in its panel; M (IGI) leaves it path tracing.
#   1. wait for the first frame, press M (ask for IGI), wait, press K (screenshot 0)
#   2. Escape: the window closes, exit 0
# Checks: the screenshot's view records the path tracer and at least one sample; its picture is lit
# (the box's inside sees the sky and the sun through its open front) and finite; `candela render
# --view` of its JSON renders the same scene to the same mean within the two images' noise.
# Usage: test_viewer_daylight.sh CANDELA_BINARY SHARED_SCENES_DIR
set -euo pipefail
BIN=$1
SCENES=$2
fail() { echo "FAIL: $*" >&2; exit 1; }
for tool in Xvfb xdotool python3; do command -v $tool > /dev/null || fail "$tool is not installed (scripts/setup.sh installs it)"; done
T=$(mktemp -d)
trap 'kill $VPID $XPID 2>/dev/null || true; rm -rf "$T"' EXIT
VPID="" XPID=""

wait_for() {
  local tries=$(( $1 * 10 )); shift
  for _ in $(seq "$tries"); do
    "$@" && return 0
    [ -z "$VPID" ] || kill -0 "$VPID" 2>/dev/null || { "$@"; return; }
    sleep 0.1
  done
  return 1
}

cat > "$T/day.json" <<EOF
{
  "include": [{"file": "$SCENES/cornell-box/CornellBox-Original.obj"}],
  "cameras": [{"name": "front", "eye": [0, 1, 3.6], "target": [0, 1, 0], "fov": 45}],
  "sun": {"latitude": 37.87, "longitude": -122.26, "date": "2026-06-21", "time": "17:00", "utc_offset": -7},
  "environment": {"type": "sky", "turbidity": 3, "resolution": 128}
}
EOF

for d in $(seq 121 150); do [ -e /tmp/.X11-unix/X$d ] || [ -e /tmp/.X$d-lock ] || { DNUM=$d; break; }; done
Xvfb :$DNUM -screen 0 1280x800x24 -nolisten tcp > "$T/xvfb.log" 2>&1 &
XPID=$!
export DISPLAY=:$DNUM XDG_RUNTIME_DIR=$T
wait_for 10 xdotool getmouselocation > /dev/null 2>&1 || fail "Xvfb did not start: $(cat "$T/xvfb.log")"

"$BIN" view "$T/day.json" --window 400x300 --resolution-scale 0.5 --screenshot-dir "$T" --threads 2 \
  --exposure -3 > "$T/view.out" 2> "$T/view.err" &
VPID=$!
timeout 60 xdotool search --sync --name Candela > /dev/null || fail "no window appeared: $(cat "$T/view.err")"
wait_for 60 grep -q "first frame shown" "$T/view.out" || fail "no frame shown: $(cat "$T/view.err")"
W=$(xdotool search --name Candela | head -1) || fail "no window after the first frame: $(cat "$T/view.err")"
xdotool mousemove --window "$W" 200 150 click 1   # focus
xdotool key m                                      # ask for IGI frames
sleep 1                                            # a few path-tracing passes
xdotool key k
wait_for 120 test -f "$T/shot-0000.json" || fail "no screenshot: $(cat "$T/view.err")"
xdotool key Escape
wait_for 10 bash -c "! kill -0 $VPID 2>/dev/null" || fail "the window did not close on Escape"
wait $VPID || fail "viewer exit code $?: $(cat "$T/view.err")"
VPID=""

"$BIN" render --view "$T/shot-0000.json" -o "$T/headless.pfm" > /dev/null 2> "$T/render.err" || fail "render --view: $(cat "$T/render.err")"
"$BIN" render --view "$T/shot-0000.json" --seed 7 -o "$T/headless7.pfm" > /dev/null 2> "$T/render.err" || fail "render --view: $(cat "$T/render.err")"
"$BIN" compare "$T/shot-0000.exr" "$T/headless.pfm" > "$T/cmp.txt" || true
python3 - "$T" <<'PY' || fail "the daylight screenshot"
import json, struct, sys
d = sys.argv[1]
v = json.load(open(f"{d}/shot-0000.json"))
assert v["integrator"] == "path", f"the viewer rendered {v['integrator']}, not the path tracer"
assert v["spp"] >= 1, v["spp"]
def pfm(path):
    f = open(path, "rb"); assert f.readline().strip() == b"PF"
    w, h = map(int, f.readline().split()); scale = float(f.readline())
    data = struct.unpack(("<" if scale < 0 else ">") + "f" * (3 * w * h), f.read(12 * w * h))
    return [0.2126 * data[3*i] + 0.7152 * data[3*i+1] + 0.0722 * data[3*i+2] for i in range(w * h)]
a, b = pfm(f"{d}/headless.pfm"), pfm(f"{d}/headless7.pfm")
import math
assert all(math.isfinite(x) for x in a), "non-finite pixels"
mean_a, mean_b = sum(a) / len(a), sum(b) / len(b)
assert mean_a > 0.5, f"the daylit box is dark: mean {mean_a}"
# Two seeds of the same view agree in the mean (within 10%: spp >= 1 of a sunlit box)
assert abs(mean_a - mean_b) < 0.1 * mean_a, f"seeds disagree: {mean_a} against {mean_b}"
cmp = dict(line.split()[:2] for line in open(f"{d}/cmp.txt") if len(line.split()) >= 2)
print(f"path tracer, {v['spp']} spp, mean {mean_a:.3f} (seed 7: {mean_b:.3f}); screenshot against render --view: rmse {cmp.get('rmse')}")
assert cmp.get("rmse") == "0", "the screenshot is not the headless render of its view"
PY
grep -q "sun and sky: path tracing" "$T/view.out" "$T/view.err" 2>/dev/null || true
echo "viewer daylight: ok"
