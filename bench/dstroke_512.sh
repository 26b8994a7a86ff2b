#!/usr/bin/env bash
# DStroke at 512 px: a synthetic 512² painting of up to 300 strokes through graphs/dstroke.ron
# (cold cache); prints each node's time. Target: the whole DStroke graph (edges.predict,
# segment.trapped_ball, segment.merge, segment.soft_guided, the saves) under 2 s per 512 px
# painting on 2 cores.
# Usage: bash bench/dstroke_512.sh
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --quiet
bin=./target/release/relievo
out=out/bench_dstroke_512
rm -rf "$out" && mkdir -p "$out"
echo "(max_strokes: 300)" > "$out/params.ron"
$bin synth --count 1 --size 512 --seed 300 --params "$out/params.ron" --out "$out/truth" -q
cache=$(mktemp -d)
trap 'rm -rf "$cache"' EXIT
for i in 1 2 3; do
    rm -rf "$cache" && mkdir -p "$cache"
    echo "== run $i"
    $bin run graphs/dstroke.ron --cache "$cache" --no-record \
        --set "painting.path=\"$PWD/$out/truth/00000/painting.png\"" \
        --set "save_strokes.dir=\"$PWD/$out/strokes\"" \
        --set "save_edges.path=\"$PWD/$out/edges.png\"" \
        --set "save_regions.path=\"$PWD/$out/regions.png\"" \
        --set "save_merged.path=\"$PWD/$out/merged.png\"" 2>&1 |
        grep -E 'edges\.predict|segment\.|^run:'
done
$bin eval "$out/strokes" "$out/truth/00000" | tail -2
