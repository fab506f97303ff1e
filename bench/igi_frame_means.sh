#!/usr/bin/env bash
# One IGI frame's mean against its master (docs/BENCHMARKS.md, "One frame's mean against the master";
# issue 18's "energy"): the stable frame after 10 frames of warm-up at each suite view (erw10, ellipse
# and soda's office, soda's corridor), 320x240, over seeds 1..N, and the average of 64 refinement frames
# (fresh VPL sets at the same pose: where the frames converge) for two seeds; against path-traced masters
# (importance-bvh, 60 s each, kept in OUT and reused). Prints, per view, the median frame mean / master
# with its quartiles and range, and the refined frames' mean / master.
#   bash bench/igi_frame_means.sh SCENES_DIR [OUT_DIR] [SEEDS]   (scenes from `candela generate building
#   --preset erw10|ellipse|soda --seed 1`; default out bench-out/means, 16 seeds; about 10 minutes on 2 cores
#   with the masters made)
# Candela is ./build/candela, or $CANDELA.
set -euo pipefail
C=$(realpath "${CANDELA:-./build/candela}")
SCENES=$(realpath "${1:?usage: igi_frame_means.sh SCENES_DIR [OUT_DIR] [SEEDS]}")
OUT=${2:-bench-out/means}
SEEDS=${3:-16}
mkdir -p "$OUT"
cd "$OUT"
R=320x240
mean_ratio() { "$C" compare "$1" "$2" | awk '$1 == "mean" { printf "%.4f\n", $2 / $3 }'; }
echo "| scene | view | frames | frame mean / master: median (quartiles; range) | 64 refined frames / master (seeds 1, 2) |"
echo "|---|---|---|---|---|"
for view in erw10:office ellipse:office soda:office soda:corridor; do
  scene=${view%%:*} cam=${view##*:}
  master=master-$scene-$cam.exr
  [ -f "$master" ] || "$C" render "$SCENES/$scene.json" --camera "$cam" --resolution $R --light-sampler importance-bvh \
    --spp 0 --time 60 --seed 12345 -o "$master" --no-progress > "master-$scene-$cam.log" 2>&1
  ratios=()
  for seed in $(seq 1 "$SEEDS"); do
    f=frame-$scene-$cam-$seed.exr
    "$C" render "$SCENES/$scene.json" --camera "$cam" --resolution $R --integrator igi --igi-warmup 10 --spp 1 \
      --seed "$seed" -o "$f" --no-progress > /dev/null 2>&1
    ratios+=("$(mean_ratio "$f" "$master")")
  done
  refined=()
  for seed in 1 2; do
    f=refined-$scene-$cam-$seed.exr
    "$C" render "$SCENES/$scene.json" --camera "$cam" --resolution $R --integrator igi --igi-warmup 10 --spp 64 \
      --seed "$seed" -o "$f" --no-progress > /dev/null 2>&1
    refined+=("$(mean_ratio "$f" "$master")")
  done
  printf '%s\n' "${ratios[@]}" | sort -g | awk -v s="$scene" -v c="$cam" -v r="${refined[*]}" '
    { v[NR] = $1 }
    function q(p,  i) { i = 1 + p * (NR - 1); return v[int(i)] + (i - int(i)) * (v[int(i) + 1] - v[int(i)]) }
    END { printf "| %s | %s | %d | %.3f (%.3f-%.3f; %.3f-%.3f) | %s |\n", s, c, NR, q(0.5), q(0.25), q(0.75), v[1], v[NR], r }'
done
