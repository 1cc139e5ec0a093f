#!/usr/bin/env bash
# The main job on built-in data, from a fresh Debian 12 machine: install, build, then
#  0. `partgrasp demo`: "grasp the mug by its handle" on a generated scene — scan, fusion,
#     clusters, recognition, grasps, arm motion, simulated execution — with the report, the
#     viewer page and the JSON result in out/demo/plan/,
#  1. generate 10 labelled members of each object family (out/demo/objects/, the reference's
#     layout) and a picture of each family (out/demo/families/),
#  2. build a BiSH-PA part dataset from them (out/demo/synth.pgds),
#  3. compose a tabletop scene of 4 objects (out/demo/scene.json, scene.png),
#  4. categorise and segment every object of the scene (out/demo/recognized/),
#  4b. scan the scene (simulated depth sensor), fuse a surfel map and an octree, find the table
#     and the objects, filter their views by the scan path, recognise them (out/demo/perceived/),
#  5. segment one more unseen cup on its own (out/demo/segment/),
#  6. render the built-in mug into the paper's 40 views (out/demo/render/).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
bash scripts/build.sh
pg=./build/bindings/cli/partgrasp
$pg demo --out out/demo/plan
$pg synth objects --count 10 --seed 0 --out out/demo/objects --sheets out/demo/families
$pg dataset build --from out/demo/objects --out out/demo/synth.pgds
$pg dataset info out/demo/synth.pgds
$pg synth scene --objects 4 --seed 7 --out out/demo/scene.json --preview out/demo/scene.png
$pg recognize out/demo/scene.json --dataset out/demo/synth.pgds --out out/demo/recognized
$pg perceive --scene out/demo/scene.json --dataset out/demo/synth.pgds --out out/demo/perceived
$pg segment --dataset out/demo/synth.pgds synth:cup:100 --out out/demo/segment
$pg render builtin:mug --views 40 --out out/demo/render
echo "open out/demo/plan/plan.html (the plan in 3-D), out/demo/scene.png, out/demo/recognized/truth_vs_recognized.png,"
echo "out/demo/perceived/cluster_*_views.png and out/demo/families/"
