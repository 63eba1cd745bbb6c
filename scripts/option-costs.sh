#!/usr/bin/env bash
# What each option beyond the chapter costs: phong bench on one scene (the
# bunny by default) with each option alone, against the chapter's defaults
# measured in the same run. Prints a Markdown table. Needs a release build:
#   cargo build --release && scripts/option-costs.sh [SCENE.toml] [FRAMES] [THREADS] [WxH]
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
scene="${1:-$here/../shared/assets/StanfordBunny/StanfordBunny.toml}"
frames="${2:-10}"
threads="${3:-2}"
size="${4:-1920x1080}"
w="${size%x*}"; h="${size#*x}"
phong="$here/target/release/phong"
dir="$(cd "$(dirname "$scene")" && pwd)"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
median() { sed -n 's/.*median=\([0-9.]*\).*/\1/p'; }
# a variant of the scene: its mesh paths made absolute, then $2 appended
# to the first [[object]] or to the file
variant() {
    sed -e "s|^mesh = \"\\([^/][^\"]*\\)\"|mesh = \"$dir/\\1\"|" \
        -e "s|^diffuse_texture = \"\\([^/][^\"]*\\)\"|diffuse_texture = \"$dir/\\1\"|" "$scene" > "$tmp/$1.toml"
    printf '%b' "$2" >> "$tmp/$1.toml"
}
lights=""
for i in 0 1 2 3 4 5 6 7; do
    x=$(printf '%.4f' "$(echo "s($i) * 0.3" | bc -l)")
    z=$(printf '%.4f' "$(echo "c($i) * 0.3" | bc -l)")
    lights+="\n[[light]]\nkind = \"point\"\nposition = [$x, 0.3, $z]\nquadratic = 4.0\n"
done
variant chapter ""
variant points8 "$lights"
bench() { "$phong" bench "$@" --frames "$frames" --threads "$threads" --width "$w" --height "$h" | median; }
base=$(bench "$tmp/chapter.toml")
echo "| option ($(basename "$scene" .toml), ${w}×${h}, $threads threads) | ms/frame | × chapter |"
echo "|---|---:|---:|"
echo "| the chapter's defaults | $base | 1.00 |"
row() {
    local name="$1"; shift
    local ms; ms=$(bench "$@")
    echo "| $name | $ms | $(echo "scale=2; $ms / $base" | bc) |"
}
row "--shading gouraud" "$tmp/chapter.toml" --shading gouraud
row "--shading flat" "$tmp/chapter.toml" --shading flat
row "--filter trilinear" "$tmp/chapter.toml" --filter trilinear
row "--samples 4 (MSAA)" "$tmp/chapter.toml" --samples 4
row "8 point lights (+ the scene's)" "$tmp/points8.toml"
