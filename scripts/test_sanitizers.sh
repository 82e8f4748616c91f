#!/usr/bin/env bash
# The renderer's test suite and the trainer's LibTorch-free suites (metrics, fits, result files:
# rdpn_eval_tests) under AddressSanitizer and UndefinedBehaviorSanitizer: a second build folder
# (RelWithDebInfo, build-asan/ by default) with only those targets, then their tests (the
# renderer's GoogleTest binary also runs the sanitized rdpn-render binary for its CLI tests). Any
# sanitizer report fails the run (halt_on_error, no recovery).
# The trainer's LibTorch suites are not run here: LibTorch itself is not instrumented, and
# building them instrumented would not fit CI's time.
#   RDPN_ASAN_BUILD_DIR   build folder (default: build-asan)
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD_DIR="${RDPN_ASAN_BUILD_DIR:-build-asan}"
SANITIZE="-fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer"
cmake -S . -B "$BUILD_DIR" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_CXX_FLAGS="$SANITIZE" -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=address,undefined" >/dev/null
cmake --build "$BUILD_DIR" -j "$(nproc)" --target rdpn-render rdpn_render_tests rdpn_eval_tests
export ASAN_OPTIONS="halt_on_error=1:detect_leaks=1:abort_on_error=0"
export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1"
"$BUILD_DIR/tests/rdpn_render_tests" --gtest_brief=1
"$BUILD_DIR/tests/train/rdpn_eval_tests" --gtest_brief=1
