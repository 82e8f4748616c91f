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
  for mode in "${MODES[@]}"; do
    read -r rate wait < <(run "$mode" "$round")
    printf '  round %d  head.render=%-6s  %7.1f samples/s  (%.0f %% of step time waiting for data)\n' \
      "$round" "$mode" "$rate" "$(awk -v w="$wait" 'BEGIN { print 100 * w }')"
    total[$mode]=$(awk -v a="${total[$mode]:-0}" -v b="$rate" 'BEGIN { print a + b }')
  done
done
base="${MODES[0]}"
line="mean:"
for mode in "${MODES[@]}"; do
  line+=$(awk -v m="$mode" -v t="${total[$mode]}" -v b="${total[$base]}" -v r="$ROUNDS" -v base="$base" \
    'BEGIN { printf " %s %.1f samples/s (%.2fx %s);", m, t / r, t / b, base }')
done
echo "${line%;}"
echo "load after: $(uptime | sed 's/.*load average: //')"
