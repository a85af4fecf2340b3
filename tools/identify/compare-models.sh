#!/bin/sh
# Exp A/B/C with the identified model against the matched model, per drawn plant:
#   tools/identify/compare-models.sh BUILD DIR SEEDS...
# DIR holds gazestab-identify-sweep --out-dir's plant-N-identified.toml / plant-N-matched.toml.
# Prints: seed experiment condition reduction(identified) reduction(matched) difference.
set -eu
build=$1; dir=$2; shift 2
echo "seed exp condition identified_pct matched_pct diff"
for seed in "$@"; do
  for exp in A B C; do
    # seed, condition and reduction_pct (columns 1, 2, 4) of each run, comments and header dropped
    "$build/bin/gazestab-slip" --exp "$exp" --seeds "$seed" --config "$dir/plant-$seed-identified.toml" |
      awk 'NR > 1 && !/^#/ {print $1, $2, $4}' > "$dir/.id"
    "$build/bin/gazestab-slip" --exp "$exp" --seeds "$seed" --config "$dir/plant-$seed-matched.toml" |
      awk 'NR > 1 && !/^#/ {print $4}' > "$dir/.mt"
    paste -d' ' "$dir/.id" "$dir/.mt" | awk -v e="$exp" '{printf "%s %s %s %.1f %.1f %+.1f\n", $1, e, $2, $3, $4, $3 - $4}'
  done
done
rm -f "$dir/.id" "$dir/.mt"
