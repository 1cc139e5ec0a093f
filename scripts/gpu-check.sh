#!/usr/bin/env bash
# The GPU check of issue 12: the CUDA BiSH search and the EGL device platform on an NVIDIA GPU,
# against the CPU paths, with a benchmark table.
#
#   bash scripts/gpu-check.sh prepare   # on a build machine (Debian 12, after scripts/build.sh)
#   bash scripts/gpu-check.sh           # on the GPU machine; here the GPU parts skip, saying why
#
# The GPU machine has CUDA, CMake and a compiler but none of partgrasp's other dependencies and
# no network, so `prepare` gathers what the check needs into .gpu-check/ (git-ignored; the
# device tool carries it): Debian's packages of TBB, Eigen, the EGL/OpenGL headers and glvnd, and
# GoogleTest's source, unpacked; the slab images of every PSB category and the Cup images' labels
# (from ../shared, which does not travel), exported by the main build; and this machine's 2-core
# CPU figures.
#
# The check then builds tests/gpu (a standalone CMake project: the kernels with the CUDA search,
# the projection part of the engine, the GPU tests and the benchmark) and runs
#   kernels_flat_bank_test     the per-pair device code on the host, against bish()
#   kernels_cuda_search_test   CUDA = CPU search on 40 000 random pairs x 8 option sets, and
#                              the sub-bank and reverse searches against their definitions
#   kernels_label_transfer_test the CUDA label transfer = transfer_labels() on random batches
#                              (and the CPU transfer against its definitions)
#   gpu_psb_search_test        CUDA = CPU search on PSB images (1520 x 13 680 pairs), and the
#                              CUDA label transfer = transfer_labels() on 80 PSB Cup views
#   engine_projector_egl_test  the EGL backend (device platform on NVIDIA) against the CPU
#   engine_projector_cuda_test the CUDA splatter = its passes on the host, bit for bit (5 scenes,
#                              40 views each, and 50 000 surfels), and against the CPU
#   gpu_bench                  pairs/s, projection and label transfer times, CPU side on 2
#                              threads
# Logs (build.log, tests.log) and the benchmark's table and JSON go to $OUT when it is set (the
# device tool, which brings back at most 8 files), else to build-gpu/.
set -uo pipefail
cd "$(dirname "$0")/.."
root_dir="$PWD"
dir=.gpu-check

prepare() {
  set -e
  mkdir -p "$dir/debs" "$dir/root"
  local packages=(libtbb-dev libtbb12 libtbbmalloc2 libtbbbind-2-5 libhwloc15 libeigen3-dev googletest
    libegl-dev libgl-dev libgles-dev libglx-dev libopengl-dev libglvnd-dev
    libegl1 libglvnd0 libopengl0 libgl1 libglx0 libgles2)
  if ! (cd "$dir/debs" && apt-get download "${packages[@]}" >/dev/null 2>&1); then
    echo "gpu-check: apt-get download failed; running apt-get update first"
    local sudo=()
    [ "$(id -u)" -ne 0 ] && sudo=(sudo)
    "${sudo[@]}" apt-get update >/dev/null
    (cd "$dir/debs" && apt-get download "${packages[@]}" >/dev/null)
  fi
  for f in "$dir"/debs/*.deb; do dpkg -x "$f" "$dir/root"; done
  # The runtime libraries alone, for unpacking into / on the GPU machine (the device tool's
  # advice: its image has no glvnd loader).
  mkdir -p "$dir/gl"
  for p in libegl1 libglvnd0 libopengl0 libgl1 libglx0 libgles2; do
    cp "$dir"/debs/${p}_*.deb "$dir/gl/"
  done

  local shared="${PARTGRASP_SHARED_DIR:-$root_dir/../shared}"
  if [ ! -f build/build.ninja ]; then
    echo "gpu-check: run scripts/build.sh first (prepare uses the main build)" >&2
    exit 1
  fi
  ninja -C build gpu_export_psb_bank gpu_bench >/dev/null
  if [ -f "$shared/data/psb/categories.tsv" ]; then
    # shellcheck disable=SC2046
    build/tests/gpu_export_psb_bank "$shared/data/psb" "$dir/psb.bank" --labels Cup \
      $(tail -n +2 "$shared/data/psb/categories.tsv" | cut -f1)
    build/tests/gpu_bench --psb-bank "$dir/psb.bank" --threads 2 --json "$dir/cpu-2core.json" \
      >"$dir/cpu-2core.md"
  else
    echo "gpu-check: no PSB copy at $shared/data/psb: the PSB GPU test will skip"
    build/tests/gpu_bench --threads 2 --json "$dir/cpu-2core.json" >"$dir/cpu-2core.md"
  fi
  echo "gpu-check: prepared $dir ($(du -sh "$dir" | cut -f1)); this machine's figures:"
  cat "$dir/cpu-2core.md"
}

check() {
  local out="${OUT:-$root_dir/build-gpu}"
  mkdir -p "$out"
  local start=$SECONDS failed=0
  echo "== machine"
  nvidia-smi -L 2>/dev/null || echo "nvidia-smi: not found (no GPU here)"
  nproc

  # The carried packages, when prepared; else the system's.
  local prefix=() gtest=/usr/src/googletest
  if [ -d "$dir/root/usr" ]; then
    prefix=(-DCMAKE_PREFIX_PATH="$root_dir/$dir/root/usr")
    gtest="$root_dir/$dir/root/usr/src/googletest"
    export LD_LIBRARY_PATH="$root_dir/$dir/root/usr/lib/x86_64-linux-gnu${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}"
  fi
  # NVIDIA's EGL: glvnd in /, its vendor file from the driver's folder.
  if command -v nvidia-smi >/dev/null 2>&1 && [ "$(id -u)" -eq 0 ] && [ -d "$dir/gl" ] &&
    ! ldconfig -p | grep -q 'libEGL.so.1 '; then
    for f in "$dir"/gl/*.deb; do dpkg -x "$f" /; done
    ldconfig
  fi
  local d
  for d in /usr/local/nvidia/lib64 /usr/local/nvidia/lib; do  # the driver's libraries (EGL, CUDA)
    [ -d "$d" ] && export LD_LIBRARY_PATH="${LD_LIBRARY_PATH:+$LD_LIBRARY_PATH:}$d"
  done
  local vendor=/usr/local/nvidia/share/glvnd/egl_vendor.d/10_nvidia.json
  [ -f "$vendor" ] && export __EGL_VENDOR_LIBRARY_FILENAMES="$vendor"
  # On an NVIDIA machine the EGL test must find the GPU's device platform, not a software one.
  command -v nvidia-smi >/dev/null 2>&1 && export PARTGRASP_EXPECT_EGL_NVIDIA=1

  local cuda=()
  if [ -x /usr/local/cuda/bin/nvcc ]; then
    cuda=(-DCMAKE_CUDA_COMPILER=/usr/local/cuda/bin/nvcc)
  elif ! command -v nvcc >/dev/null 2>&1; then
    cuda=(-DGPU_CHECK_CUDA=OFF)
    echo "gpu-check: no nvcc: the CUDA search is not built"
  fi

  echo "== build (tests/gpu -> build-gpu)"
  export CMAKE_POLICY_VERSION_MINIMUM=3.5  # GoogleTest 1.12's minimum, for CMake 4
  local generator=(-G Ninja)
  command -v ninja >/dev/null 2>&1 || generator=(-G "Unix Makefiles")
  cmake --version | head -1
  if ! cmake -S tests/gpu -B build-gpu "${generator[@]}" -DCMAKE_BUILD_TYPE=Release \
    -DGTEST_SOURCE_DIR="$gtest" "${prefix[@]}" "${cuda[@]}" >"$out/build.log" 2>&1 ||
    ! cmake --build build-gpu --parallel "$(nproc)" >>"$out/build.log" 2>&1; then
    tail -40 "$out/build.log"
    echo "gpu-check: FAILED to build"
    return 1
  fi
  echo "built in $((SECONDS - start)) s"

  echo "== tests"
  # One log for all tests (the device tool brings back at most 8 files).
  local t log="$out/tests.log"
  : >"$log"
  for t in kernels_flat_bank_test kernels_cuda_search_test kernels_label_transfer_test \
    gpu_psb_search_test engine_projector_egl_test engine_projector_cuda_test; do
    echo "######## $t" >>"$log"
    local one="build-gpu/$t.log"
    # A time limit each: a hung driver call must not spend the machine's few minutes.
    PARTGRASP_GPU_PSB_BANK="$root_dir/$dir/psb.bank" timeout -k 5 150 build-gpu/$t >"$one" 2>&1
    local rc=$?
    if [ $rc -eq 0 ]; then
      echo "$t: passed ($(grep -c '^\[       OK \]' "$one") ok," \
        "$(grep -cE '^\[  SKIPPED \] [A-Za-z].* \([0-9]+ ms\)$' "$one") skipped)"
    else
      echo "$t: FAILED (exit $rc$([ $rc -eq 124 ] && echo ', timed out after 150 s'))"
      grep -E 'Failure|FAILED|Skipped' -A3 "$one" | head -30
      failed=1
    fi
    grep -E '^\[ (egl|psb|passes/cpu) \]|no GPU: ' "$one" | sort -u | head -8
    cat "$one" >>"$log"
  done

  echo "== benchmark"
  local bank=()
  [ -f "$dir/psb.bank" ] && bank=(--psb-bank "$root_dir/$dir/psb.bank")
  timeout -k 5 150 build-gpu/gpu_bench "${bank[@]}" --threads 2 --json "$out/gpu-bench.json" | tee "$out/gpu-bench.md" ||
    failed=1
  if [ -f "$dir/cpu-2core.json" ]; then
    echo
    echo "The 2-core build machine's CPU figures (prepare):"
    cp "$dir/cpu-2core.json" "$out/cpu-2core.json"
    sed -n '/^| what/,/^$/p' "$dir/cpu-2core.md"
    # Issue 12's ratios are against that machine, not against this one's CPU.
    python3 - "$out/gpu-bench.json" "$dir/cpu-2core.json" <<'PY' || true
import json, sys
gpu, cpu = (json.load(open(f)) for f in sys.argv[1:3])
def ratio(g, c):
    return f"{g / c:.3g}x" if g > 0 and c > 0 else "not measured"
print("\nAgainst the 2-core build machine:")
print(f"- search, {gpu['search']['queries']} x {gpu['search']['bank_images']}:",
      ratio(gpu["search"]["gpu_pairs_per_s"], cpu["search"]["cpu_pairs_per_s"]), "(target 20x)")
for key in ("per_sub_bank", "reverse"):
    if key in gpu and key in cpu:
        print(f"- search, {key}:", ratio(gpu[key]["gpu_pairs_per_s"], cpu[key]["cpu_pairs_per_s"]))
splat = cpu["projection"]["cpu_ms"]
for backend in ("egl", "cuda"):
    ms = gpu["projection"].get(backend + "_ms", 0)
    print(f"- projection, 40 views, {backend}:", ratio(splat, ms) if ms > 0 else "not measured",
          "(target 10x)")
if "transfer" in gpu and "transfer" in cpu and cpu["transfer"]["views"] > 0:
    ms = gpu["transfer"]["gpu_ms"]
    print(f"- label transfer, {cpu['transfer']['views']} PSB views:",
          ratio(cpu["transfer"]["cpu_ms"], ms) if ms > 0 else "not measured")
PY
  fi
  echo "gpu-check: $([ $failed -eq 0 ] && echo passed || echo FAILED) in $((SECONDS - start)) s"
  return $failed
}

case "${1:-check}" in
  prepare) prepare ;;
  check) check ;;
  *)
    echo "usage: bash scripts/gpu-check.sh [prepare|check]" >&2
    exit 2
    ;;
esac
