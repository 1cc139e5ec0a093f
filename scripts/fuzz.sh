#!/usr/bin/env bash
# Builds the libFuzzer harnesses of the readers with clang (ASan + UBSan) and runs each for
# SECONDS_PER_TARGET (default 60) on a generated seed corpus, then prints, per target, the
# executions and the crashes found. Findings are kept in build-fuzz/findings/<target>/; a
# reproducer is run as  build-fuzz/tests/fuzz/fuzz_<target> FILE.  docs/fuzzing.md says more.
#   scripts/fuzz.sh [SECONDS_PER_TARGET] [TARGET...]
# PARTGRASP_FUZZ_RUNS=N runs N inputs per target instead of a time, and PARTGRASP_FUZZ_SEED=S
# fixes libFuzzer's seed (default: random): with both, a run is repeatable (the test command's
# smoke run uses them).
set -euo pipefail
cd "$(dirname "$0")/.."
seconds="${1:-60}"
shift || true
build=build-fuzz

if [ ! -f "$build/build.ninja" ]; then
  cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release \
    -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ \
    -DPARTGRASP_FUZZ=ON -DPARTGRASP_BUILD_TESTS=OFF -DPARTGRASP_BUILD_BENCH=OFF \
    -DPARTGRASP_CUDA=OFF >/dev/null
fi
ninja -C "$build" fuzz_targets >/dev/null

targets=("$@")
if [ ${#targets[@]} -eq 0 ]; then
  targets=(mesh_off mesh_obj mesh_ply cloud_pcd cloud_ply gzip lzf psb_labels depth_png
    trajectory_json trajectory_csv scene_json pose_text part_dataset urdf)
fi
# Leaks inside libraries partgrasp does not build, each with its reason in the file.
export LSAN_OPTIONS="suppressions=$PWD/scripts/sanitizers/lsan.supp:print_suppressions=0"
seeds="$build/seeds"
rm -rf "$seeds"
"$build/tests/fuzz/fuzz_make_seeds" "$seeds"

printf '%-16s %12s %12s %8s\n' target budget executions crashes
failed=0
for t in "${targets[@]}"; do
  corpus="$build/corpus/$t"
  findings="$build/findings/$t"
  mkdir -p "$corpus" "$findings"
  known=$(find "$findings" -type f | wc -l)  # findings of earlier runs stay; count the new ones
  log="$build/logs/$t.log"
  mkdir -p "$(dirname "$log")"
  # -malloc_limit_mb: no reader may allocate hundreds of MB for a small input (issue: a header
  # claiming 2^40 vertices is refused before allocating). -timeout: a hang is a finding too.
  set +e
  budget=(-max_total_time="$seconds")
  [ -n "${PARTGRASP_FUZZ_RUNS:-}" ] && budget=(-runs="$PARTGRASP_FUZZ_RUNS")
  "$build/tests/fuzz/fuzz_$t" "$corpus" "$seeds/$t" "${budget[@]}" \
    -seed="${PARTGRASP_FUZZ_SEED:-0}" -malloc_limit_mb=512 -rss_limit_mb=2048 -timeout=10 \
    -print_final_stats=1 -artifact_prefix="$findings/" >"$log" 2>&1
  set -e
  runs=$(grep -ao 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' | tail -1 ||
    true)
  crashes=$(($(find "$findings" -type f | wc -l) - known))
  budget_text="${seconds} s"
  [ -n "${PARTGRASP_FUZZ_RUNS:-}" ] && budget_text="${PARTGRASP_FUZZ_RUNS} runs"
  printf '%-16s %12s %12s %8s\n' "$t" "$budget_text" "${runs:-?}" "$crashes"
  [ "$crashes" -eq 0 ] || failed=1
done
exit "$failed"
