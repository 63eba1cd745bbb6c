#!/usr/bin/env bash
# The GPU backend against the CPU backend and the chapter's shaders on
# llvmpipe (where ../shared's oracle is set up), per shared scene, back to
# back. Prints a Markdown table: each a median ms a frame (the GPU's frame is
# submit to finished readback; gpu_draw is its shadow and draw passes from
# timestamp queries, where the adapter has them). Needs a release build:
#   cargo build --release && scripts/bench-gpu.sh [FRAMES] [WxH] [EXTRA PHONG FLAGS...]
# (PHONG=path/to/phong measures another binary.)
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
shared="${SHARED:-$here/../shared}"
frames="${1:-10}"
size="${2:-1920x1080}"
shift $(($# < 2 ? $# : 2))
w="${size%x*}"; h="${size#*x}"
phong="${PHONG:-$here/target/release/phong}"
median() { sed -n 's/.*median=\([0-9.]*\).*/\1/p' | head -1; }
oracle="$shared/oracle/render"
adapter="$(XDG_RUNTIME_DIR="${XDG_RUNTIME_DIR:-$(mktemp -d)}" "$phong" bench "$shared/assets/BoxTextured/BoxTextured.toml" \
    --backend gpu --frames 1 --width 64 --height 64 2>&1 >/dev/null | sed -n 's/^phong: GPU adapter //p')"
echo "GPU: $adapter; CPU: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs), $(nproc) threads; $size $*"
echo
echo "| scene | GPU frame ms | gpu_draw ms | CPU backend ms | llvmpipe ms |"
echo "|---|---:|---:|---:|---:|"
for scene in "$shared"/assets/*/*.toml; do
    name="$(basename "$scene" .toml)"
    g="$("$phong" bench "$scene" --backend gpu --phases --frames "$frames" --width "$w" --height "$h" "$@" 2>&1)"
    frame="$(echo "$g" | grep '^ms_per_frame' | median)"
    draw="$(echo "$g" | sed -n 's/.*gpu_draw=\([0-9.]*\).*/\1/p')"
    cpu="$("$phong" bench "$scene" --frames "$frames" --width "$w" --height "$h" "$@" | median)"
    if [ -x "$oracle" ] && [ $# -eq 0 ]; then
        gl="$("$oracle" "$scene" /tmp/phong-bench-gpu-oracle.png --highp --bench "$frames" --width "$w" --height "$h" 2>/dev/null | median)"
    else
        gl="—"
    fi
    echo "| $name | $frame | ${draw:-—} | $cpu | $gl |"
done
