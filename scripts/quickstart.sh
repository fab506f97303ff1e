#!/usr/bin/env bash
# The README's first command: set up, build, generate the small office building (two storeys, 12 rooms,
# 143 lights, most behind walls) into out/building.json + .glb, and render it from the "office" camera to
# out/building.exr and out/building.png, printing a short summary. Extra arguments go to `render`.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build.sh
mkdir -p out
./build/candela generate building --preset small -o out/building.json
./build/candela render out/building.json --camera office --spp 64 -o out/building.exr -o out/building.png \
  --stats out/building-stats.json "$@"
