#!/usr/bin/env bash
# Head-phase throughput: samples/s of `rdpn-train fit`'s head phase (the pose head alone on exact
# maps of random poses) with each way of tracing a sample (head.render: sparse, the default, only
# the pixels the head's maps read; crop, the window the crop reads; frame, the whole image), in
# one run, alternating, so that the machine's load falls on all alike. Each figure is the mean of
# the log's rows after the first LOG_SKIP (warm-up); the share of step time waiting for the
# loader is printed beside it; the last line gives each mode's rate against the first mode's.
#   scripts/bench_head_phase.sh [config=train/configs/lmo_driller_head.yaml] [steps=300] [rounds=2]
#                               [modes="crop sparse"]
# Needs the config's split (for the LM-O driller: scripts/accuracy_lmo.sh render).
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/alternate_rounds.sh
BUILD_DIR="${RDPN_BUILD_DIR:-build}"
if [[ -z "${RDPN_NO_SETUP:-}" ]]; then bash scripts/setup.sh >/dev/null; fi
CONFIG="${1:-train/configs/lmo_driller_head.yaml}"
STEPS="${2:-300}"
ROUNDS="${3:-2}"
read -r -a MODES <<<"${4:-crop sparse}"
LOG_EVERY=10
LOG_SKIP="${LOG_SKIP:-5}"
OUT="$(mktemp -d)"
trap 'rm -rf "$OUT"' EXIT

# run MODE ROUND: one head phase of STEPS steps; prints its samples/s and the share of step time
# waiting for data.
run() {
  local dir="$OUT/$1_$2"
  "$BUILD_DIR/train/rdpn-train" fit --config "$CONFIG" --out "$dir" \
    --set "head.steps=$STEPS" --set train.steps=0 --set "head.render=$1" \
    --set "train.log_every=$LOG_EVERY" --set "train.checkpoint_every=100000" >/dev/null 2>&1
  awk -F, -v skip="$LOG_SKIP" 'NR == 1 { for (i = 1; i <= NF; ++i) col[$i] = i; next }
    NR - 1 > skip { s += $col["samples_per_s"]; w += $col["data_wait_share"]; n++ }
    END { if (n == 0) exit 1
      printf "%.2f (%.0f %% of step time waiting for data)\n", s / n, 100 * w / n }' "$dir/log.csv"
}

echo "head phase of $CONFIG, $STEPS steps per run, $(nproc) cores, load: $(uptime | sed 's/.*load average: //')"
alternate_rounds "$ROUNDS" head.render run "${MODES[@]}"
echo "load after: $(uptime | sed 's/.*load average: //')"
