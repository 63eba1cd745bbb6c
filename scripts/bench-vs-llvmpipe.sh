#!/usr/bin/env bash
# phong against the reference renderer (the chapter's shaders on Mesa
# llvmpipe, fp32), back to back on the same machine, per scene and thread
# count. Prints a Markdown table. Needs ../shared (oracle set up) and a
# release build:
#   cargo build --release && scripts/bench-vs-llvmpipe.sh [FRAMES] [WxH]
# (PHONG=path/to/phong measures another binary.)
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
shared="${SHARED:-$here/../shared}"
frames="${1:-30}"
size="${2:-1920x1080}"
w="${size%x*}"; h="${size#*x}"
phong="${PHONG:-$here/target/release/phong}"
median() { sed -n 's/.*median=\([0-9.]*\).*/\1/p'; }
echo "| scene | threads | phong ms | llvmpipe ms | llvmpipe / phong |"
echo "|---|---:|---:|---:|---:|"
for scene in "$shared"/assets/*/*.toml; do
    name="$(basename "$scene" .toml)"
    for t in 1 2; do
        o=$(LP_NUM_THREADS=$t "$shared/oracle/render" "$scene" /tmp/phong-bench-oracle.png --highp --bench "$frames" \
            --width "$w" --height "$h" 2>/dev/null | median)
        p=$("$phong" bench "$scene" --frames "$frames" --threads "$t" --width "$w" --height "$h" | median)
        echo "| $name | $t | $p | $o | $(echo "scale=2; $o / $p" | bc) |"
    done
done
