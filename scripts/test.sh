#!/usr/bin/env bash
# The test command: set-up (packages + Release build), then every GoogleTest suite via CTest,
# then every suite again under AddressSanitizer and UndefinedBehaviorSanitizer
# (scripts/test_sanitizers.sh, its own build folder), then a 10-second smoke of every libFuzzer
# target (scripts/fuzz.sh, clang, build-fuzz/). Tests that need ../shared/data/lmo or
# ../shared/vendor/bop_toolkit skip with a message when it is absent. RDPN_SKIP_SANITIZERS=1
# leaves the sanitizer pass out, RDPN_SKIP_FUZZ=1 the fuzz smoke.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
BUILD_DIR="${RDPN_BUILD_DIR:-build}"
ctest --test-dir "$BUILD_DIR" --output-on-failure -j "$(nproc)"
if [ "${RDPN_SKIP_SANITIZERS:-0}" != "1" ]; then
  bash scripts/test_sanitizers.sh
fi
if [ "${RDPN_SKIP_FUZZ:-0}" != "1" ]; then
  bash scripts/fuzz.sh 10
fi
