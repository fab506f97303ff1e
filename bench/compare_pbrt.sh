#!/usr/bin/env bash
# Renders one view of a scene with Candela's path tracer and with pbrt-v4 (the scene written by
# `candela export pbrt`), and says whether the two images differ by more than their noise explains.
#
#   bash bench/compare_pbrt.sh SCENE CAMERA [--spp N] [--resolution WxH] [--max-depth D]
#        [--light-sampler bvh|power|uniform] [--out DIR]
#   bash bench/compare_pbrt.sh ../shared/scenes/cornell-box/CornellBox-Original.obj default --spp 256
#   bash bench/compare_pbrt.sh tests/data/blender/animated_room.gltf walkthrough@1.5
#
# CAMERA is a camera name, or PATH@SECONDS for a pose of a camera path. Needs a `pbrt` (pbrt-v4) on PATH;
# without one it says so in one line and exits 3. Candela is ./build/candela, or $CANDELA.
#
# Each renderer renders twice, with seeds 1 and 2, at the same size, spp and maxdepth (both count
# depth as pbrt-v4 does) and the same light sampler (bvh: Conty Estevez & Kulla's light tree in both).
# With per-pixel noise variances v_c and v_p (both renderers unbiased, independent seeds):
#   E[rmse(c1, c2)^2] = 2 v_c,  E[rmse(p1, p2)^2] = 2 v_p,  E[rmse(c1, p1)^2] = v_c + v_p + bias^2
# so the noise predicts rmse(c1, p1) = sqrt((rmse(c1, c2)^2 + rmse(p1, p2)^2) / 2); a ratio well above
# 1 is a difference the noise does not explain. The means (of all 3 W H values, both seeds) are
# compared against their standard error sqrt((v_c + v_p) / (2 W H)), counting one value per pixel
# (a pixel's channels share their paths). Prints both means, the three RMSEs and the verdict: exit 0
# when |z| of the means <= 4 and the RMSE ratio <= 1.2, else 1; 2 for bad arguments or a failed render.
set -euo pipefail

if ! command -v pbrt > /dev/null 2>&1; then
  echo "compare_pbrt.sh: no 'pbrt' (pbrt-v4) executable on PATH: build pbrt-v4 and put its pbrt on PATH" >&2
  exit 3
fi

usage() {
  echo "usage: compare_pbrt.sh SCENE CAMERA [--spp N] [--resolution WxH] [--max-depth D] [--light-sampler S] [--out DIR]" >&2
  exit 2
}
[ $# -ge 2 ] || usage
scene=$1 camera=$2
shift 2
spp=64 resolution=320x240 max_depth=5 light_sampler=bvh out=""
while [ $# -gt 0 ]; do
  case "$1" in
    --spp) spp=${2:?}; shift 2 ;;
    --resolution) resolution=${2:?}; shift 2 ;;
    --max-depth) max_depth=${2:?}; shift 2 ;;
    --light-sampler) light_sampler=${2:?}; shift 2 ;;
    --out) out=${2:?}; shift 2 ;;
    *) usage ;;
  esac
done
here=$(cd "$(dirname "$0")/.." && pwd)
candela=${CANDELA:-$here/build/candela}
[ -x "$candela" ] || { echo "compare_pbrt.sh: $candela is not built (bash scripts/build.sh, or set CANDELA)" >&2; exit 2; }
if [ -z "$out" ]; then out=$(mktemp -d "${TMPDIR:-/tmp}/compare_pbrt.XXXXXX"); fi
mkdir -p "$out"

if [[ "$camera" == *@* ]]; then
  view=(--camera-path "${camera%@*}" --path-time "${camera##*@}")
else
  view=(--camera "$camera")
fi
settings=(--resolution "$resolution" --spp "$spp" --max-depth "$max_depth")

run() {  # a command whose output goes to a log; on failure, its last lines and exit 2
  local log=$1
  shift
  if ! "$@" > "$log" 2>&1; then
    echo "compare_pbrt.sh: failed: $*" >&2
    tail -n 5 "$log" >&2
    exit 2
  fi
}

# The scene for pbrt-v4, then both renders with two seeds each
run "$out/export.log" "$candela" export pbrt "$scene" "${view[@]}" "${settings[@]}" --light-sampler "$light_sampler" -o "$out/scene.pbrt"
for seed in 1 2; do
  run "$out/pbrt_$seed.log" pbrt --seed "$seed" --outfile "$out/pbrt_$seed.exr" "$out/scene.pbrt"
  run "$out/candela_$seed.log" "$candela" render "$scene" "${view[@]}" "${settings[@]}" --integrator path \
    --light-sampler "$light_sampler" --seed "$seed" --no-progress -o "$out/candela_$seed.exr"
done

# rmse and means from `candela compare` ("rmse X", "mean A B")
compare() {  # prints "rmse mean_a mean_b"
  "$candela" compare "$1" "$2" | awk '$1 == "rmse" {r = $2} $1 == "mean" {a = $2; b = $3} END {print r, a, b}'
}
read -r rmse_cc mc1 mc2 < <(compare "$out/candela_1.exr" "$out/candela_2.exr")
read -r rmse_pp mp1 mp2 < <(compare "$out/pbrt_1.exr" "$out/pbrt_2.exr")
read -r rmse_cp _ _ < <(compare "$out/candela_1.exr" "$out/pbrt_1.exr")
pixels=$(( ${resolution%x*} * ${resolution#*x} ))

awk -v rcc="$rmse_cc" -v rpp="$rmse_pp" -v rcp="$rmse_cp" -v mc1="$mc1" -v mc2="$mc2" -v mp1="$mp1" -v mp2="$mp2" \
    -v n="$pixels" -v out="$out" -v scene="$scene" -v camera="$camera" -v spp="$spp" -v res="$resolution" -v depth="$max_depth" '
BEGIN {
  mc = (mc1 + mc2) / 2; mp = (mp1 + mp2) / 2
  vc = rcc * rcc / 2; vp = rpp * rpp / 2
  predicted = sqrt((rcc * rcc + rpp * rpp) / 2)
  ratio = predicted > 0 ? rcp / predicted : (rcp > 0 ? 1e9 : 1)
  se = sqrt((vc + vp) / (2 * n))
  z = se > 0 ? (mc - mp) / se : (mc == mp ? 0 : 1e9)
  printf "%s, camera %s: %s, %s spp, maxdepth %s (files in %s)\n", scene, camera, res, spp, depth, out
  mean_ratio = mp > 0 ? mc / mp : 0
  printf "  mean   candela %.6g  pbrt-v4 %.6g  (ratio %.4f, z = %.2f of their standard error %.3g)\n", mc, mp, mean_ratio, z, se
  printf "  rmse   candela-pbrt %.6g  predicted by the noise %.6g  (ratio %.3f; candela-candela %.6g, pbrt-pbrt %.6g)\n", rcp, predicted, ratio, rcc, rpp
  ok = (z <= 4 && z >= -4 && ratio <= 1.2)
  verdict = ok ? "consistent: the images differ by their noise" : "DIFFERENT: more than their noise explains (see docs/EXPORT.md for what cannot be mapped exactly)"
  printf "  %s\n", verdict
  exit ok ? 0 : 1
}'
