#!/usr/bin/env bash
# Regenerates the pictures in docs/images from the built binary (bash scripts/build.sh first):
# one contact sheet per synthetic object family (seeds 0-5), a composed scene, and the scene's
# objects recognised against a dataset of generated objects.
set -euo pipefail
cd "$(dirname "$0")/.."
pg=./build/bindings/cli/partgrasp
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
mkdir -p docs/images
$pg synth objects --count 6 --seed 0 --no-meshes --out "$tmp/objects" --sheets docs/images
$pg synth scene --objects 6 --seed 3 --out "$tmp/scene.json" --preview docs/images/scene-6-objects.png
$pg dataset build --from synth --out "$tmp/synth.pgds"
$pg recognize "$tmp/scene.json" --dataset "$tmp/synth.pgds" --out "$tmp/recognized"
cp "$tmp/recognized/truth_vs_recognized.png" docs/images/scene-truth-vs-recognized.png
