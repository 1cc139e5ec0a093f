#!/usr/bin/env bash
# The main job on built-in data, from a fresh Debian 12 machine: install, build, render a
# built-in labelled mug into the paper's 40 views. Output: out/demo/.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
bash scripts/build.sh
./build/bindings/cli/partgrasp render builtin:mug --views 40 --out out/demo
echo "open out/demo/contact_sheet.png"
