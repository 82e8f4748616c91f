#!/usr/bin/env bash
# The main job on the bundled default: set-up, the object database of assets/, a small dataset
# rendered with exact labels, and its verification with a picture report.
#   OUT (default: out/)   where everything is written
#   SEED                  master seed of the dataset (default 1)
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
BUILD_DIR="${RDPN_BUILD_DIR:-build}"
OUT="${OUT:-out}"
RENDER="$BUILD_DIR/render/rdpn-render"

echo "== object database from assets/ -> $OUT/dataset/models"
"$RENDER" models --in assets --symmetries assets/symmetries.json --out "$OUT/dataset/models"

echo "== rendering scenes/small.yaml (physics drops in a room, PBR shading) -> $OUT/dataset/train_pbr"
"$RENDER" scenes --recipe scenes/small.yaml --models "$OUT/dataset/models" --out "$OUT/dataset" \
  --seed "${SEED:-1}"

echo "== contact sheet -> $OUT/report/contact_sheet.png"
mkdir -p "$OUT/report"
"$RENDER" preview --dataset "$OUT/dataset" --split train_pbr --out "$OUT/report/contact_sheet.png"

echo "== verifying the labels -> $OUT/report"
"$RENDER" verify --dataset "$OUT/dataset" --split train_pbr --report "$OUT/report"
echo "report: $OUT/report/index.md"
