#!/usr/bin/env bash
# Builds rdpn-train (and its tests) against a CUDA LibTorch, in build-cuda/: Torch_DIR names its
# CMake files, by default those of the PyTorch installation of `python3` (torch.utils.
# cmake_prefix_path). RDPN_TRAIN_CUDA=ON lets --device cuda (train.device: cuda) run.
#   Torch_DIR=/path/to/share/cmake/Torch scripts/build_cuda.sh [extra cmake arguments]
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD_DIR="${RDPN_CUDA_BUILD_DIR:-build-cuda}"
if [[ -z "${Torch_DIR:-}" ]]; then
  prefix="$(python3 -c 'import torch; print(torch.utils.cmake_prefix_path)')"
  Torch_DIR="$prefix/Torch"
fi
echo "build_cuda: LibTorch from $Torch_DIR"
cmake -S . -B "$BUILD_DIR" -DCMAKE_BUILD_TYPE=Release -DTorch_DIR="$Torch_DIR" \
  -DRDPN_TRAIN_CUDA=ON "$@" >/dev/null
cmake --build "$BUILD_DIR" -j "$(nproc)" --target rdpn-render rdpn-train rdpn_train_tests \
  rdpn_bench_train rdpn_bench_infer
