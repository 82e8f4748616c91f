#!/usr/bin/env bash
# The main job on the bundled default: set-up, the object database of assets/, a small dataset
# rendered with exact labels from scenes/small.yaml, its verification with a picture report, and
# a short RDPN training run whose loss curves join the report.
#   OUT (default: out/)   where everything is written
#   SEED                  master seed of the dataset (default 1)
#   TRAIN_STEPS           training steps (default 40)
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

# A short training run of the cpu preset on the rendered split (evaluation is not built yet).
echo "== training RDPN (cpu preset) for ${TRAIN_STEPS:-40} steps -> $OUT/train"
rm -rf "$OUT/train"
"$BUILD_DIR/train/rdpn-train" fit --config train/configs/cpu_small.yaml \
  --set "data.splits=[$OUT/dataset/train_pbr]" --set "train.steps=${TRAIN_STEPS:-40}" \
  --set optim.warmup_steps=5 --set train.checkpoint_every=20 --out "$OUT/train"
cp "$OUT/train/losses.png" "$OUT/report/losses.png"
{
  echo
  echo "## Training (cpu preset, ${TRAIN_STEPS:-40} steps)"
  echo
  echo "![loss curves](losses.png)"
  echo
  echo "Log: \`$OUT/train/log.csv\`, checkpoint: \`$OUT/train/checkpoint.pt\`."
} >> "$OUT/report/index.md"
echo "report: $OUT/report/index.md"
