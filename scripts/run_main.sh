#!/usr/bin/env bash
# The main job on the bundled default: set-up, the object database of assets/, a small dataset
# rendered with exact labels, and its verification with a picture report.
#   OUT (default: out/)   where everything is written
#   SCENES, VIEWS, SEED   size and seed of the dataset (defaults 4, 5, 1)
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
BUILD_DIR="${RDPN_BUILD_DIR:-build}"
OUT="${OUT:-out}"
RENDER="$BUILD_DIR/render/rdpn-render"

echo "== object database from assets/ -> $OUT/dataset/models"
"$RENDER" models --in assets --symmetries assets/symmetries.json --out "$OUT/dataset/models"

echo "== rendering ${SCENES:-4} scenes x ${VIEWS:-5} views -> $OUT/dataset/train_synt"
"$RENDER" scenes --models "$OUT/dataset/models" --out "$OUT/dataset" --split train_synt \
  --scenes "${SCENES:-4}" --views "${VIEWS:-5}" --objects 3:5 --seed "${SEED:-1}"

echo "== verifying the labels -> $OUT/report"
"$RENDER" verify --dataset "$OUT/dataset" --split train_synt --report "$OUT/report"
echo "report: $OUT/report/index.md"
