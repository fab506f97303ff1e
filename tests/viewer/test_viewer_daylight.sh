#!/usr/bin/env bash
# The viewer on a scene lit by a sun and a sky (lights at infinity): a real window under Xvfb, real
# key events (xdotool). IGI frames show it (VPLs from the sky and the sun), and M switches to the
# path tracer.
#   1. wait for the first frame (IGI, the sun at 17:00), press K (screenshot 0)
#   2. press , twice (the sun an hour earlier: 16:00), K (screenshot 1)
#   3. press M (path tracing), wait, press K (screenshot 2)
#   4. Escape: the window closes, exit 0
# Checks: screenshots 0 and 1 record IGI and are `candela render --view` of their JSON bit for bit;
# screenshot 1 records the time 16:00 and differs from 0; they are lit (the box's inside sees the sky
# and the sun through its open front) and finite; screenshot 2 records the path tracer at 16:00, and
# its mean and screenshot 1's agree within 15% (one IGI frame of 128 paths varies by about 5% over
# seeds in this sunlit box, and its clamp darkens it a little).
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
  --exposure -3 --vpl-paths 128 > "$T/view.out" 2> "$T/view.err" &
VPID=$!
timeout 60 xdotool search --sync --name Candela > /dev/null || fail "no window appeared: $(cat "$T/view.err")"
wait_for 60 grep -q "first frame shown" "$T/view.out" || fail "no frame shown: $(cat "$T/view.err")"
W=$(xdotool search --name Candela | head -1) || fail "no window after the first frame: $(cat "$T/view.err")"
xdotool mousemove --window "$W" 200 150 click 1   # focus
xdotool key k                                      # screenshot 0: the IGI frame
wait_for 120 test -f "$T/shot-0000.json" || fail "no screenshot 0: $(cat "$T/view.err")"
xdotool key comma comma                            # the sun an hour earlier
xdotool key k
wait_for 120 test -f "$T/shot-0001.json" || fail "no screenshot 1: $(cat "$T/view.err")"
xdotool key m                                      # path tracing
sleep 1                                            # a few passes
xdotool key k
wait_for 120 test -f "$T/shot-0002.json" || fail "no screenshot 2: $(cat "$T/view.err")"
xdotool key Escape
wait_for 10 bash -c "! kill -0 $VPID 2>/dev/null" || fail "the window did not close on Escape"
wait $VPID || fail "viewer exit code $?: $(cat "$T/view.err")"
VPID=""

for i in 0 1; do
  "$BIN" render --view "$T/shot-000$i.json" -o "$T/igi$i.pfm" -o "$T/igi$i.exr" > /dev/null 2> "$T/render.err" || fail "render --view: $(cat "$T/render.err")"
  "$BIN" compare "$T/shot-000$i.exr" "$T/igi$i.exr" > "$T/cmp$i.txt" || true
done
"$BIN" render --view "$T/shot-0002.json" -o "$T/path.pfm" > /dev/null 2> "$T/render.err" || fail "render --view: $(cat "$T/render.err")"
python3 - "$T" <<'PY' || fail "the daylight screenshots"
import json, math, struct, sys
d = sys.argv[1]
v0, v1, v2 = (json.load(open(f"{d}/shot-000{i}.json")) for i in range(3))
assert v0["integrator"] == "igi" and v1["integrator"] == "igi", f"screenshots 0, 1 rendered {v0['integrator']}, {v1['integrator']}"
assert "time_of_day" not in v0, "screenshot 0 records a time before any was set"
assert v1.get("time_of_day") == "16:00" and v2.get("time_of_day") == "16:00", f"times {v1.get('time_of_day')}, {v2.get('time_of_day')}"
assert v2["integrator"] == "path", f"M did not switch to the path tracer: {v2['integrator']}"
assert v2["spp"] >= 1, v2["spp"]
def pfm(path):
    f = open(path, "rb"); assert f.readline().strip() == b"PF"
    w, h = map(int, f.readline().split()); scale = float(f.readline())
    data = struct.unpack(("<" if scale < 0 else ">") + "f" * (3 * w * h), f.read(12 * w * h))
    return [0.2126 * data[3*i] + 0.7152 * data[3*i+1] + 0.0722 * data[3*i+2] for i in range(w * h)]
a0, a, b = pfm(f"{d}/igi0.pfm"), pfm(f"{d}/igi1.pfm"), pfm(f"{d}/path.pfm")
assert all(math.isfinite(x) for x in a0 + a + b), "non-finite pixels"
mean_0, mean_a, mean_b = sum(a0) / len(a0), sum(a) / len(a), sum(b) / len(b)
assert mean_0 > 0.5 and mean_a > 0.5, f"the daylit box is dark in IGI: means {mean_0}, {mean_a}"
assert a0 != a, "moving the sun changed nothing"
assert abs(mean_a - mean_b) < 0.15 * mean_b, f"IGI {mean_a} against the path tracer's {mean_b}"
for i in range(2):
    cmp = dict(line.split()[:2] for line in open(f"{d}/cmp{i}.txt") if len(line.split()) >= 2)
    assert cmp.get("rmse") == "0", f"IGI screenshot {i} is not the headless render of its view: rmse {cmp.get('rmse')}"
print(f"IGI mean at 17:00 {mean_0:.3f}, at 16:00 {mean_a:.3f}, path tracer at 16:00 ({v2['spp']} spp) {mean_b:.3f}; screenshots = render --view")
PY
echo "viewer daylight: ok"
