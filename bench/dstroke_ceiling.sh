#!/usr/bin/env bash
# Where DStroke's stroke scores are lost, on held-out synthetic paintings (seed 100, never used
# for training): the shipped edge net against the exact edge maps of the ground truth (the
# synth's 2-px `edges.png`, and the thinnest one: the true label map's boundaries, 1 px on one
# side), all segmented by trapped ball + guided filter with the default parameters, and the ceiling of any
# segmentation into connected regions (each true stroke predicted by the largest connected piece
# of its visible part). Three sets: the synth default (strokes 6-25 % of the painting's side),
# strokes three times larger (20-60 %), and 512 px paintings. For each, prints the mean IoU and
# F1@0.5, the mean IoU by visible stroke area, and the ceiling (examples/dstroke_eval.rs).
# Usage: bash bench/dstroke_ceiling.sh [COUNT]   (default 8 paintings per distribution)
set -euo pipefail
cd "$(dirname "$0")/.."
count=${1:-8}
cargo build --release --quiet --bin relievo --example dstroke_eval
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
echo "(stroke_size: (0.2, 0.6))" > "$out/large.ron"
./target/release/relievo synth --count "$count" --seed 100 --out "$out/default" -q
./target/release/relievo synth --count "$count" --seed 100 --params "$out/large.ron" \
    --out "$out/large" -q
./target/release/relievo synth --count "$count" --seed 100 --size 512 --out "$out/512" -q
for set in default large 512; do
    for edges in bundled truth thin; do
        echo "== $set strokes, $edges edges"
        ./target/release/examples/dstroke_eval "$out/$set" "$edges" | tail -3
    done
done
