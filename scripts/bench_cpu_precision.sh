#!/usr/bin/env bash
# CPU precision benchmark (issue 19, section 3): the `cpu` preset trained (forward, losses,
# backward, Ranger step, batch 8) and run for inference (eval mode, ms per crop at batch 1 and
# samples/s at batch 8) in fp32, channels-last, bf16 autocast and channels-last + bf16 autocast
# (the bf16 ones with GroupNorm in fp32, as train.precision: bf16 runs them), on
# random tensors, interleaved in rounds, with each variant's ratio to fp32 and the largest
# difference of its outputs from fp32's. First with the preset's decoder, then with the lighter
# one of train/configs/lmo_driller.yaml (128 channels, 2 conv pairs).
#   scripts/bench_cpu_precision.sh [threads=2] [rounds=3]
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD_DIR="${RDPN_BUILD_DIR:-build}"
if [[ -z "${RDPN_NO_SETUP:-}" ]]; then bash scripts/setup.sh >/dev/null; fi
"$BUILD_DIR/train/rdpn_bench_train" --precision-table 1 --threads "${1:-2}" --rounds "${2:-3}"
echo
"$BUILD_DIR/train/rdpn_bench_train" --precision-table 1 --threads "${1:-2}" --rounds "${2:-3}" \
  --decoder-channels 128 --decoder-conv-pairs 2
