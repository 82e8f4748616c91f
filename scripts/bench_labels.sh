#!/usr/bin/env bash
# Label-pass benchmark on the 8 LM-O models (needs ../shared/data/lmo): frames per second of the
# bare Embree pass (the floor), the label pass, the amodal masks, and writing the files.
#   scripts/bench_labels.sh [threads=2] [rounds=5]
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh >/dev/null
BUILD_DIR="${RDPN_BUILD_DIR:-build}"
"$BUILD_DIR/tests/rdpn_bench_labels" ../shared/data/lmo "${1:-2}" "${2:-5}"
