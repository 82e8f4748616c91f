#!/usr/bin/env bash
# Memory over long runs (issue 21; needs ../shared/data/lmo): the peak resident set size of
# `rdpn-render scenes` on scenes/lmo_pbr.yaml (at VIEWS views per scene) for SHORT and for LONG
# scenes, and of `rdpn-render labels --overwrite` on the short and the long split, side by side:
# each long run's peak against the short run's (flat: within 10 %).
#   scripts/bench_memory.sh [short=5] [long=50] [views=3] [threads=2]
set -euo pipefail
cd "$(dirname "$0")/.."
if [[ -z "${RDPN_NO_SETUP:-}" ]]; then bash scripts/setup.sh >/dev/null; fi
BUILD_DIR="${RDPN_BUILD_DIR:-build}"
MODELS=../shared/data/lmo/models
[ -f "$MODELS/models_info.json" ] || { echo "needs the LM-O models at $MODELS" >&2; exit 2; }
SHORT="${1:-5}" LONG="${2:-50}" VIEWS="${3:-3}" THREADS="${4:-2}"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
sed "s/^views: .*/views: $VIEWS/" scenes/lmo_pbr.yaml >"$work/recipe.yaml"

# peak_kb COMMAND...: runs it, prints its peak RSS in KB (GNU time's %M).
peak_kb() {
  /usr/bin/time -f "%M" -o "$work/rss" "$@" >/dev/null 2>&1
  cat "$work/rss"
}

declare -A scenes_kb labels_kb seconds
for n in "$SHORT" "$LONG"; do
  start=$(date +%s.%N)
  scenes_kb[$n]=$(peak_kb "$BUILD_DIR/render/rdpn-render" scenes --recipe "$work/recipe.yaml" \
    --models "$MODELS" --out "$work/s$n" --scenes "0:$((n - 1))" --threads "$THREADS")
  seconds[$n]=$(echo "$(date +%s.%N) - $start" | bc)
  labels_kb[$n]=$(peak_kb "$BUILD_DIR/render/rdpn-render" labels --dataset "$work/s$n" \
    --models "$MODELS" --split train_pbr --overwrite --threads "$THREADS")
done
echo "scenes/lmo_pbr.yaml at $VIEWS views per scene, $THREADS threads (peak RSS, MB):"
echo "| command | $SHORT scenes | $LONG scenes | long / short |"
echo "|---|---|---|---|"
for kind in scenes labels; do
  declare -n kb="${kind}_kb"
  echo "| $kind | $((kb[$SHORT] / 1024)) | $((kb[$LONG] / 1024)) |" \
    "$(printf "%.3f" "$(echo "scale=4; ${kb[$LONG]} / ${kb[$SHORT]}" | bc)") |"
done
echo "(scenes took ${seconds[$SHORT]} s and ${seconds[$LONG]} s)"
