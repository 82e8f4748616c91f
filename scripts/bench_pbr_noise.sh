#!/usr/bin/env bash
# PBR time against noise on a recipe's frames (default scenes/lmo_pbr.yaml, needs
# ../shared/data/lmo): each variant's milliseconds per frame and RMSE against a 1024 spp reference
# of the same renderer, side by side in one run (tests/bench/pbr_noise_bench.cc says the flags).
#   scripts/bench_pbr_noise.sh [--frames 4] [--threads 2] [--ref-spp 1024] [--out DIR] [--variant name:spp=8,...]
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh >/dev/null
BUILD_DIR="${RDPN_BUILD_DIR:-build}"
cmake --build "$BUILD_DIR" --target rdpn_bench_pbr_noise -j"$(nproc)" >/dev/null
"$BUILD_DIR/tests/rdpn_bench_pbr_noise" "$@"
