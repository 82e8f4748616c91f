#!/usr/bin/env bash
# End-to-end training throughput against the loader's frame cache: samples/s of `rdpn-train fit`'s
# end-to-end steps (no head phase) with each data.cache_frames (decoded frames kept in memory:
# 7.1 MB each at VGA), in one run, alternating, so that the machine's load falls on all alike.
# A frame not in the cache is read again (rgb and depth PNGs, label EXR) on the same two cores
# the network trains on. Each figure is the mean of the log's rows after the first SKIP steps
# (by then a cache that holds the whole split has every frame); peak RSS beside it; the last line
# gives each setting's rate against the first one's.
#   scripts/bench_frame_cache.sh [config=train/configs/lmo_driller_head.yaml] [steps=300]
#                                [rounds=2] [caches="64 1000"]
# Needs the config's split (for the LM-O driller: scripts/accuracy_lmo.sh render).
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/alternate_rounds.sh
BUILD_DIR="${RDPN_BUILD_DIR:-build}"
if [[ -z "${RDPN_NO_SETUP:-}" ]]; then bash scripts/setup.sh >/dev/null; fi
CONFIG="${1:-train/configs/lmo_driller_head.yaml}"
STEPS="${2:-300}"
ROUNDS="${3:-2}"
read -r -a CACHES <<<"${4:-64 1000}"
SKIP="${SKIP:-150}"
OUT="$(mktemp -d)"
trap 'rm -rf "$OUT"' EXIT

# run CACHE ROUND: STEPS end-to-end steps; prints their samples/s and the run's peak RSS.
run() {
  local dir="$OUT/$1_$2"
  /usr/bin/time -f "%M" -o "$dir.rss" "$BUILD_DIR/train/rdpn-train" fit --config "$CONFIG" \
    --out "$dir" --set head.steps=0 --set "train.steps=$STEPS" --set "data.cache_frames=$1" \
    --set train.log_every=10 --set train.checkpoint_every=100000 >/dev/null 2>&1
  awk -F, -v skip="$SKIP" -v rss="$(cat "$dir.rss")" \
    'NR == 1 { for (i = 1; i <= NF; ++i) col[$i] = i; next }
    $col["step"] > skip { s += $col["samples_per_s"]; n++ }
    END { if (n == 0) exit 1; printf "%.2f peak RSS %.0f MB\n", s / n, rss / 1024 }' "$dir/log.csv"
}

echo "end-to-end steps of $CONFIG, $STEPS per run (rows after step $SKIP), $(nproc) cores, load: $(uptime | sed 's/.*load average: //')"
alternate_rounds "$ROUNDS" data.cache_frames run "${CACHES[@]}"
echo "load after: $(uptime | sed 's/.*load average: //')"
