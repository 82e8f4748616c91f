#!/usr/bin/env bash
# Installs every Debian 12 package the project needs (idempotent), then makes a Release build in
# build/. Run as root (or with sudo available) on a fresh machine; later runs only rebuild.
#   RDPN_BUILD_DIR   build folder (default: build)
#   RDPN_JOBS        parallel compile jobs (default: number of cores)
set -euo pipefail
cd "$(dirname "$0")/.."

PACKAGES=(
  build-essential cmake pkg-config ccache git python3
  libembree-dev libassimp-dev libopencv-dev libopenexr-dev libeigen3-dev
  nlohmann-json3-dev libtbb-dev libyaml-cpp-dev libcli11-dev libbullet-dev libnanoflann-dev
  libgtest-dev libgmock-dev zlib1g-dev libdeflate-dev
  libtorch-dev libopenblas0-pthread libgloo-dev
  # The BOP toolkit as the oracle of tests/oracle (Debian's python3, its renderer on Mesa's EGL).
  python3-numpy python3-scipy python3-imageio python3-png python3-pil python3-opencv
  python3-vispy python3-opengl libegl1 libegl-mesa0 libgl1-mesa-dri
)

bash scripts/install_packages.sh setup "${PACKAGES[@]}"

BUILD_DIR="${RDPN_BUILD_DIR:-build}"
JOBS="${RDPN_JOBS:-$(nproc)}"
cmake -S . -B "$BUILD_DIR" -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build "$BUILD_DIR" -j "$JOBS"
