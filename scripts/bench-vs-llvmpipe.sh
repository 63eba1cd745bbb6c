#!/usr/bin/env bash
# phong against the reference renderer (the chapter's shaders on Mesa
# llvmpipe, fp32), back to back on the same machine, per scene and thread
# count, in ROUNDS rounds: each round times both (which goes first
# alternates from round to round) and takes their ratio, because this
# machine's speed moves by 20–50 % within minutes and a ratio of two
# medians taken minutes apart moves with it. Prints a Markdown table: the
# medians of each renderer's ms per frame, the median of the per-round
# ratios, and their range. Needs ../shared (oracle set up) and a release
# build:
#   cargo build --release && scripts/bench-vs-llvmpipe.sh [FRAMES] [WxH] [ROUNDS]
# (PHONG=path/to/phong measures another binary.)
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
shared="${SHARED:-$here/../shared}"
frames="${1:-30}"
size="${2:-1920x1080}"
rounds="${3:-3}"
w="${size%x*}"; h="${size#*x}"
phong="${PHONG:-$here/target/release/phong}"
median() { sed -n 's/.*median=\([0-9.]*\).*/\1/p'; }
# one timing of $scene with $t threads by each renderer
oracle() { LP_NUM_THREADS=$t "$shared/oracle/render" "$scene" /tmp/phong-bench-oracle.png --highp \
    --bench "$frames" --width "$w" --height "$h" 2>/dev/null | median; }
ours() { "$phong" bench "$scene" --frames "$frames" --threads "$t" --width "$w" --height "$h" | median; }
echo "| scene | threads | phong ms | llvmpipe ms | llvmpipe / phong | range |"
echo "|---|---:|---:|---:|---:|---|"
for scene in "$shared"/assets/*/*.toml; do
    name="$(basename "$scene" .toml)"
    for t in 1 2; do
        o=(); p=()
        for r in $(seq "$rounds"); do
            if [ $((r % 2)) -eq 1 ]; then o+=("$(oracle)"); p+=("$(ours)"); else p+=("$(ours)"); o+=("$(oracle)"); fi
        done
        python3 - "$name" "$t" "${p[*]}" "${o[*]}" <<'PY'
import sys, statistics
name, t, p, o = sys.argv[1:]
p, o = [float(x) for x in p.split()], [float(x) for x in o.split()]
ratios = [b / a for a, b in zip(p, o)]
print(f"| {name} | {t} | {statistics.median(p):.2f} | {statistics.median(o):.2f} | "
      f"{statistics.median(ratios):.2f} | {min(ratios):.2f}–{max(ratios):.2f} |")
PY
    done
done
