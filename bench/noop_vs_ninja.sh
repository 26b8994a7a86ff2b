#!/usr/bin/env bash
# No-op re-run of a 50-step chain: relievo next to ninja, whole processes, with hyperfine.
#
# Run from the repository root:  bash bench/noop_vs_ninja.sh
#
# - installs ninja-build and hyperfine with apt-get when missing (skips with a message when it
#   cannot);
# - builds the release binary (cargo build --release);
# - in a fresh temp dir (removed on exit) writes
#     ninja/build.ninja : 50 edges, f1 = cp f0, f2 = cp f1, ... f50 = cp f49
#     relievo/chain.ron : image.load of an 8x8 PNG, then 49 image.resize nodes (width 5..53,
#                         so every node has its own cache key)
#   and builds / runs each once to make the next run a no-op;
# - times `ninja -C DIR` against `relievo run G --quiet --no-record` (hyperfine -N, so no shell
#   in between), plus `relievo --version` as the start-up floor, and prints the means, the
#   ratio, and relievo's time above its own start-up.
#
# Both figures are whole-process times: they include process start-up (exec, dynamic loading,
# for relievo also opening the store and parsing the command line), not only the engine's
# work. bench/README.md has the in-process numbers (cargo bench --bench engine).
#
# Environment: HYPERFINE_RUNS (default: hyperfine decides), RELIEVO_JOBS (default 0 = cores).
set -euo pipefail

cd "$(dirname "${BASH_SOURCE[0]}")/.."
root=$(pwd)

# ---- tools -----------------------------------------------------------------------------------
need=()
command -v ninja >/dev/null 2>&1 || need+=(ninja-build)
command -v hyperfine >/dev/null 2>&1 || need+=(hyperfine)
command -v python3 >/dev/null 2>&1 || need+=(python3)
if ((${#need[@]})); then
    echo "installing ${need[*]} with apt-get" >&2
    sudo=()
    if [[ $(id -u) -ne 0 ]]; then
        if command -v sudo >/dev/null 2>&1; then sudo=(sudo); fi
    fi
    if ! { "${sudo[@]}" apt-get update -qq &&
        DEBIAN_FRONTEND=noninteractive "${sudo[@]}" apt-get install -y -qq "${need[@]}"; } >/dev/null; then
        echo "skipped: could not install ${need[*]} (apt-get failed); install them and rerun" >&2
        exit 0
    fi
fi
for t in ninja hyperfine python3; do
    if ! command -v "$t" >/dev/null 2>&1; then
        echo "skipped: $t is not available" >&2
        exit 0
    fi
done

# ---- relievo binary --------------------------------------------------------------------------
cargo build --release --quiet --bin relievo
target_dir=$(cargo metadata --format-version 1 --no-deps |
    python3 -c 'import json, sys; print(json.load(sys.stdin)["target_directory"])')
relievo="$target_dir/release/relievo"
[[ -x $relievo ]] || { echo "no binary at $relievo" >&2; exit 1; }

# ---- the two projects ------------------------------------------------------------------------
work=$(mktemp -d "${TMPDIR:-/tmp}/relievo-noop-vs-ninja.XXXXXX")
trap 'rm -rf "$work"' EXIT
mkdir -p "$work/ninja" "$work/relievo"

python3 - "$work" <<'EOF'
import struct, sys, zlib
work = sys.argv[1]
steps = 50

# ninja: a chain of 50 cp edges.
with open(f"{work}/ninja/f0", "w") as f:
    f.write("hello\n")
lines = ["rule cp", "  command = cp $in $out", ""]
lines += [f"build f{i}: cp f{i - 1}" for i in range(1, steps + 1)]
lines += ["", f"default f{steps}", ""]
with open(f"{work}/ninja/build.ninja", "w") as f:
    f.write("\n".join(lines))

# relievo: an 8x8 RGB PNG (written by hand, no imaging library needed) ...
w = h = 8
raw = b"".join(
    b"\x00" + bytes(v for x in range(w) for v in (x * 32, y * 32, 128)) for y in range(h)
)
def chunk(tag, data):
    c = tag + data
    return struct.pack(">I", len(data)) + c + struct.pack(">I", zlib.crc32(c) & 0xFFFFFFFF)
png = (
    b"\x89PNG\r\n\x1a\n"
    + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0))
    + chunk(b"IDAT", zlib.compress(raw))
    + chunk(b"IEND", b"")
)
with open(f"{work}/relievo/tiny.png", "wb") as f:
    f.write(png)

# ... and a chain: image.load, then 49 image.resize (distinct widths: distinct cache keys).
nodes = ['        "n00": (kind: "image.load", params: (path: "tiny.png")),']
for i in range(1, steps):
    nodes.append(
        f'        "n{i:02}": (kind: "image.resize", params: (width: {i + 4}), '
        f'inputs: {{"image": "n{i - 1:02}.image"}}),'
    )
with open(f"{work}/relievo/chain.ron", "w") as f:
    f.write("Graph(\n    description: \"50-node no-op benchmark chain\",\n    nodes: {\n")
    f.write("\n".join(nodes) + "\n    },\n)\n")
EOF

graph="$work/relievo/chain.ron"
jobs=${RELIEVO_JOBS:-0}
# RELIEVO_CACHE would redirect the cache; the benchmark uses the default beside the graph.
unset RELIEVO_CACHE

ninja -C "$work/ninja" >/dev/null
echo "relievo first run: $("$relievo" run "$graph" --quiet --no-record -j "$jobs" 2>&1)"
# Check both are no-ops now.
ninja -C "$work/ninja" | grep -q "no work to do" || { echo "ninja is not a no-op" >&2; exit 1; }
summary=$("$relievo" run "$graph" --quiet --no-record -j "$jobs" 2>&1)
echo "relievo re-run: $summary"
grep -q "0 computed, 50 cached" <<<"$summary" || { echo "relievo re-run is not a no-op" >&2; exit 1; }

# ---- measure ---------------------------------------------------------------------------------
runs=()
[[ -n ${HYPERFINE_RUNS:-} ]] && runs=(--runs "$HYPERFINE_RUNS")
hyperfine --warmup 3 -N "${runs[@]}" --export-json "$work/hf.json" \
    -n ninja "ninja -C $work/ninja" \
    -n relievo "$relievo run $graph --quiet --no-record -j $jobs" \
    -n relievo-startup "$relievo --version"

python3 - "$work/hf.json" <<'EOF'
import json, sys
r = {x["command"]: x for x in json.load(open(sys.argv[1]))["results"]}
n, v, s = r["ninja"], r["relievo"], r["relievo-startup"]
ms = lambda s: s * 1e3
print()
print(f"ninja   no-op, 50 edges : mean {ms(n['mean']):.2f} ms ± {ms(n['stddev']):.2f} "
      f"(median {ms(n['median']):.2f} ms)")
print(f"relievo no-op, 50 nodes : mean {ms(v['mean']):.2f} ms ± {ms(v['stddev']):.2f} "
      f"(median {ms(v['median']):.2f} ms)")
print(f"relievo --version       : mean {ms(s['mean']):.2f} ms ± {ms(s['stddev']):.2f} "
      f"(median {ms(s['median']):.2f} ms)  <- process start-up alone")
print(f"ratio relievo / ninja   : {v['mean'] / n['mean']:.2f}x (means)")
print(f"relievo run - --version : {ms(v['mean'] - s['mean']):.2f} ms (store, graph, engine)")
print("(whole processes: ninja and relievo run both include process start-up)")
EOF
