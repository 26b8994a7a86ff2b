#!/usr/bin/env bash
# The main job (graphs/lstroke_relief.ron) cold, at 256 px (as shipped) and at 512 px (the bench
# copy of the same painting), each with a fresh cache: whole-process wall time and peak memory
# (GNU time), and each relief/mesh node's own time. Targets: under 3 s at 256 px and under 10 s
# at 512 px on 2 cores. Outputs go to out/bench_main_job/{256,512}/.
# Usage: bash bench/relief_main_job.sh
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --quiet
for size in 256 512; do
    cache=$(mktemp -d)
    o="../out/bench_main_job/$size"
    log=$(mktemp)
    /usr/bin/time -f "main job at $size px: %e s wall, %U s user + %S s sys CPU, %M KiB peak" ./target/release/relievo run \
        graphs/lstroke_relief.ron --cache "$cache" --no-record \
        --set "painting.path=\"../data/bench/sunflowers_$size.png\"" \
        --set "obj.path=\"$o/relief.obj\"" --set "glb.path=\"$o/relief.glb\"" \
        --set "stl.path=\"$o/relief.stl\"" --set "heightmap.path=\"$o/height.png\"" \
        --set "save_preview.path=\"$o/preview.png\"" --set "save_strokes.dir=\"$o/strokes\"" \
        >"$log" 2>&1 || { cat "$log"; exit 1; }
    grep -E 'relief\.|mesh\.|render\.|^run:|main job' "$log"
    rm -rf "$cache" "$log"
done
