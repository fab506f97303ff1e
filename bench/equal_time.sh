#!/usr/bin/env bash
# Equal-time RMSE of every light sampler against the master images (the paper's Figure 5), with the
# path tracer and BDPT. Needs the masters of bench/make_masters.sh.
# Usage: bash bench/equal_time.sh MASTERS_DIR OUT_DIR [SECONDS_PER_SAMPLER]
set -euo pipefail
cd "$(dirname "$0")/.."
masters=${1:-bench-out/masters}
out=${2:-bench-out/equal-time}
secs=${3:-20}
mkdir -p "$out"
samplers=uniform,power,bvh,importance,importance-bvh
run() {  # name scene camera integrator
  ./build/candela converge "$2" --camera "$3" --reference "$masters/$1.exr" --integrator "$4" \
    --light-samplers "$samplers" --time "$secs" --seed 7 \
    --csv "$out/$1-$4.csv" --plot "$out/$1-$4.png" | tee "$out/$1-$4.txt"
}
for integrator in path bdpt; do
  run bleach ../shared/scenes/nexuiz-bleach/bleach.gltf spawn0 $integrator
  run oacmpdm2 ../shared/scenes/oacmp-oacmpdm2/oacmpdm2.gltf spawn0 $integrator
  run cornell bench/scenes/cornell-box.json main $integrator
  run default builtin:default doorway $integrator
done

# importance-bvh design: the tree weighted by estimated share instead of power x visibility (path tracer).
for scene in "bleach ../shared/scenes/nexuiz-bleach/bleach.gltf spawn0" \
             "oacmpdm2 ../shared/scenes/oacmp-oacmpdm2/oacmpdm2.gltf spawn0" \
             "default builtin:default doorway"; do
  set -- $scene
  ./build/candela converge "$2" --camera "$3" --reference "$masters/$1.exr" --integrator path \
    --light-samplers importance-bvh --importance-bvh-weights share --time "$secs" --seed 7 \
    --csv "$out/$1-path-share.csv" | tee "$out/$1-path-share.txt"
done
