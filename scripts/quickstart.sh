#!/usr/bin/env bash
# The README's first command: set up, build, generate the small office building (two storeys, 12 rooms,
# 143 lights, most behind walls) into out/building.json + .glb, render it from the "office" camera at
# 64 spp to out/building.exr and out/building.png, and walk its tour with interactive global
# illumination (10 frames a second at 320x240) into out/tour.mp4, out/tour.csv and a few frames in
# out/tour/, printing a short summary. Extra arguments go to `render` and replace the defaults they name
# (e.g. --spp 16, --time 10, --camera corridor).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build.sh
mkdir -p out
./build/candela generate building --preset small -o out/building.json
spp=(--spp 64)
camera=(--camera office)
for a in "$@"; do
  case "$a" in
    --spp | --spp=* | --time | --time=*) spp=() ;;
    --camera | --camera=* | --camera-path | --camera-path=*) camera=() ;;
  esac
done
./build/candela render out/building.json "${camera[@]}" "${spp[@]}" -o out/building.exr -o out/building.png \
  --stats out/building-stats.json "$@"
# Candela's main job: walking through the building (IGI frames, the estimate folded in frame by frame)
./build/candela walk out/building.json --camera-path tour --fps 10 --resolution 320x240 \
  -o out/tour/%04d.png --image-every 40 --video out/tour.mp4 --csv out/tour.csv
