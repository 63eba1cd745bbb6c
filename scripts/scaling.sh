#!/usr/bin/env bash
# Scaling of phong bench: a generated sphere from 1k to 2M triangles at
# 1920x1080, and the bunny from 640x360 to 7680x4320 (with peak memory).
# Needs ../shared for the bunny scene and a release build.
#   cargo build --release && scripts/scaling.sh [THREADS]
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
shared="${SHARED:-$here/../shared}"
t="${1:-2}"
phong="$here/target/release/phong"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
median() { sed -n 's/.*median=\([0-9.]*\).*/\1/p'; }
echo "| sphere triangles | ms/frame | Mtriangles/s |"
echo "|---:|---:|---:|"
for n in 1000 10000 100000 500000 2000000; do
    python3 - "$n" "$tmp/s$n.obj" <<'PY'
import math, sys
n, path = int(sys.argv[1]), sys.argv[2]
stacks = max(2, int(round(math.sqrt(n / 4))))
slices = max(3, n // (2 * stacks))
with open(path, "w") as f:
    for i in range(stacks + 1):
        th = math.pi * i / stacks
        for j in range(slices + 1):
            ph = 2 * math.pi * j / slices
            f.write(f"v {math.sin(th)*math.sin(ph):.6f} {math.cos(th):.6f} {math.sin(th)*math.cos(ph):.6f}\n")
    r = slices + 1
    for i in range(stacks):
        for j in range(slices):
            a, b, c, d = i*r+j+1, (i+1)*r+j+1, (i+1)*r+j+2, i*r+j+2
            f.write(f"f {a} {b} {c}\nf {a} {c} {d}\n")
PY
    cat > "$tmp/s$n.toml" <<TOML
[output]
width = 1920
height = 1080
[camera]
eye = [0.0, 0.6, 3.0]
fov_y_deg = 45.0
near = 1.0
far = 5.0
[[object]]
mesh = "s$n.obj"
[[light]]
direction = [1.0, 1.0, 1.0]
TOML
    ms=$("$phong" bench "$tmp/s$n.toml" --frames 10 --threads "$t" | median)
    tris=$(grep -c '^f ' "$tmp/s$n.obj")
    echo "| $tris | $ms | $(echo "scale=1; $tris / $ms / 1000" | bc) |"
done
echo
echo "| bunny size | ms/frame | shaded Mpixel/s | peak memory |"
echo "|---|---:|---:|---:|"
scene="$shared/assets/StanfordBunny/StanfordBunny.toml"
for s in 640x360 1280x720 1920x1080 3840x2160 7680x4320; do
    w="${s%x*}"; h="${s#*x}"
    "$phong" render "$scene" -o "$tmp/b.png" --width "$w" --height "$h"
    # covered pixels: those unlike the background (top-left) pixel; numpy and
    # Pillow from the oracle's venv
    py="${ORACLE_VENV:-$HOME/.cache/phong-oracle/venv}/bin/python"
    covered=$("$py" -c "
import numpy as np, sys; from PIL import Image
a = np.asarray(Image.open(sys.argv[1]).convert('RGB')); print(int((a != a[0, 0]).any(axis=2).sum()))" "$tmp/b.png")
    ms=$("$phong" bench "$scene" --frames 10 --threads "$t" --width "$w" --height "$h" | median)
    peak=$( { /usr/bin/time -f '%M' "$phong" bench "$scene" --frames 1 --threads "$t" --width "$w" --height "$h" >/dev/null; } 2>&1 | tail -1)
    echo "| $s | $ms | $(echo "scale=1; $covered / $ms / 1000" | bc) | $((peak / 1024)) MiB |"
done
