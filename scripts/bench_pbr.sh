#!/usr/bin/env bash
# PBR renderer benchmark on the 8 LM-O models plus a floor (needs ../shared/data/lmo): frames per
# second of the label pass of the frame and of the PBR image at 1, 4, 16 spp (and 16 / 50 spp with
# one indirect bounce), with each one's time relative to the label pass, measured in one run.
#   scripts/bench_pbr.sh [threads=2] [rounds=5] [out_dir: writes the 16 and 50 spp images]
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh >/dev/null
BUILD_DIR="${RDPN_BUILD_DIR:-build}"
"$BUILD_DIR/tests/rdpn_bench_pbr" ../shared/data/lmo "${1:-2}" "${2:-5}" ${3:+"$3"}
