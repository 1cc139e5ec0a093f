#!/usr/bin/env bash
# The main job on built-in data, from a fresh Debian 12 machine: install, build, then
#  1. render a built-in labelled mug into the paper's 40 views (out/demo/render/),
#  2. build a BiSH-PA part dataset from variants of the built-in shapes (out/demo/shapes.pgds),
#  3. categorise and segment an unseen mug against it (out/demo/segment/).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
bash scripts/build.sh
pg=./build/bindings/cli/partgrasp
$pg render builtin:mug --views 40 --out out/demo/render
$pg dataset build --from builtin --out out/demo/shapes.pgds
$pg dataset info out/demo/shapes.pgds
$pg segment --dataset out/demo/shapes.pgds builtin:mug --out out/demo/segment
echo "open out/demo/render/contact_sheet.png and out/demo/segment/segmented_views.png"
