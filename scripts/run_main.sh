#!/usr/bin/env bash
# The main job on the bundled default, end to end: set-up and build, the object database of
# assets/, a training split and a held-out test split rendered with exact labels
# (scenes/small.yaml and scenes/small_test.yaml: other seed, other scenes), their verification,
# a bounded `cpu`-preset training run (train/configs/main_job.yaml: a head phase on exact maps,
# then end-to-end steps), its evaluation (the pose head on the network's own maps, the same head
# on exact maps as a diagnostic, the depth fit with ICP, and the trivial baseline for a floor),
# and one report page: report/index.md.
#   OUT (default out/)        data, training run and evaluations
#   REPORT (default report/)  the report page and its pictures
#   SEED                      master seed of the training split (default 1)
#   HEAD_STEPS                head-phase steps of 32 samples (default 2000: about 2.5 minutes)
#   TRAIN_STEPS               end-to-end steps of 8 samples (default 200: about 1.5 minutes)
set -euo pipefail
cd "$(dirname "$0")/.."
start=$SECONDS
bash scripts/setup.sh
BUILD_DIR="${RDPN_BUILD_DIR:-build}"
OUT="${OUT:-out}"
REPORT="${REPORT:-report}"
STEPS="${TRAIN_STEPS:-200}"
HEAD_STEPS="${HEAD_STEPS:-2000}"
RENDER="$BUILD_DIR/render/rdpn-render"
TRAIN="$BUILD_DIR/train/rdpn-train"
build_done=$SECONDS

echo "== object database from assets/ -> $OUT/dataset/models"
"$RENDER" models --in assets --symmetries assets/symmetries.json --out "$OUT/dataset/models"

echo "== training split: scenes/small.yaml -> $OUT/dataset/train_pbr"
"$RENDER" scenes --recipe scenes/small.yaml --models "$OUT/dataset/models" --out "$OUT/dataset" \
  --seed "${SEED:-1}"
echo "== held-out test split: scenes/small_test.yaml -> $OUT/dataset/test_pbr"
"$RENDER" scenes --recipe scenes/small_test.yaml --models "$OUT/dataset/models" --out "$OUT/dataset"

echo "== contact sheet and label verification -> $REPORT/"
rm -rf "$REPORT"
mkdir -p "$REPORT"
"$RENDER" preview --dataset "$OUT/dataset" --split train_pbr --out "$REPORT/contact_sheet.png"
"$RENDER" verify --dataset "$OUT/dataset" --split train_pbr --report "$REPORT/verify"

echo "== training RDPN (cpu preset): $HEAD_STEPS head-phase steps, $STEPS end-to-end -> $OUT/train"
rm -rf "$OUT/train"
train_start=$SECONDS
"$TRAIN" fit --config train/configs/main_job.yaml \
  --set "data.splits=[$OUT/dataset/train_pbr]" --set "train.steps=$STEPS" \
  --set "head.steps=$HEAD_STEPS" --set train.checkpoint_every=50 --out "$OUT/train"
train_seconds=$(( SECONDS - train_start ))
cp "$OUT/train/losses.png" "$REPORT/losses.png"

echo "== evaluating on the held-out split -> $REPORT/eval, $REPORT/eval_exact_maps," \
  "$REPORT/eval_fit_icp, $REPORT/eval_baseline"
"$TRAIN" eval --checkpoint "$OUT/train/checkpoint.pt" --dataset "$OUT/dataset" --split test_pbr \
  --out "$REPORT/eval" --quiet
"$TRAIN" eval --checkpoint "$OUT/train/checkpoint.pt" --dataset "$OUT/dataset" --split test_pbr \
  --out "$REPORT/eval_exact_maps" --quiet --head-maps exact --no-vsd --overlays 4
"$TRAIN" eval --checkpoint "$OUT/train/checkpoint.pt" --dataset "$OUT/dataset" --split test_pbr \
  --out "$REPORT/eval_fit_icp" --quiet --pose fit --icp --overlays 4
"$TRAIN" eval --baseline "$OUT/dataset/train_pbr" --dataset "$OUT/dataset" --split test_pbr \
  --out "$REPORT/eval_baseline" --quiet --overlays 0

{
  echo "# Main job report"
  echo
  echo "Data: \`scenes/small.yaml\` (training, $(ls "$OUT/dataset/train_pbr" | wc -l) scenes) and"
  echo "\`scenes/small_test.yaml\` (held-out test, $(ls "$OUT/dataset/test_pbr" | wc -l) scenes) of the"
  echo "bundled \`assets/\` models, in \`$OUT/dataset\`. Wall time: set-up and build $build_done s,"
  echo "training $train_seconds s ($HEAD_STEPS head-phase steps of 32 samples, $STEPS end-to-end"
  echo "steps of 8), everything $(( SECONDS - start )) s."
  echo
  echo "## The training data"
  echo
  echo "![contact sheet](contact_sheet.png)"
  echo
  echo "Labels of the first frame: visible masks, anchor regions, residual magnitude, object"
  echo "coordinates (all pictures per frame: [verify/index.md](verify/index.md)):"
  echo
  first=$(ls "$REPORT/verify" | sed -n 's/_regions.png$//p' | head -1)
  for kind in masks regions residual obj_coords; do echo "![$kind](verify/${first}_$kind.png)"; done
  echo
  echo "Label verification:"
  echo
  sed -n '/^| check/,/^$/p' "$REPORT/verify/index.md"
  echo
  echo "## Training (cpu preset: $HEAD_STEPS head-phase steps, then $STEPS end-to-end)"
  echo
  echo "![loss curves](losses.png)"
  echo
  echo "## Held-out accuracy: RDPN's pose head on the network's own maps"
  echo
  sed -n '1p' "$REPORT/eval/metrics.md"
  echo
  sed -n '3,$p' "$REPORT/eval/metrics.md"
  echo
  echo "![ADD(-S) curves](eval/add_curve.png)"
  echo
  echo "Predicted (green) and true (blue) outlines:"
  echo
  echo "![overlays](eval/overlays.jpg)"
  echo
  echo "## The same pose head on exact maps (\`--head-maps exact\`, a diagnostic)"
  echo
  echo "The head reading the ground truth's rendered maps instead of the decoder's: what the head"
  echo "phase taught it. The gap to the section above is the decoder's, which a few hundred"
  echo "end-to-end steps from scratch do not train (see the region and coordinate losses above;"
  echo "train/RESULTS.md has the hour-long LM-O runs):"
  echo
  sed -n '3,$p' "$REPORT/eval_exact_maps/metrics.md"
  echo
  echo "## The same network, its pose fitted to the depth (\`--pose fit --icp\`)"
  echo
  echo "The predicted object coordinates in the predicted mask, fitted to the depth by RANSAC and"
  echo "refined by ICP (README: Training, evaluation and inference):"
  echo
  sed -n '3,$p' "$REPORT/eval_fit_icp/metrics.md"
  echo
  echo "![overlays, fit + ICP](eval_fit_icp/overlays.jpg)"
  echo
  echo "## The trivial baseline (box centre at the median depth, mean training rotation)"
  echo
  sed -n '3,$p' "$REPORT/eval_baseline/metrics.md"
  echo
  echo "Files: BOP results CSV, per-target errors and metrics.json in \`$REPORT/eval/\`; checkpoint"
  echo "and log in \`$OUT/train/\`. A short run from scratch learns little: see the README for"
  echo "longer runs (train/configs/, scripts/accuracy_lmo.sh)."
} > "$REPORT/index.md"
echo "main job done in $(( SECONDS - start )) s; report: $REPORT/index.md"
