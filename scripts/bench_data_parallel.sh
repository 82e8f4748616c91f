#!/usr/bin/env bash
# Data-parallel benchmark (train/training/distributed.h): samples per second of `rdpn-train fit`
# on the `cpu` preset (train/configs/cpu_small.yaml) for 1 process x 2 threads against
# 2 processes x 1 thread (--nproc 2, Gloo all-reduce over loopback), on a small split rendered
# from assets/, in one run; the ratio, and the share of the two-process run's time spent in the
# collectives.
#   scripts/bench_data_parallel.sh [steps=30] [batch=8]
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD_DIR="${RDPN_BUILD_DIR:-build}"
if [[ -z "${RDPN_NO_SETUP:-}" ]]; then bash scripts/setup.sh >/dev/null; fi
STEPS="${1:-30}"
BATCH="${2:-8}"
WORK="$(mktemp -d)"
trap 'rm -rf "$WORK"' EXIT
"$BUILD_DIR/render/rdpn-render" models --in assets --symmetries assets/symmetries.json \
  --out "$WORK/models" >/dev/null
"$BUILD_DIR/render/rdpn-render" scenes --models "$WORK/models" --out "$WORK" --scenes 4 \
  --views 4 --seed 1 >/dev/null 2>&1
common=(fit --config train/configs/cpu_small.yaml --set "data.splits=[$WORK/train_synt]"
  --set "train.steps=$STEPS" --set "train.batch_size=$BATCH" --set train.checkpoint_every=100000
  --set optim.warmup_steps=0)
run() {  # name, extra arguments...
  local name="$1"
  shift
  "$BUILD_DIR/train/rdpn-train" "${common[@]}" --out "$WORK/$name" "$@" 2>/dev/null |
    tee "$WORK/$name.txt" >/dev/null
  sed -n 's/.*: \([0-9.]*\) samples\/s.*/\1/p' "$WORK/$name.txt"
}
one=$(run one --set train.threads=2 --set train.loader_threads=2)
two=$(run two --nproc 2 --set train.threads=1 --set train.loader_threads=1)
share=$(sed -n 's/data-parallel: \([0-9.]*\) %.*/\1/p' "$WORK/two.txt")
echo "data-parallel benchmark: cpu preset, batch $BATCH, $STEPS steps, $(nproc) cores"
printf "%-26s %12s\n" "run" "samples/s"
printf "%-26s %12s\n" "1 process x 2 threads" "$one"
printf "%-26s %12s\n" "2 processes x 1 thread" "$two"
python3 -c "print('ratio (2 x 1) / (1 x 2): %.2f; collectives: %s %% of the 2-process time' % ($two / $one, '$share'))"
