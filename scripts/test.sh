#!/usr/bin/env bash
# The test command: set-up (packages + Release build), then every GoogleTest suite via CTest,
# then the renderer's suite again under AddressSanitizer and UndefinedBehaviorSanitizer
# (scripts/test_sanitizers.sh, its own build folder). Tests that need ../shared/data/lmo skip
# with a message when it is absent. RDPN_SKIP_SANITIZERS=1 leaves the sanitizer pass out.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
BUILD_DIR="${RDPN_BUILD_DIR:-build}"
ctest --test-dir "$BUILD_DIR" --output-on-failure -j "$(nproc)"
if [ "${RDPN_SKIP_SANITIZERS:-0}" != "1" ]; then
  bash scripts/test_sanitizers.sh
fi
