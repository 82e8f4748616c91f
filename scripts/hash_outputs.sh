#!/usr/bin/env bash
# Hashes what rdpn-render writes for fixed seeds, so a refactoring can show it changed no byte:
# the object database of assets/, two scenes of every recipe in scenes/, the flying scenes of
# `scenes --models`, and `labels` (both visibility rules) on the real LM-O conformance frames.
#   bash scripts/hash_outputs.sh BUILD_DIR OUT_DIR   -> OUT_DIR/hashes.txt (path  sha256), printed
# Run it before and after a change and diff the two hashes.txt files.
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD="${1:?usage: hash_outputs.sh BUILD_DIR OUT_DIR}"
OUT="${2:?usage: hash_outputs.sh BUILD_DIR OUT_DIR}"
RENDER="$BUILD/render/rdpn-render"
SHARED="${RDPN_SHARED_DIR:-../shared}"
rm -rf "$OUT"
mkdir -p "$OUT"
"$RENDER" models --in assets --symmetries assets/symmetries.json --out "$OUT/data/models" >/dev/null
for recipe in scenes/*.yaml; do
  name=$(basename "$recipe" .yaml)
  models="$OUT/data/models"
  case "$name" in small*) ;; *) models="$SHARED/data/lmo/models" ;; esac
  [ -d "$models" ] || { echo "skip $name: $models absent"; continue; }
  "$RENDER" scenes --recipe "$recipe" --models "$models" --out "$OUT/$name" --scenes 0:1 \
    --seed 7 --threads 2 >/dev/null
done
"$RENDER" scenes --models "$OUT/data/models" --out "$OUT/flying_cli" --split train_synt \
  --scenes 2 --views 2 --seed 3 --threads 2 >/dev/null
if [ -d "$SHARED/data/lmo/conformance" ]; then
  for rule in bop19 partition; do
    mkdir -p "$OUT/labels_$rule"
    cp -r "$SHARED/data/lmo/conformance/." "$OUT/labels_$rule/"
    chmod -R u+w "$OUT/labels_$rule"
    "$RENDER" labels --dataset "$OUT/labels_$rule" --split test --models "$SHARED/data/lmo/models" \
      --visibility "$rule" --overwrite --threads 2 >/dev/null
  done
fi
(cd "$OUT" && find . -type f ! -name hashes.txt | LC_ALL=C sort | xargs sha256sum) > "$OUT/hashes.txt"
echo "$(wc -l < "$OUT/hashes.txt") files hashed -> $OUT/hashes.txt"
