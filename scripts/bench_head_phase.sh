#!/usr/bin/env bash
# Head-phase throughput: samples/s of `rdpn-train fit`'s head phase (the pose head alone on exact
# maps of random poses) with only the crop's window traced (head.render: crop, the default)
# against the whole frame traced (head.render: frame), in one run, alternating, so that the
# machine's load falls on both alike. Each figure is the mean of the log's rows after the first
# LOG_SKIP (warm-up); the share of step time waiting for the loader is printed beside it.
#   scripts/bench_head_phase.sh [config=train/configs/lmo_driller_head.yaml] [steps=300] [rounds=2]
# Needs the config's split (for the LM-O driller: scripts/accuracy_lmo.sh render).
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD_DIR="${RDPN_BUILD_DIR:-build}"
if [[ -z "${RDPN_NO_SETUP:-}" ]]; then bash scripts/setup.sh >/dev/null; fi
CONFIG="${1:-train/configs/lmo_driller_head.yaml}"
STEPS="${2:-300}"
ROUNDS="${3:-2}"
LOG_EVERY=10
LOG_SKIP="${LOG_SKIP:-5}"
OUT="$(mktemp -d)"
trap 'rm -rf "$OUT"' EXIT

# run MODE ROUND: one head phase of STEPS steps; prints "samples/s wait-share".
run() {
  local dir="$OUT/$1_$2"
  "$BUILD_DIR/train/rdpn-train" fit --config "$CONFIG" --out "$dir" \
    --set "head.steps=$STEPS" --set train.steps=0 --set "head.render=$1" \
    --set "train.log_every=$LOG_EVERY" --set "train.checkpoint_every=100000" >/dev/null 2>&1
  awk -F, -v skip="$LOG_SKIP" 'NR == 1 { for (i = 1; i <= NF; ++i) col[$i] = i; next }
    NR - 1 > skip { s += $col["samples_per_s"]; w += $col["data_wait_share"]; n++ }
    END { if (n == 0) exit 1; printf "%.1f %.3f\n", s / n, w / n }' "$dir/log.csv"
}

echo "head phase of $CONFIG, $STEPS steps per run, $(nproc) cores, load: $(uptime | sed 's/.*load average: //')"
declare -A total
for round in $(seq 1 "$ROUNDS"); do
  for mode in frame crop; do
    read -r rate wait < <(run "$mode" "$round")
    printf '  round %d  head.render=%-5s  %7.1f samples/s  (%.0f %% of step time waiting for data)\n' \
      "$round" "$mode" "$rate" "$(awk -v w="$wait" 'BEGIN { print 100 * w }')"
    total[$mode]=$(awk -v a="${total[$mode]:-0}" -v b="$rate" 'BEGIN { print a + b }')
  done
done
awk -v c="${total[crop]}" -v f="${total[frame]}" -v r="$ROUNDS" 'BEGIN {
  printf "mean: crop %.1f samples/s, frame %.1f samples/s: crop / frame = %.2fx\n", c / r, f / r, c / f }'
echo "load after: $(uptime | sed 's/.*load average: //')"
