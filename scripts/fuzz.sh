#!/usr/bin/env bash
# Fuzzes every reader of user files (tests/fuzz/README.md): builds the libFuzzer targets with
# clang in build-fuzz/ (the render/ and train/ libraries instrumented, ASan + UBSan), then runs
# each target for SECONDS on a scratch copy of its seed corpus (tests/fuzz/corpus/<target>/ is
# never written). Prints, per target, the executions done; fails (exit 1) when any target finds a
# crash, a sanitizer report, a leak, an escaping exception other than rdpn::Error, an input over
# the memory limit or one slower than the timeout. The failing input is kept in
# build-fuzz/fuzz-artifacts/ (add it to the target's corpus once fixed).
#   scripts/fuzz.sh [SECONDS] [TARGET ...]   SECONDS per target (default 60); TARGETs: ply,
#                                             png, ... (default: every tests/fuzz/fuzz_*.cc but
#                                             NOT_BY_DEFAULT below); only the TARGETs
#                                             named are built
#   RDPN_FUZZ_BUILD_DIR   build folder (default: build-fuzz)
#   RDPN_JOBS             parallel compile jobs (default: number of cores)
#   RDPN_FUZZ_RSS_MB      memory limit of a target, MB (default 2048)
# The project's other packages come from scripts/setup.sh; this script adds clang and libFuzzer's
# runtime (Debian 12: libclang-rt-14-dev) when they are missing.
set -euo pipefail
cd "$(dirname "$0")/.."

SECONDS_PER_TARGET="${1:-60}"
[ $# -gt 0 ] && shift
BUILD_DIR="${RDPN_FUZZ_BUILD_DIR:-build-fuzz}"
JOBS="${RDPN_JOBS:-$(nproc)}"
RSS_MB="${RDPN_FUZZ_RSS_MB:-2048}"

PACKAGES=(clang libclang-rt-14-dev)
bash scripts/install_packages.sh fuzz "${PACKAGES[@]}"

# RelWithDebInfo with -O2 and no NDEBUG: assert() and Eigen's checks stay on.
cmake -S . -B "$BUILD_DIR" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER=clang++ \
  -DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O2 -DRDPN_BUILD_FUZZERS=ON -DRDPN_BUILD_TESTS=OFF >/dev/null

# Left out unless named: targets whose known findings are in a system library the project cannot
# fix (tests/fuzz/known_crashes/, tests/fuzz/README.md). checkpoint: LibTorch 1.13's TorchScript
# importer crashes (SEGV) on crafted code/ entries of an archive.
NOT_BY_DEFAULT=(checkpoint)
# Only the named targets are built when targets are named (the render-only ones need no LibTorch).
if [ $# -gt 0 ]; then
  targets=("$@")
  for target in "${targets[@]}"; do
    if [ ! -f "tests/fuzz/fuzz_$target.cc" ]; then
      echo "fuzz: no target $target (tests/fuzz/fuzz_$target.cc)" >&2
      exit 2
    fi
  done
  cmake --build "$BUILD_DIR" -j "$JOBS" --target $(printf 'fuzz_%s ' "${targets[@]}")
else
  targets=()
  for source in tests/fuzz/fuzz_*.cc; do
    name="$(basename "$source" .cc)"
    name="${name#fuzz_}"
    [ "$name" = common ] && continue
    [[ " ${NOT_BY_DEFAULT[*]} " == *" $name "* ]] && continue
    targets+=("$name")
  done
  echo "fuzz: not run unless named (known system-library crashes): ${NOT_BY_DEFAULT[*]}"
  cmake --build "$BUILD_DIR" -j "$JOBS" --target rdpn_fuzzers
fi

# The largest input tried, per target: 64 KB for binary formats, 16 KB for text ones (the seeds
# are a few KB at most).
max_len() {
  case "$1" in
    ply | mesh_import | png | label_exr | checkpoint) echo 65536 ;;
    *) echo 16384 ;;
  esac
}

# Scratch corpora and the targets' temporary files: in memory (/dev/shm) unless TMPDIR is set;
# every execution writes its input to a file.
# png and label_exr: libpng (through OpenCV) and OpenEXR allocate and touch what a chunk or
# attribute header claims, up to 2 GB, before they find the data missing (tests/fuzz/README.md):
# twice the memory limit and a longer timeout for them, so that only worse is a finding.
rss_limit() {
  case "$1" in
    png | label_exr) echo $((2 * RSS_MB)) ;;
    *) echo "$RSS_MB" ;;
  esac
}
timeout_s() {
  case "$1" in
    png | label_exr) echo 120 ;;
    *) echo 30 ;;
  esac
}

SCRATCH_BASE="${TMPDIR:-/tmp}"
[ -z "${TMPDIR:-}" ] && [ -d /dev/shm ] && [ -w /dev/shm ] && SCRATCH_BASE=/dev/shm
SCRATCH="$(mktemp -d "$SCRATCH_BASE/rdpn-fuzz.XXXXXX")"
trap 'rm -rf "$SCRATCH"' EXIT
ARTIFACTS="$BUILD_DIR/fuzz-artifacts"
mkdir -p "$ARTIFACTS"
export ASAN_OPTIONS="halt_on_error=1:detect_leaks=1:abort_on_error=0"
export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1"
# Leaks inside system libraries that the project cannot free (each one explained there).
export LSAN_OPTIONS="suppressions=$PWD/tests/fuzz/lsan_suppressions.txt:print_suppressions=0"

failed=()
printf '%-16s %12s %10s %8s  %s\n' target executions exec/s seconds result
for target in "${targets[@]}"; do
  binary="$BUILD_DIR/tests/fuzz/fuzz_$target"
  [ -x "$binary" ] || { echo "fuzz: no target $target ($binary)" >&2; exit 2; }
  work="$SCRATCH/$target"
  mkdir -p "$work/corpus" "$work/artifacts" "$work/tmp"
  [ -d "tests/fuzz/corpus/$target" ] && cp -R "tests/fuzz/corpus/$target/." "$work/corpus/"
  log="$work/log.txt"
  start=$(date +%s)
  rc=0
  # The harnesses write their temporary files under TMPDIR (one folder per process).
  TMPDIR="$work/tmp" "$binary" "$work/corpus" -max_total_time="$SECONDS_PER_TARGET" \
    -rss_limit_mb="$(rss_limit "$target")" -max_len="$(max_len "$target")" \
    -timeout="$(timeout_s "$target")" -print_final_stats=1 \
    -artifact_prefix="$work/artifacts/" >"$log" 2>&1 || rc=$?
  seconds=$(($(date +%s) - start))
  executions="$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)"
  rate="$(sed -n 's/^stat::average_exec_per_sec: *//p' "$log" | tail -1)"
  if [ "$rc" -eq 0 ]; then
    result=ok
  else
    result="FAILED (exit $rc)"
    failed+=("$target")
    for artifact in "$work/artifacts"/*; do
      [ -e "$artifact" ] && cp "$artifact" "$ARTIFACTS/${target}-$(basename "$artifact")"
    done
    cp "$log" "$ARTIFACTS/$target.log"
  fi
  printf '%-16s %12s %10s %8s  %s\n' "$target" "${executions:-?}" "${rate:-?}" "$seconds" "$result"
  if [ "$rc" -ne 0 ]; then
    echo "---- fuzz_$target: last lines of its log ($ARTIFACTS/$target.log) ----"
    grep -v '^#[0-9]' "$log" | tail -40
    echo "----"
  fi
done

if [ ${#failed[@]} -gt 0 ]; then
  echo "fuzz: FAILED: ${failed[*]} (inputs in $ARTIFACTS/)" >&2
  exit 1
fi
echo "fuzz: ${#targets[@]} targets, no findings"
