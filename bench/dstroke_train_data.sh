#!/usr/bin/env bash
# Training data for the DStroke edge net and the merge models, like the paintings of the stroke
# benchmark but from other sources and seeds (never the benchmark's own samples):
#
#   calligraphy: characters of hanzi-writer-data 2.0.1 (npm) with 4–16 strokes that are NOT
#                among the benchmark's 320 (data/hanzi/strokes.json), written with the
#                benchmark's ink brush model (relievo synth --kind calligraphy);
#   painted:     procedural scenes painted by the benchmark's layered painter (--kind painted);
#   algorithm2:  Algorithm 2 with the options beyond the thesis (relievo synth --realistic).
#
# Seeds 11–16 (the benchmark's is 2019). Samples at 256 px and some at 512 px, so the net sees
# strokes of both scales.
# Usage: bash bench/dstroke_train_data.sh DIR [SCALE]   (SCALE multiplies the counts; 1 = the
# shipped weights' recipe: 1600 calligraphy, 800 painted, 400 algorithm2 at 256 px, plus
# 300 calligraphy + 150 painted at 512 px; 64 + 48 + 32 validation samples. The painter
# takes about 3 CPU-seconds a painting at 256 px.)
set -euo pipefail
cd "$(dirname "$0")/.."
dir=${1:?usage: dstroke_train_data.sh DIR [SCALE]}
scale=${2:-1}
n() { python3 -c "print(max(1, int($1 * $scale)))"; }
mkdir -p "$dir"
bin=./target/release/relievo
[ -x "$bin" ] || cargo build --release --quiet

# Characters the benchmark does not use.
if [ ! -s "$dir/train_hanzi.jsonl" ]; then
    (cd "$dir" && npm pack --silent hanzi-writer-data@2.0.1 > /dev/null && tar xzf hanzi-writer-data-2.0.1.tgz)
    python3 - "$dir" <<'EOF'
import json, os, sys
d = sys.argv[1]
bench = {g["char"] for g in json.load(open("data/hanzi/strokes.json"))}
pkg = os.path.join(d, "package")
out = []
for name in sorted(os.listdir(pkg)):
    if not name.endswith(".json") or name in ("package.json",):
        continue
    ch = name[:-5]
    if len(ch) != 1 or ch in bench or not ("\u4e00" <= ch <= "\u9fff"):
        continue
    g = json.load(open(os.path.join(pkg, name)))
    if 4 <= len(g["strokes"]) <= 16:
        out.append({"char": ch, "strokes": g["strokes"], "medians": g["medians"]})
with open(os.path.join(d, "train_hanzi.jsonl"), "w") as f:
    for g in out:
        f.write(json.dumps(g, ensure_ascii=False) + "\n")
print(f"{len(out)} training characters (not among the benchmark's {len(bench)})")
EOF
fi
hz="$dir/train_hanzi.jsonl"
# The quick kinds first, so that training can start while the painter runs (train-edges
# takes in samples that appear in its data folder between epochs).
$bin synth --kind calligraphy --hanzi "$hz" --seed 16 --size 256 --count "$(n 64)" --out "$dir/val/calligraphy" -q
$bin synth --realistic --seed 16 --size 256 --count "$(n 32)" --out "$dir/val/algorithm2" -q
$bin synth --kind painted --seed 16 --size 256 --count "$(n 48)" --out "$dir/val/painted" -q
$bin synth --kind calligraphy --hanzi "$hz" --seed 11 --size 256 --count "$(n 1600)" --out "$dir/train/calligraphy_256" -q
$bin synth --realistic --seed 13 --size 256 --count "$(n 400)" --out "$dir/train/algorithm2_256" -q
$bin synth --kind calligraphy --hanzi "$hz" --seed 14 --size 512 --count "$(n 300)" --out "$dir/train/calligraphy_512" -q
$bin synth --kind painted --seed 12 --size 256 --count "$(n 800)" --out "$dir/train/painted_256" -q
$bin synth --kind painted --seed 15 --size 512 --count "$(n 150)" --out "$dir/train/painted_512" -q
echo "training data in $dir/train/*, validation in $dir/val/*"

# The merge models of segment.merge (`relievo train-merge`): a balanced subset of the training
# paintings (every 13th calligraphy sample at 256 px, every 10th at 512 px, painted samples
# 0-123, every 10th Algorithm 2 sample), the threshold picked on the calligraphy and painted
# validation samples, in the configuration of graphs/dstroke.ron (train-merge's `--graph`;
# GRAPH=FILE for another, WEIGHTS=FILE for other edge-net weights). MERGE=1 runs it (about
# 4 CPU-minutes on 2 cores).
if [ "${MERGE:-0}" = 1 ]; then
    m="$dir/merge_train"
    rm -rf "$m" "$dir/merge_val" && mkdir -p "$m/calligraphy" "$m/painted" "$m/algorithm2" "$dir/merge_val"
    link() { ln -s "$(cd "$1" && pwd)" "$2"; }
    for d in $(ls -d "$dir"/train/calligraphy_256/* | awk 'NR%13==0'); do link "$d" "$m/calligraphy/a$(basename "$d")"; done
    for d in $(ls -d "$dir"/train/calligraphy_512/* | awk 'NR%10==0'); do link "$d" "$m/calligraphy/b$(basename "$d")"; done
    for i in $(seq -f %05g 0 123); do link "$dir/train/painted_256/$i" "$m/painted/$i"; done
    for d in $(ls -d "$dir"/train/algorithm2_256/* | awk 'NR%10==0'); do link "$d" "$m/algorithm2/$(basename "$d")"; done
    link "$dir/val/calligraphy" "$dir/merge_val/calligraphy"
    link "$dir/val/painted" "$dir/merge_val/painted"
    $bin train-merge --graph "${GRAPH:-graphs/dstroke.ron}" ${WEIGHTS:+--weights "$WEIGHTS"} \
        --data "$m" --val "$dir/merge_val" --limit 1000 \
        --thresholds 0.2,0.3,0.4,0.5,0.6,0.7 --out "$dir/merge_models.ron"
fi
