#!/usr/bin/env bash
# The sweep engine's overhead: a 100-point sweep (graphs/layers.ron on one painting, ω_flow
# from 1 to 100: every point solves its own layers) on a cold cache, against the sum of the
# computed nodes' own wall times. Overhead = (sweep wall − Σ node times) / Σ node times; it
# covers expanding and type-checking 100 graphs, the manifest, cache keys and lookups, value
# encoding and storing, run records, rows and results. The bar: under 5 %.
# One worker (`--jobs 1`), so the node times add up to the time they took. A second, fully cached run of the same sweep is timed too (nothing computed).
# Usage: bash bench/sweep_overhead.sh [PAINTING]   (default data/bench/sunflowers_256.png)
set -euo pipefail
cd "$(dirname "$0")/.."
painting=${1:-data/bench/sunflowers_256.png}
cargo build --release --quiet
bin=$PWD/target/release/relievo
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
cat > "$tmp/overhead.ron" <<RON
Sweep(
    description: "100 layer solves: the sweep engine's overhead",
    graphs: [Graph(name: "layers", file: "$PWD/graphs/layers.ron", set: {"solve.order": Given})],
    inputs: [Files(set: "painting.path", files: ["$PWD/$painting"])],
    axes: [Range(set: "solve.w_flow", from: 1, to: 100, step: 1)],
    collect: [Json(node: "solve", port: "report", fields: ["rmse_0_255"])],
)
RON
echo "== cold cache, 100 points"
"$bin" sweep "$tmp/overhead.ron" --out "$tmp/out" --cache "$tmp/cache" --jobs 1 -q 2>&1 | grep -E '^sweep:'
python3 - "$tmp/out/results.json" <<'PY'
import json, sys
rows = json.load(open(sys.argv[1]))["rows"]
node = sum(r["node_ms"] for r in rows)
wall = sum(r["wall_ms"] for r in rows)
print(f"rows {len(rows)}: sum of node times {node/1e3:.3f} s, sum of run walls {wall/1e3:.3f} s "
      f"(executor overhead {100*(wall-node)/node:.2f} %)")
PY
echo "== the same sweep again (everything cached)"
"$bin" sweep "$tmp/overhead.ron" --out "$tmp/out" --cache "$tmp/cache" --jobs 1 -q 2>&1 | grep -E '^sweep:'
