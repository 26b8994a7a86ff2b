#!/usr/bin/env bash
# The texturing bars of the main job, checked from outside relievo: runs
# graphs/lstroke_relief.ron with a fresh cache into out/relief/, then
# - bench/relief_check.py (trimesh loads the GLB, an own reader the OBJ, a numpy rasteriser
#   renders them): front orthographic unlit PSNR and mean absolute error against
#   out/relief/strokes/painting.png, pixels where nothing or the plate shows through, and the
#   textured meshes' raised area against the STL's;
# - admesh on the STL (0 fixes expected), and the Khronos glTF validator on the GLB.
# Renders to look at are written to out/relief_check/.
# Needs: python3 with numpy, pillow, trimesh (pip); admesh (apt); node + gltf-validator (npm).
# Usage: bash bench/relief_bars.sh [graph]   (default graphs/lstroke_relief.ron → out/relief)
set -euo pipefail
cd "$(dirname "$0")/.."
graph=${1:-graphs/lstroke_relief.ron}
cargo build --release --quiet
cache=$(mktemp -d)
./target/release/relievo run "$graph" --cache "$cache" --no-record --quiet
rm -rf "$cache"
out=$(sed -n 's/.*"glb".*path: "\.\.\/\([^"]*\)\/relief\.glb".*/\1/p' "$graph")
python3 bench/relief_check.py "$out" --views out/relief_check
if command -v admesh >/dev/null; then
    admesh "$out/relief.stl" | grep -E 'Number of parts|Degenerate|Edges fixed|Facets removed|Facets added|Facets reversed|Backwards edges|Normals fixed|Volume'
else
    echo "admesh not installed; skipped" >&2
fi
bash bench/gltf_validate.sh "$out/relief.glb"
