#!/usr/bin/env bash
# Label file sizes on lmo_pbr frames (issue 21; needs ../shared/data/lmo): the same scenes of
# scenes/lmo_pbr.yaml rendered seven times, with render.label_version 1 (plain), 2 (compact,
# depth everywhere), 3 (compact, depth inside the silhouettes) and 4 (version 3 with the object
# coordinates predicted from depth and pose: the default), each compact one with
# label_compression fast and small, then scripts/compare_label_versions.py: bytes per
# frame of each and their ratio, and every map of every compact file against version 1, bit for
# bit (decoded by an independent numpy reader, the residuals derived in numpy float32 from
# anchors.json; versions 3 and 4's depth against version 1's inside the mask/ silhouettes, 0 outside).
#   scripts/bench_label_files.sh [scenes=1] [threads=2]
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh >/dev/null
BUILD_DIR="${RDPN_BUILD_DIR:-build}"
MODELS=../shared/data/lmo/models
[ -f "$MODELS/models_info.json" ] || { echo "needs the LM-O models at $MODELS" >&2; exit 2; }
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
last=$(( ${1:-1} - 1 ))
threads="${2:-2}"
for setting in "1 fast" "2 fast" "2 small" "3 fast" "3 small" "4 fast" "4 small"; do
  set -- $setting
  name="v$1_$2"
  sed "s/^render:\$/render:\n  label_version: $1\n  label_compression: $2/" scenes/lmo_pbr.yaml \
    >"$work/$name.yaml"
  start=$(date +%s.%N)
  "$BUILD_DIR/render/rdpn-render" scenes --recipe "$work/$name.yaml" --models "$MODELS" \
    --out "$work/$name" --scenes "0:$last" --threads "$threads" >/dev/null 2>&1
  echo "version $1, label_compression $2: scenes 0..$last rendered and written in" \
    "$(echo "$(date +%s.%N) - $start" | bc) s"
done
for version in 2 3 4; do
  for compression in fast small; do
    echo "== version 1 against version $version, label_compression $compression"
    /usr/bin/python3 scripts/compare_label_versions.py "$work/v1_fast" \
      "$work/v${version}_$compression" train_pbr
  done
done
