#!/usr/bin/env bash
# Every test suite under AddressSanitizer (with leak detection) and UndefinedBehaviorSanitizer:
# the renderer's, the trainer's LibTorch-free suites (metrics, fits, result files:
# rdpn_eval_tests) and the trainer's LibTorch suites (rdpn_train_tests: the project's code is
# instrumented, LibTorch itself is not). A second build folder (RelWithDebInfo, build-asan/ by
# default) with only those targets, then their tests (the GoogleTest binaries also run the
# sanitized rdpn-render and rdpn-train binaries for their CLI tests). Any sanitizer report fails
# the run (halt_on_error, no recovery). The trainer's suite takes about 6 minutes here on two
# cores (it found a use-after-free in eval_test.cc the Release build passed by luck).
#   RDPN_ASAN_BUILD_DIR   build folder (default: build-asan)
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD_DIR="${RDPN_ASAN_BUILD_DIR:-build-asan}"
SANITIZE="-fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer"
cmake -S . -B "$BUILD_DIR" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_CXX_FLAGS="$SANITIZE" -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=address,undefined" >/dev/null
cmake --build "$BUILD_DIR" -j "$(nproc)" --target rdpn-render rdpn-train rdpn_render_tests \
  rdpn_eval_tests rdpn_train_tests
export ASAN_OPTIONS="halt_on_error=1:detect_leaks=1:abort_on_error=0"
export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1"
"$BUILD_DIR/tests/rdpn_render_tests" --gtest_brief=1
"$BUILD_DIR/tests/train/rdpn_eval_tests" --gtest_brief=1
"$BUILD_DIR/tests/train/rdpn_train_tests" --gtest_brief=1
