#!/usr/bin/env bash
# Whole LStroke graph (graphs/lstroke.ron) on the three 512 px bench paintings, cold cache each
# time: wall time and peak memory per painting (GNU time). Target: under 3 s per painting on 2 cores.
# Usage: bash bench/lstroke_512.sh
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --quiet
for f in sunflowers_512 starry_night_512 sakai_flowers_512; do
    cache=$(mktemp -d)
    /usr/bin/time -f "$f: %e s wall, %M KiB peak" ./target/release/relievo run graphs/lstroke.ron \
        --cache "$cache" --no-record --quiet --set "painting.path=\"../data/bench/$f.png\"" \
        --set 'save_strokes.dir="../out/bench_lstroke/strokes"' --set 'save_layers.dir="../out/bench_lstroke/layers"' \
        --set 'save_regions.path="../out/bench_lstroke/regions.png"' --set 'save_lines.path="../out/bench_lstroke/lines.png"' \
        --set 'save_edges.path="../out/bench_lstroke/edges.png"' \
        2>&1 | grep -v '^run:'
    rm -rf "$cache"
done
