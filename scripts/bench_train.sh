#!/usr/bin/env bash
# Trainer benchmark: samples per second of the `cpu` and `paper` presets for training and
# inference on random tensors, the achieved GFLOP/s against a bare 3x3 convolution measured in
# the same run, and the share of step time the real training loop waits for data (on a small
# split rendered from assets/).
#   scripts/bench_train.sh [threads=2] [batch=8] [steps=3]
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD_DIR="${RDPN_BUILD_DIR:-build}"
if [[ -z "${RDPN_NO_SETUP:-}" ]]; then bash scripts/setup.sh >/dev/null; fi
DATA="$(mktemp -d)"
trap 'rm -rf "$DATA"' EXIT
"$BUILD_DIR/render/rdpn-render" models --in assets --symmetries assets/symmetries.json \
  --out "$DATA/models" >/dev/null
"$BUILD_DIR/render/rdpn-render" scenes --models "$DATA/models" --out "$DATA" --scenes 2 \
  --views 4 --seed 1 >/dev/null 2>&1
"$BUILD_DIR/train/rdpn_bench_train" --split "$DATA/train_synt" --threads "${1:-2}" \
  --batch "${2:-8}" --steps "${3:-3}"
