#!/usr/bin/env bash
# Master images for the equal-time RMSE benchmarks (docs/BENCHMARKS.md): many samples with
# importance-bvh in unbiased mode (it converges to the true image like every sampler, with the least
# noise), in 8 independent batches whose spread gives the variance image that converge uses to correct
# for the master's own noise. Usage: bash bench/make_masters.sh OUT_DIR [SPP_SCALE]
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-bench-out/masters}
scale=${2:-1}
mkdir -p "$out"
res=160x120
run() {  # name scene camera spp
  ./build/candela master "$2" --camera "$3" -o "$out/$1.exr" --spp $(( $4 * scale )) --resolution $res \
    --light-sampler importance-bvh --batches 8 --seed 1000 --yes --no-progress
}
run bleach ../shared/scenes/nexuiz-bleach/bleach.gltf spawn0 4096
run oacmpdm2 ../shared/scenes/oacmp-oacmpdm2/oacmpdm2.gltf spawn0 4096
run cornell bench/scenes/cornell-box.json main 8192
run default builtin:default doorway 8192
