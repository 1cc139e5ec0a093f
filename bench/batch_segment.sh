#!/usr/bin/env bash
# Batch segmentation on the labelled PSB with P1 (issue 11): clouds per second at --threads 1
# and --threads 2, peak memory, and the memory-mapped dataset's open time and residency when two
# processes share it. Writes a JSON report (default build/bench/batch_segment.json) and prints it.
#   bench/batch_segment.sh [BUILD_DIR] [REPORT]
# Needs ../shared/data/psb (skips, saying so, without it). The dataset: P1, the 16 semantic
# categories of Table II, the models of folds 1-3 (build/bench/psb-p1.pgds, reused); the
# queries: their fold-0 models (80 clouds).
set -euo pipefail
cd "$(dirname "$0")/.."
build="${1:-build}"
report="${2:-$build/bench/batch_segment.json}"
exe="$build/bindings/cli/partgrasp"
psb="${PARTGRASP_SHARED_DIR:-../shared}/data/psb"
if [ ! -f "$psb/folds.tsv" ]; then
  echo "SKIPPED: $psb not present"
  exit 0
fi
work="$build/bench/batch"
mkdir -p "$work"
mapfile -t categories < <(awk -F'\t' 'NR > 1 && $2 == 1 { print $1 }' "$psb/categories.tsv")
train=() test=()
while IFS=$'\t' read -r model category fold; do
  for c in "${categories[@]}"; do
    [ "$category" = "$c" ] || continue
    if [ "$fold" = 0 ]; then test+=("$psb/$c/$model.off.gz"); else train+=("$model"); fi
  done
done < <(tail -n +2 "$psb/folds.tsv")
dataset="$build/bench/psb-p1.pgds"
if [ ! -f "$dataset" ]; then
  models=$(IFS=,; echo "${train[*]}")
  cats=$(IFS=,; echo "${categories[*]}")
  "$exe" dataset build --from "$psb" --params P1 --categories "$cats" --models "$models" \
    --out "$dataset"
fi
printf '%s\n' "${test[@]}" > "$work/inputs.txt"

# Each setting runs three times; the median is reported (this machine's timings vary by 10 %).
# One run: prints "seconds peak_kb" (the batch's own wall time, /usr/bin/time's max RSS).
run() {
  local threads=$1 out=$2
  rm -rf "$out"
  /usr/bin/time -f '%M' -o "$work/time.txt" "$exe" batch segment --dataset "$dataset" \
    --inputs "$work/inputs.txt" --out "$out" --threads "$threads" > "$work/log.txt"
  local seconds
  seconds=$(grep -o 'failed; [0-9.]* s' "$work/log.txt" | grep -o '[0-9.]*' | tail -1)
  echo "$seconds $(cat "$work/time.txt")"
}
# The median of three runs, and the largest peak: "seconds peak_kb".
median_run() {
  local threads=$1 out=$2
  for i in 1 2 3; do run "$threads" "$out"; done | sort -n | awk '
    { s[NR] = $1; if ($2 > peak) peak = $2 } END { print s[2], peak }'
}
run 2 "$work/warm" > /dev/null  # the inputs into the page cache, so every run reads them warm
read -r s1 peak1 < <(median_run 1 "$work/t1")
read -r s2 peak2 < <(median_run 2 "$work/t2")
n=${#test[@]}

# Two processes at once, one shard each, sharing the mapped dataset.
rm -rf "$work/shared"
for shard in 0 1; do
  "$exe" batch segment --dataset "$dataset" --inputs "$work/inputs.txt" --out "$work/shared" \
    --shard "$shard/2" --threads 1 > "$work/shard$shard.txt" &
done
wait
dataset_line() { grep '^dataset ' "$work/$1"; }
open_s=$(dataset_line shard0.txt | grep -o 'checked in [0-9.]*' | grep -o '[0-9.]*$')
resident=$(dataset_line shard0.txt | grep -o '; [0-9.]* MB of it resident' | grep -o '[0-9.]*')
counted=$(dataset_line shard0.txt | grep -o '[0-9.]* MB counted' | grep -o '[0-9.]*')
file_mb=$(awk -v b="$(stat -c %s "$dataset")" 'BEGIN { printf "%.1f", b / 1048576 }')

mkdir -p "$(dirname "$report")"
python3 - "$report" <<PY
import json, sys
r = {
    "benchmark": "batch segment, PSB, P1",
    "dataset": {"file": "$dataset", "categories": ${#categories[@]}, "train_models": ${#train[@]},
                "size_mb": $file_mb},
    "clouds": $n,
    "threads_1": {"seconds": $s1, "clouds_per_s": $n / $s1, "peak_rss_mb": $peak1 / 1024},
    "threads_2": {"seconds": $s2, "clouds_per_s": $n / $s2, "peak_rss_mb": $peak2 / 1024},
    "speedup_1_to_2": $s1 / $s2,
    "two_processes_sharing_the_dataset": {
        "open_s": $open_s, "dataset_resident_mb_per_process": $resident,
        "dataset_proportional_mb_per_process": $counted},
}
json.dump(r, open(sys.argv[1], "w"), indent=2)
print(json.dumps(r, indent=2))
PY
