#!/usr/bin/env bash
# rdpn-render against Blender's Cycles (Debian's `blender`, BlenderProc's renderer) on the same
# LM-O frame (needs ../shared/data/lmo): Cycles at BlenderProc's BOP settings (50 samples,
# adaptive threshold 0.01, 3 bounces, CPU, no denoiser) and rdpn-render at a ladder of settings,
# the same threads, in one run; each image's RMSE against its own renderer's reference, the
# speed-up at equal or lower noise, and the images side by side (OUT/vs_cycles.png).
#   scripts/bench_vs_cycles.sh [threads=2] [ref_spp=1024] [out=/tmp/rdpn-vs-cycles] [rounds=3]
# Installs blender and python3-opencv with apt-get when missing (as root). The two references
# take most of the run (Cycles at 1024 samples: several minutes on two cores).
set -euo pipefail
cd "$(dirname "$0")/.."
THREADS="${1:-2}"
REF_SPP="${2:-1024}"
OUT="${3:-/tmp/rdpn-vs-cycles}"
ROUNDS="${4:-3}"
bash scripts/setup.sh >/dev/null
BUILD_DIR="${RDPN_BUILD_DIR:-build}"
cmake --build "$BUILD_DIR" --target rdpn_bench_vs_cycles -j"$(nproc)" >/dev/null
missing=()
command -v blender >/dev/null || missing+=(blender)
/usr/bin/python3 -c "import cv2, numpy" 2>/dev/null || missing+=(python3-opencv python3-numpy)
if [ "${#missing[@]}" -gt 0 ]; then
  if [ "$(id -u)" -ne 0 ]; then
    echo "bench_vs_cycles: needs ${missing[*]} (apt-get install ${missing[*]})" >&2
    exit 2
  fi
  apt-get install -y --no-install-recommends "${missing[@]}" >/dev/null
fi
mkdir -p "$OUT"
"$BUILD_DIR/tests/rdpn_bench_vs_cycles" "$OUT" ../shared/data/lmo "$THREADS" "$REF_SPP" "$ROUNDS"

cycles() {  # samples threshold out.png seed -> prints the render call's seconds
  blender -b --factory-startup -noaudio --python-exit-code 1 -P scripts/cycles_render.py -- \
    "$OUT/scene.json" "$3" "$1" "$2" "$THREADS" "$4" 2>&1 |
    sed -n 's/^CYCLES_RENDER_SECONDS //p'
}
times=()
for _ in $(seq "$ROUNDS"); do
  t="$(cycles 50 0.01 "$OUT/cycles.png" 1)"
  [ -n "$t" ] || { echo "bench_vs_cycles: Cycles did not render" >&2; exit 1; }
  echo "cycles 50 spp adaptive 0.01: $t s" >&2
  times+=("$t")
done
median="$(printf '%s\n' "${times[@]}" | sort -g | sed -n "$(((ROUNDS + 1) / 2))p")"
echo "cycles reference: $REF_SPP samples, no adaptive sampling ..." >&2
ref_seconds="$(cycles "$REF_SPP" 0 "$OUT/cycles_ref.png" 2)"
printf '{"samples": 50, "adaptive": 0.01, "threads": %s, "seconds": %s, "ref_samples": %s, "ref_seconds": %s}\n' \
  "$THREADS" "$median" "$REF_SPP" "$ref_seconds" >"$OUT/cycles.json"
uptime
/usr/bin/python3 scripts/compare_vs_cycles.py "$OUT"
