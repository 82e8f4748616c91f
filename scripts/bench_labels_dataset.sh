#!/usr/bin/env bash
# Benchmark of `rdpn-render labels` on the 8 LM-O models at 640 x 480 (needs ../shared/data/lmo):
# the 100 real frames of LM-O test scene 2 copied into a temporary BOP split and labelled with
# every output written; prints images per second of whole runs (without and with depth PNGs) and
# the CPU milliseconds per image of each part, with the encoders used before for comparison.
#   scripts/bench_labels_dataset.sh [threads=2] [rounds=3]
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh >/dev/null
BUILD_DIR="${RDPN_BUILD_DIR:-build}"
"$BUILD_DIR/tests/rdpn_bench_labels_dataset" ../shared/data/lmo "${1:-2}" "${2:-3}"
