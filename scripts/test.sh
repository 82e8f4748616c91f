#!/usr/bin/env bash
# The test command: set-up (packages + Release build), then every GoogleTest suite via CTest.
# Tests that need ../shared/data/lmo skip with a message when it is absent.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
BUILD_DIR="${RDPN_BUILD_DIR:-build}"
ctest --test-dir "$BUILD_DIR" --output-on-failure -j "$(nproc)"
