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
  libmaxflow-dev liboctomap-dev libfcl-dev libompl-dev liburdfdom-dev
  # bindings and tests
  nlohmann-json3-dev libcli11-dev libgtest-dev libgmock-dev libbenchmark-dev
  pybind11-dev python3-dev python3-numpy python3-pytest
)

if [ "$(id -u)" -eq 0 ]; then
  sudo_cmd=()
elif command -v sudo >/dev/null 2>&1; then
  sudo_cmd=(sudo)
else
  echo "setup.sh: run as root or install sudo" >&2
  exit 1
fi

export DEBIAN_FRONTEND=noninteractive
"${sudo_cmd[@]}" apt-get update -q
"${sudo_cmd[@]}" apt-get install -y -q --no-install-recommends "${packages[@]}"
