#!/usr/bin/env bash
# Bakes, renders and reports of the shipped scenes, for checking that a change keeps every bit:
#   tools/bits.sh BINARY DIR          write them into DIR
#   cmp -s / diff -r DIR_BEFORE DIR_AFTER  compares two runs (reports lose their timings first)
# Restructuring must leave DIR identical; a change meant to move results must say so.
set -euo pipefail
bin=$1
out=$2
mkdir -p "$out"
cd "$(dirname "$0")/.."
run() { "$bin" "$@" --quiet --threads 2; }
strip_times() { grep -v -E '"(seconds|solve_seconds|mesh_seconds|time|wall_seconds|[a-z_]*seconds[a-z_]*)"' "$1" > "$1.bits" && rm "$1"; }
for scene in cornell_box furnace lamp_room spot_gallery; do
  run bake "scenes/$scene.json" -o "$out/$scene.glb" --report "$out/$scene.report.json"
  strip_times "$out/$scene.report.json"
  run bake "scenes/$scene.json" -o "$out/$scene.ply" --quality draft
  run render "scenes/$scene.json" -o "$out/$scene.png" --width 160 --height 120
done
run bake scenes/cornell_box.obj -o "$out/cornell_obj.obj"
for method in raycast analytic; do
  run bake scenes/cornell_box.json -o "$out/cornell_$method.ply" --form-factors "$method" --elements 2000
done
run bake scenes/cornell_box.json -o "$out/cornell_30k.ply" --elements 30000 --quality high
run bake scenes/cornell_box.json -o "$out/cornell_ascii.ply" --ascii --elements 1000 --exposure 1
run render scenes/lamp_room.json -o "$out/lamp_room.exr" --specular --width 96 --height 64 --shading flat
run render scenes/spot_gallery.json -o "$out/spot_tonemap.png" --width 96 --height 64 --tonemap aces --shading constant --supersampling 2
run render scenes/cornell_box.json -o "$out/cornell_wire.png" --width 96 --height 96 --shading wireframe --tonemap reinhard
run bake scenes/cornell_box.json -o "$out/cornell_shots.ply" --max-shots 40 --seed 7
