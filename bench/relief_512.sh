#!/usr/bin/env bash
# The relief stage at 512 px: graphs/relief.ron with the scene at 512 px and up to 300 synthetic
# strokes, cold cache; prints each relief/mesh node's time (displacement, inflation, compose,
# mesh, all exports, preview). Target: the relief stage under 2 s on 2 cores.
# Usage: bash bench/relief_512.sh
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --quiet
cache=$(mktemp -d)
o='../out/bench_relief'
./target/release/relievo run graphs/relief.ron --cache "$cache" --no-record \
    --set 'small.max_side=512' --set 'synth.paint=(max_strokes: 300, augment: (enabled: false))' \
    --set "save_preview.path=\"$o/preview.png\"" --set "obj.path=\"$o/relief.obj\"" \
    --set "glb.path=\"$o/relief.glb\"" --set "stl.path=\"$o/relief.stl\"" \
    --set "heightmap.path=\"$o/height.png\"" --set "save_painting.path=\"$o/painting.png\"" 2>&1 |
    grep -E 'relief\.|mesh\.|render\.|^run:'
rm -rf "$cache"
