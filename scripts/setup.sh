#!/usr/bin/env bash
# Idempotent set-up for Candela on Debian 12: installs the Debian packages the build needs.
# Runs `apt-get update` once before installing anything missing; does nothing when all are present.
set -euo pipefail

packages=(
  build-essential cmake pkg-config
  libembree-dev libtbb-dev
  libopenexr-dev libstb-dev zlib1g-dev
  libtinyobjloader-dev libtinygltf-dev nlohmann-json3-dev
  libcli11-dev libfmt-dev
  libsdl2-dev libopenmpi-dev openmpi-bin
  libgtest-dev libgmock-dev libbenchmark-dev
  libimgui-dev libcairo2-dev fonts-dejavu-core
  ffmpeg xvfb xdotool python3
  clang libclang-rt-dev
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "setup: all ${#packages[@]} packages present"
  exit 0
fi

echo "setup: installing ${missing[*]}"
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
echo "setup: done"
