#!/usr/bin/env bash
# Installs the Debian 12 packages partgrasp needs to build and test.
# Idempotent: apt-get skips what is already installed. Works as root, or through sudo.
set -euo pipefail

packages=(
  # toolchain
  build-essential cmake ninja-build pkg-config
  # engine
  libeigen3-dev libpcl-dev libembree-dev libtbb-dev libopencv-dev zlib1g-dev
  libegl-dev libopengl-dev libgles-dev libegl-mesa0 libgl1-mesa-dri
  # pipeline (graph-cut label optimisation, occupancy octree, collision, planning, robot models)
  libmaxflow-dev liboctomap-dev libfcl-dev libompl-dev liburdfdom-dev libtinyxml-dev
  # physics-checked execution (MuJoCo; its renderer draws over EGL)
  libmujoco-dev
  # bindings and tests
  nlohmann-json3-dev libcli11-dev libgtest-dev libgmock-dev libbenchmark-dev
  pybind11-dev python3-dev python3-numpy python3-pytest
  # batch runs on many machines (bindings/python/examples/dask_batch.py)
  python3-distributed
)

if [ "$(id -u)" -eq 0 ]; then
  sudo_cmd=()
elif command -v sudo >/dev/null 2>&1; then
  sudo_cmd=(sudo)
else
  echo "setup.sh: run as root or install sudo" >&2
  exit 1
fi

# --tests: also what only the test suite needs (Chromium, which draws the plan viewer's page;
# clang and its libFuzzer runtime, for the fuzz harnesses' smoke run).
with_tests=0
[ "${1:-}" = "--tests" ] && with_tests=1
[ "$with_tests" = 1 ] && packages+=(chromium clang libclang-rt-14-dev)

export DEBIAN_FRONTEND=noninteractive
"${sudo_cmd[@]}" apt-get update -q
"${sudo_cmd[@]}" apt-get install -y -q --no-install-recommends "${packages[@]}"

# The plan viewer (bindings/viewer): node and npm bundle three.js into the page. A machine may
# already have Node.js from NodeSource (which bundles npm, and conflicts with Debian's npm).
command -v node >/dev/null 2>&1 ||
  "${sudo_cmd[@]}" apt-get install -y -q --no-install-recommends nodejs
command -v npm >/dev/null 2>&1 ||
  "${sudo_cmd[@]}" apt-get install -y -q --no-install-recommends npm
# The pinned packages of package-lock.json, as the invoking user (not through sudo); skipped when
# they are already installed at the locked versions.
viewer_dir="$(cd "$(dirname "$0")/../bindings/viewer" && pwd)"
if ! cmp -s "$viewer_dir/package-lock.json" "$viewer_dir/node_modules/.package-lock.json.ci" 2>/dev/null; then
  (cd "$viewer_dir" && npm ci --no-audit --no-fund --loglevel=error &&
    cp package-lock.json node_modules/.package-lock.json.ci)
fi
