#!/usr/bin/env bash
# Runs the Khronos glTF validator (npm gltf-validator) on GLB/glTF files and prints its summary
# (errors, warnings, infos, hints and each message). The module is $RELIEVO_GLTF_VALIDATOR, else
# $HOME/.relievo-npm/node_modules/gltf-validator (install: npm install --prefix "$HOME/.relievo-npm"
# gltf-validator), else whatever `node` resolves.
# Usage: bash bench/gltf_validate.sh out/relief_synth/relief.glb [more.glb ...]
set -euo pipefail
cd "$(dirname "$0")/.."
module=${RELIEVO_GLTF_VALIDATOR:-$HOME/.relievo-npm/node_modules/gltf-validator}
if [ ! -f "$module/package.json" ]; then
    module=$(node -p "require('path').dirname(require.resolve('gltf-validator'))" 2>/dev/null) || {
        echo "gltf-validator not installed; skipped" >&2
        exit 0
    }
fi
for f in "$@"; do
    echo "== $f"
    node nodes/mesh/tests/gltf_validate.js "$module" "$f"
done
