#!/usr/bin/env bash
# Every test, from a fresh Debian 12 machine: install, build, run the whole suite.
# Tests that need ../shared/data (the PSB copy) skip, saying so, when it is absent.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh --tests
bash scripts/build.sh
ctest --test-dir build --output-on-failure --parallel "$(nproc)" --timeout 900
# The readers' fuzz harnesses, a few seconds each, so that they build and run (docs/fuzzing.md).
PARTGRASP_FUZZ_RUNS=20000 PARTGRASP_FUZZ_SEED=1 bash scripts/fuzz.sh
# The kernels' and engine's tests under AddressSanitizer + UndefinedBehaviorSanitizer.
bash scripts/sanitize.sh address kernels engine
