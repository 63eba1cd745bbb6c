#!/usr/bin/env bash
# What a directional light's PCF shadow costs (issue 27, item 2): each
# shared scene below with the ground, without shadows, with PCF while only
# the camera moves (the maps kept) and with PCF made anew each frame (the
# light moved), at 1280×720 and 1920×1080, medians of `phong bench`, ROUNDS
# rounds (each round runs the three cases back to back); prints a
# Markdown table with the ratios to the frame without shadows.
#   cargo build --release && scripts/shadow-costs.sh [ROUNDS] [THREADS]
# (PHONG=path/to/phong measures another binary.)
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
shared="${SHARED:-$here/../shared}"
rounds="${1:-2}"
threads="${2:-2}"
phong="${PHONG:-$here/target/release/phong}"
median() { sed -n 's/.*median=\([0-9.]*\).*/\1/p'; }
echo "| scene | size | none ms | pcf, maps kept ms | ratio | pcf, maps redrawn ms | ratio |"
echo "|---|---|---:|---:|---:|---:|---:|"
for scene in StanfordBunny/StanfordBunny DamagedHelmet/DamagedHelmet UtahTeapot/UtahTeapot; do
    for size in 1280x720 1920x1080; do
        n=(); k=(); f=()
        for _ in $(seq "$rounds"); do
            run() { "$phong" bench "$shared/assets/$scene.toml" --size "$size" --frames 20 --threads "$threads" --ground "$@" | median; }
            n+=("$(run)"); k+=("$(run --shadow pcf)"); f+=("$(run --shadow pcf --fresh-shadows)")
        done
        python3 - "$(basename "$scene")" "$size" "${n[*]}" "${k[*]}" "${f[*]}" <<'PY'
import sys, statistics
name, size, *cases = sys.argv[1:]
n, k, f = (statistics.median(map(float, c.split())) for c in cases)
print(f"| {name} | {size} | {n:.1f} | {k:.1f} | {k / n:.2f} | {f:.1f} | {f / n:.2f} |")
PY
    done
done
