#!/usr/bin/env bash
# Recipe benchmark (default scenes/lmo_pbr.yaml, needs ../shared/data/lmo): frames per second
# with everything written (physics, labels, PBR at the recipe's spp, sensor noise, all files)
# and the ratio to the labels-only frame of the same scenes, in one run.
#   scripts/bench_scenes.sh [recipe=scenes/lmo_pbr.yaml] [scenes=4] [views=recipe's] [threads=2]
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh >/dev/null
BUILD_DIR="${RDPN_BUILD_DIR:-build}"
cmake --build "$BUILD_DIR" --target rdpn_bench_scenes -j"$(nproc)" >/dev/null
"$BUILD_DIR/tests/rdpn_bench_scenes" "${1:-scenes/lmo_pbr.yaml}" "${2:-4}" "${3:-0}" "${4:-2}"
