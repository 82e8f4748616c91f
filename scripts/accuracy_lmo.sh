#!/usr/bin/env bash
# Accuracy on held-out LM-O scenes (issue 7; needs the LM-O models at ../shared/data/lmo/models).
#   scripts/accuracy_lmo.sh render      training scenes of scenes/lmo_pbr.yaml (TRAIN_SCENES x 25
#                                       views) -> out/lmo/train_pbr, and the 200 test frames of
#                                       scenes/lmo_pbr_test.yaml (unseen seed and textures)
#                                       -> out/lmo/test_pbr
#   scripts/accuracy_lmo.sh driller     train train/configs/lmo_driller.yaml, then evaluate
#   scripts/accuracy_lmo.sh all         the same for train/configs/lmo_all.yaml (8 objects)
#   scripts/accuracy_lmo.sh driller-head   train/configs/lmo_driller_head.yaml (the head phase
#                                       first), evaluated as `driller` is, and also with the head
#                                       on the exact maps of the test targets (eval/NAME_exact) and
#                                       with the head's pose refined by ICP (eval/NAME_head_icp)
#   scripts/accuracy_lmo.sh curve       accuracy against training minutes of run RUN: every kept
#                                       checkpoint-STEP.pt (train.keep_every) from CURVE_FROM on
#                                       whose STEP is a multiple of CURVE_EVERY (default 1)
#                                       evaluated with each pose of CURVE_POSES ("head lsf";
#                                       also fit, and head_icp / fit_icp for that pose refined
#                                       by ICP): eval/RUN_curve<STEP>_<pose>, table
#                                       eval/RUN_curve.md
#   scripts/accuracy_lmo.sh baseline    the trivial baseline (box centre at the median depth,
#                                       mean training rotation) on the same test frames
#   scripts/accuracy_lmo.sh ablations   the paper's ablations on the driller setting, each with
#                                       the same budget (ABLATION_STEPS steps), then one table:
#                                       runs/ablation<steps>_<name>, eval/ablations<steps>.md
#   scripts/accuracy_lmo.sh ablation-table   only the table (e.g. after ABLATIONS=... lanes)
# Everything is resumable: finished outputs are kept, a training run resumes from its checkpoint.
# Environment: RDPN_BUILD_DIR (build), TRAIN_SCENES (40), THREADS (2), ABLATION_STEPS (600),
# ABLATIONS (ALL_ABLATIONS below), SET (extra --set overrides for driller/all, space separated),
# RUN (the driller run's folder name under out/lmo/runs, default driller; driller_head for
# driller-head).
# Ablations are evaluated without VSD (the table has ADD(-S), AUC and median errors).
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD_DIR="${RDPN_BUILD_DIR:-build}"
RENDER="$BUILD_DIR/render/rdpn-render"
TRAIN="$BUILD_DIR/train/rdpn-train"
MODELS=../shared/data/lmo/models
OUT=out/lmo
THREADS="${THREADS:-2}"
ALL_ABLATIONS="residual plain k_org 2d3d 3d3d anchors4 anchors16 anchors64"
[ -f "$MODELS/models_info.json" ] || { echo "needs the LM-O models at $MODELS" >&2; exit 2; }

render() {
  local last=$(( ${TRAIN_SCENES:-40} - 1 ))
  echo "== training scenes 0..$last of scenes/lmo_pbr.yaml -> $OUT/train_pbr"
  "$RENDER" scenes --recipe scenes/lmo_pbr.yaml --models "$MODELS" --out "$OUT" \
    --scenes "0:$last" --threads "$THREADS"
  echo "== test scenes of scenes/lmo_pbr_test.yaml -> $OUT/test_pbr"
  "$RENDER" scenes --recipe scenes/lmo_pbr_test.yaml --models "$MODELS" --out "$OUT" \
    --threads "$THREADS"
}

# train_and_eval NAME CONFIG [--set k=v ...]: trains (or resumes) into $OUT/runs/NAME, evaluates
# on the test split into $OUT/eval/NAME (the pose head) and $OUT/eval/NAME_fit_icp (the pose
# fitted to the depth: --pose fit --icp), logs the wall times.
train_and_eval() {
  local name=$1 config=$2
  shift 2
  local run="$OUT/runs/$name"
  local resume=()
  [ -f "$run/checkpoint.pt" ] && resume=(--resume)
  local start=$SECONDS
  "$TRAIN" fit --config "$config" --out "$run" --set "train.threads=$THREADS" "$@" "${resume[@]}"
  echo "$name: training wall time $(( SECONDS - start )) s (this invocation)" |
    tee -a "$OUT/times.txt"
  "$TRAIN" eval --checkpoint "$run/checkpoint.pt" --dataset "$OUT" --split test_pbr \
    --models "$MODELS" --out "$OUT/eval/$name" --threads "$THREADS" --quiet ${EVAL_EXTRA:-}
  "$TRAIN" eval --checkpoint "$run/checkpoint.pt" --dataset "$OUT" --split test_pbr \
    --models "$MODELS" --out "$OUT/eval/${name}_fit_icp" --threads "$THREADS" --quiet \
    --pose fit --icp ${EVAL_EXTRA:-}
}

sets() {  # SET="a=b c=d" -> --set a=b --set c=d
  local out=()
  for kv in ${SET:-}; do out+=(--set "$kv"); done
  echo "${out[@]:-}"
}

# ablation_table STEPS: the table of every evaluated ablation run of STEPS steps, with each fit
# compared target by target with the residual run's -> $OUT/eval/ablations<STEPS>.md
ablation_table() {
  python3 scripts/ablation_table.py "$OUT" "$1" "$MODELS/models_info.json" \
    ${ABLATIONS:-$ALL_ABLATIONS} |
    tee "$OUT/eval/ablations$1.md"
}

case "${1:-}" in
  render) render ;;
  driller) train_and_eval "${RUN:-driller}" train/configs/lmo_driller.yaml $(sets) ;;
  all) train_and_eval all train/configs/lmo_all.yaml $(sets) ;;
  driller-head)
    name="${RUN:-driller_head}"
    train_and_eval "$name" train/configs/lmo_driller_head.yaml $(sets)
    for extra in "exact --head-maps exact" "head_icp --pose head --icp"; do
      set -- $extra
      suffix=$1
      shift
      "$TRAIN" eval --checkpoint "$OUT/runs/$name/checkpoint.pt" --dataset "$OUT" \
        --split test_pbr --models "$MODELS" --out "$OUT/eval/${name}_$suffix" \
        --threads "$THREADS" --quiet "$@" ${EVAL_EXTRA:-}
    done
    ;;
  curve)
    name="${RUN:-driller_head}"
    poses="${CURVE_POSES:-head lsf}"
    for checkpoint in "$OUT/runs/$name"/checkpoint-*.pt; do
      step="${checkpoint##*checkpoint-}"
      step="${step%.pt}"
      [ "$step" -ge "${CURVE_FROM:-0}" ] && [ $((step % ${CURVE_EVERY:-1})) -eq 0 ] || continue
      for pose in $poses; do
        folder="$OUT/eval/${name}_curve${step}_$pose"
        [ -f "$folder/metrics.json" ] && continue
        case "$pose" in  # head_icp, fit_icp: that pose refined by ICP
          *_icp) flags=(--pose "${pose%_icp}" --icp) ;;
          *) flags=(--pose "$pose") ;;
        esac
        "$TRAIN" eval --checkpoint "$checkpoint" --dataset "$OUT" --split test_pbr \
          --models "$MODELS" --out "$folder" --threads "$THREADS" --quiet "${flags[@]}" \
          ${EVAL_EXTRA:-}
      done
    done
    python3 scripts/accuracy_curve.py "$OUT" "$name" 8 $poses | tee "$OUT/eval/${name}_curve.md" ;;
  baseline)
    "$TRAIN" eval --baseline "$OUT/train_pbr" --dataset "$OUT" --split test_pbr \
      --models "$MODELS" --out "$OUT/eval/baseline" --quiet ;;
  ablations)
    steps="${ABLATION_STEPS:-600}"
    EVAL_EXTRA=--no-vsd
    declare -A change=(
      [residual]="" [plain]="model.coordinates=plain" [k_org]="model.intrinsics=org"
      [2d3d]="model.correspondences=2d3d" [3d3d]="model.correspondences=3d3d"
      [anchors4]="model.anchors=4 model.recompute_anchors=true"
      [anchors16]="model.anchors=16 model.recompute_anchors=true"
      [anchors64]="model.anchors=64 model.recompute_anchors=true")
    for name in ${ABLATIONS:-$ALL_ABLATIONS}; do
      extra=()
      for setting in ${change[$name]}; do extra+=(--set "$setting"); done
      train_and_eval "ablation${steps}_$name" train/configs/lmo_driller.yaml \
        --set "train.steps=$steps" --set train.checkpoint_every=100 "${extra[@]}"
    done
    ablation_table "$steps" ;;
  ablation-table) ablation_table "${ABLATION_STEPS:-600}" ;;
  *) sed -n '2,24p' "$0"; exit 2 ;;
esac
