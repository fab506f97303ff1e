#!/usr/bin/env bash
# The README's first command: set up, build, and render the built-in default scene to
# out/default.exr and out/default.png, printing a short summary.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build.sh
mkdir -p out
./build/candela render builtin:default --spp 64 -o out/default.exr -o out/default.png --stats out/default.json "$@"
