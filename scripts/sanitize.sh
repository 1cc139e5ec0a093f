#!/usr/bin/env bash
# Builds the test suite under a sanitizer and runs it (docs/fuzzing.md, "Sanitizers").
#   scripts/sanitize.sh [address|thread] [LABEL...]
# address (default): AddressSanitizer + UndefinedBehaviorSanitizer (and LeakSanitizer) in
#   build-asan/, every test of the given ctest labels (default: kernels engine pipeline cli).
# thread: ThreadSanitizer in build-tsan/, the tests of the parallel code on oneTBB: the CPU and
#   Embree projectors, ray casting, mesh sampling, normal estimation, the BiSH image search,
#   dataset building, categorisation and segmentation, and a `partgrasp batch` run on two
#   threads. TSan must see inside oneTBB too (Debian's is not instrumented, and every
#   parallel_for then reports races in oneTBB's own task objects), so the first run fetches the
#   source of the installed oneTBB version from Debian (`apt-get source`, through a temporary
#   deb-src list: the system's apt configuration is not touched), builds it with TSan into
#   build-tsan/onetbb/ and runs the tests with it.
# Any report fails the test that produced it (halt_on_error), so the script's exit status is the
# suite's. Known reports from libraries partgrasp does not build are suppressed in
# scripts/sanitizers/*.supp, each with its reason.
set -euo pipefail
cd "$(dirname "$0")/.."
mode="${1:-address}"
shift || true
labels=("$@")
supp="$PWD/scripts/sanitizers"

launcher=()
if command -v ccache >/dev/null 2>&1; then launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache); fi

case "$mode" in
  address)
    build=build-asan
    sanitize=address,undefined
    [ ${#labels[@]} -eq 0 ] && labels=(kernels engine pipeline cli)
    ;;
  thread)
    build=build-tsan
    sanitize=thread
    [ ${#labels[@]} -eq 0 ] && labels=(tsan)
    ;;
  *)
    echo "usage: $0 [address|thread] [LABEL...]" >&2
    exit 2
    ;;
esac

# The installed oneTBB, built with ThreadSanitizer, in build-tsan/onetbb/install (once).
instrumented_onetbb() {
  local root="$PWD/build-tsan/onetbb"
  if [ -f "$root/install/lib/cmake/TBB/TBBConfig.cmake" ]; then return; fi
  local version
  version=$(dpkg-query -W -f='${Version}' libtbb-dev)
  mkdir -p "$root/apt/lists/partial" "$root/src"
  echo "deb-src [signed-by=/usr/share/keyrings/debian-archive-keyring.gpg]" \
    "http://deb.debian.org/debian bookworm main" >"$root/apt/sources.list"
  local apt=(-o "Dir::Etc::SourceList=$root/apt/sources.list" -o Dir::Etc::SourceParts=/dev/null
    -o "Dir::State::Lists=$root/apt/lists")
  echo "sanitize.sh: fetching Debian's oneTBB $version source to build it with TSan"
  apt-get -q "${apt[@]}" update >/dev/null
  (cd "$root/src" && apt-get -q "${apt[@]}" source --download-only "onetbb=$version" >/dev/null)
  tar -xf "$root"/src/onetbb_*.orig.tar.* -C "$root/src"
  cmake -S "$(ls -d "$root"/src/oneTBB-*/)" -B "$root/build" -G Ninja \
    -DCMAKE_BUILD_TYPE=RelWithDebInfo -DTBB_SANITIZE=thread -DTBB_TEST=OFF -DTBB_STRICT=OFF \
    -DTBB_EXAMPLES=OFF -DTBBMALLOC_BUILD=OFF -DCMAKE_INSTALL_PREFIX="$root/install" \
    -DCMAKE_INSTALL_LIBDIR=lib >/dev/null
  cmake --build "$root/build" --target install >/dev/null
}
tbb_option=()
if [ "$mode" = thread ]; then
  instrumented_onetbb
  tbb_option=(-DTBB_DIR="$PWD/build-tsan/onetbb/install/lib/cmake/TBB")
  # Every library that links libtbb.so.12 (OpenCV, PCL) gets the instrumented one.
  export LD_LIBRARY_PATH="$PWD/build-tsan/onetbb/install/lib${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}"
fi

# -O1 without NDEBUG: assertions on, and a third of -O3's compile time under the sanitizers (it
# finds the same errors); the sanitizer flags add -g1 -fno-omit-frame-pointer
# (cmake/partgrasp_options.cmake). No benchmarks, and no Python module (it would need the
# sanitizer runtime preloaded into Python).
cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_FLAGS_RELEASE=-O1 \
  -DCMAKE_C_FLAGS_RELEASE=-O1 "${launcher[@]}" \
  -DPARTGRASP_SANITIZE="$sanitize" -DPARTGRASP_BUILD_BENCH=OFF -DPARTGRASP_BUILD_PYTHON=OFF \
  -DPARTGRASP_CUDA=OFF \
  "${tbb_option[@]}" >/dev/null

# Build only what the chosen labels run: the test programs of each layer label, and the CLI for
# the cli label.
targets=()
for label in "${labels[@]}"; do
  case "$label" in
    kernels | engine | pipeline)
      for src in tests/"$label"/*_test.cpp; do targets+=("${label}_$(basename "$src" .cpp)"); done
      ;;
    cli) targets+=(partgrasp) ;;
    tsan) targets+=(engine_projector_cpu_test engine_projector_embree_test engine_ray_scene_test
      engine_mesh_to_surfels_test engine_normals_test engine_projector_agreement_test
      kernels_image_search_test pipeline_part_dataset_test pipeline_recognition_test
      pipeline_label_optimization_test partgrasp) ;;
    *)
      echo "$0: unknown label '$label' (kernels, engine, pipeline, cli; tsan in thread mode)" >&2
      exit 2
      ;;
  esac
done
# Set before the build too: it runs each test program to list its tests.
# Leak checking is ASan's default; the programs that run Mesa's EGL turn it off themselves
# (tests/support/mesa_leak_check_off.cpp).
export ASAN_OPTIONS="halt_on_error=1:strict_string_checks=1"
export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1:suppressions=$supp/ubsan.supp"
export LSAN_OPTIONS="suppressions=$supp/lsan.supp:print_suppressions=0"
export TSAN_OPTIONS="halt_on_error=1:second_deadlock_stack=1:suppressions=$supp/tsan.supp"
cmake --build "$build" --parallel "$(nproc)" --target "${targets[@]}"


if [ "$mode" = thread ]; then
  # The parallel code's test programs, one after the other, each on every core.
  failed=0
  for t in "${targets[@]}"; do
    [ "$t" = partgrasp ] && continue
    echo "== $t"
    "$build/tests/$t" --gtest_brief=1 || failed=1
  done
  # A batch on two threads: inputs in parallel, each with its own parallel stages.
  echo "== partgrasp batch segment --threads 2"
  work="$build/batch-tsan"
  rm -rf "$work"
  mkdir -p "$work"
  cli="$build/bindings/cli/partgrasp"
  "$cli" dataset build --from builtin --out "$work/ds.pgds" >/dev/null || failed=1
  "$cli" batch segment --dataset "$work/ds.pgds" --threads 2 --out "$work/out" --inputs \
    builtin:mug builtin:torus builtin:box builtin:sphere synth:cup:3 synth:pan:4 || failed=1
  exit "$failed"
fi
label_regex="^($(
  IFS='|'
  echo "${labels[*]}"
))\$"
ctest --test-dir "$build" --output-on-failure --parallel "$(nproc)" --timeout 1800 -L "$label_regex"
