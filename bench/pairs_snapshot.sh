#!/usr/bin/env bash
# Writes `isocorr match` outputs for every pair of a pairs list, to compare two builds result for
# result (a refactor must leave them byte-identical):
#   bench/pairs_snapshot.sh OUT_DIR [BINARY] [PAIRS_TSV] [DATA]   (seed 1, default options)
# PAIRS_TSV's paths are relative to DATA (../shared/data), as in ../shared/data/pairs.tsv,
# ../shared/data/partial/pairs.tsv and bench/heldout_pairs.tsv.
#   bench/pairs_snapshot.sh /tmp/before build-old/client/isocorr; bench/pairs_snapshot.sh /tmp/after
#   diff -r --exclude='*.txt' --exclude='*.json' /tmp/before /tmp/after    # pairs files only
# JSON differs in its times; compare it field by field when the result schema is kept.
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:?usage: bench/pairs_snapshot.sh OUT_DIR [BINARY] [PAIRS_TSV] [DATA]}
bin=${2:-build/client/isocorr}
pairs=${3:-../shared/data/pairs.tsv}
data=${4:-../shared/data}
mkdir -p "$out"
tail -n +2 "$pairs" | while IFS=$'\t' read -r src tgt _; do
  name=$(echo "$src-$tgt" | tr '/' '_')
  "$bin" match "$data/$src" "$data/$tgt" --seed 1 --quiet --pairs "$out/$name.pairs" --json "$out/$name.json" \
    > "$out/$name.txt" 2>&1
done
echo "pairs_snapshot: $(ls "$out"/*.pairs | wc -l) pairs written to $out"
