#!/usr/bin/env bash
# Label file sizes on lmo_pbr frames (issue 21; needs ../shared/data/lmo): the same scenes of
# scenes/lmo_pbr.yaml rendered twice, with render.label_version 1 (plain) and 2 (compact, the
# default), then scripts/compare_label_versions.py: bytes per frame of each version and their
# ratio, and every map of every version-2 file against version 1, bit for bit (decoded by an
# independent numpy reader, the residuals derived in numpy float32 from anchors.json).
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
for version in 1 2; do
  sed "s/^render:\$/render:\n  label_version: $version/" scenes/lmo_pbr.yaml >"$work/lmo_pbr_v$version.yaml"
  start=$(date +%s.%N)
  "$BUILD_DIR/render/rdpn-render" scenes --recipe "$work/lmo_pbr_v$version.yaml" \
    --models "$MODELS" --out "$work/v$version" --scenes "0:$last" --threads "${2:-2}" >/dev/null
  echo "version $version: scenes 0..$last rendered and written in $(echo "$(date +%s.%N) - $start" | bc) s"
done
/usr/bin/python3 scripts/compare_label_versions.py "$work/v1" "$work/v2" train_pbr
