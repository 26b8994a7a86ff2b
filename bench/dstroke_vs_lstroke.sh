#!/usr/bin/env bash
# DStroke against LStroke (thesis Table 5.2's comparison), two ways:
#  1. the stroke benchmark (`relievo bench-strokes`: calligraphy and painted sets with exact
#     amodal per-stroke truth), DStroke, LStroke and the naive floor (graphs/baseline.ron)
#     side by side, at 256 and 512 px (BENCH_COUNT samples per set, default 8; `full` for
#     40/40/30/30);
#  2. held-out synthetic paintings with ground truth from Algorithm 2:
#
# Two sets, both from seeds never used for training (the shipped edge net was trained on seed 1):
#   default: `relievo synth --seed 100` (the bundled scenes and procedural ones);
#   similar: `relievo synth --seed 200 --scenes data/scenes_similar --procedural-share 0`, low-
#            contrast scenes whose neighbouring strokes share similar colours.
# Each painting runs through graphs/dstroke.ron and graphs/lstroke.ron (cold cache), and
# `relievo eval` scores both against the truth; prints the mean metrics of each, and writes
# contact sheets under out/bench_dstroke/.
# Usage: BENCH_COUNT=8 bash bench/dstroke_vs_lstroke.sh [COUNT]   (default 8 per set)
set -euo pipefail
cd "$(dirname "$0")/.."
count=${1:-8}
cargo build --release --quiet
bin=./target/release/relievo
bcount=${BENCH_COUNT:-8}
if [ "$bcount" = full ]; then bsize=(--full); else bsize=(--count "$bcount"); fi
for size in 256 512; do
    echo "== stroke benchmark, $size px: DStroke, LStroke, naive floor"
    $bin bench-strokes --graph graphs/dstroke.ron --graph graphs/lstroke.ron \
        --graph graphs/baseline.ron "${bsize[@]}" --size "$size" -q | grep '^|'
done
out=out/bench_dstroke
rm -rf "$out" && mkdir -p "$out"
cache=$(mktemp -d)
trap 'rm -rf "$cache"' EXIT
$bin synth --count "$count" --seed 100 --out "$out/default/truth" -q
$bin synth --count "$count" --seed 200 --scenes data/scenes_similar --procedural-share 0 \
    --out "$out/similar/truth" -q
for set in default similar; do
    for d in "$out/$set/truth"/*/; do
        name=$(basename "$d")
        for method in dstroke lstroke; do
            start=$(date +%s.%N)
            $bin run "graphs/$method.ron" --quiet --no-record --cache "$cache" \
                --set "painting.path=\"$PWD/$d/painting.png\"" \
                --set "save_strokes.dir=\"$PWD/$out/$set/$method/$name\"" \
                --target save_strokes
            echo "$set $name $method $(echo "$(date +%s.%N) - $start" | bc)" >> "$out/times.txt"
        done
    done
    for method in dstroke lstroke; do
        echo "== $set: $method"
        $bin eval "$out/$set/$method" "$out/$set/truth" --json "$out/$set/$method.json" \
            --contact-sheet "$out/$set/$method.png" | tail -3
    done
done
awk '{t[$3]+=$4; n[$3]++} END {for (m in t) printf "%s: %.2f s per painting (whole graph, cold)\n", m, t[m]/n[m]}' "$out/times.txt"
