#!/usr/bin/env bash
# Digests of the images a phong binary writes for every shared scene and
# the demo, at 1280×720 and 1920×1080, and for each extension of
# docs/scene-format.md at least once (options, scene keys appended, mesh
# files alone, the terms and compare sheets). Two binaries give the same
# bytes when their lists are equal:
#   scripts/same-bytes.sh OLD/phong old.txt && scripts/same-bytes.sh NEW/phong new.txt && diff old.txt new.txt
# Needs ../shared (the assets). One line per image: its SHA-256 and its name.
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
shared="${SHARED:-$here/../shared}"
phong="$(cd "$(dirname "$1")" && pwd)/$(basename "$1")"
out="$2"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
assets="$shared/assets"
normal_map="$assets/Avocado/Avocado_normal.png"
grey_map="$assets/BoxTextured/CesiumLogoFlat.png"
jobs="$tmp/jobs"
: > "$jobs"
job() { printf '%s\0' "$@" >> "$jobs"; printf '\n' >> "$jobs"; }

# a variant of a scene: mesh and texture paths made absolute, `$3` added
# under every [[object]] line, `$4` under [output] and `$5` appended
variant() {
    local scene="$1" name="$2" object_keys="$3" output_keys="$4" tail="$5"
    local dir; dir="$(cd "$(dirname "$scene")" && pwd)"
    sed -e "s|^mesh = \"\\([^/][^\"]*\\)\"|mesh = \"$dir/\\1\"|" \
        -e "s|^diffuse_texture = \"\\([^/][^\"]*\\)\"|diffuse_texture = \"$dir/\\1\"|" "$scene" |
        awk -v keys="$(printf '%b' "$object_keys")" -v out="$(printf '%b' "$output_keys")" \
            'BEGIN { n = split(keys, k, "\n"); for (i = 1; i <= n; i++) { split(k[i], kv, " = "); set[kv[1]] = 1 } }
             { split($0, kv, " = ") } (kv[1] in set) && section == "object" { next }
             /^\[/ { section = ($0 == "[[object]]") ? "object" : "other" }
             { print } /^\[\[object\]\]/ && keys != "" { print keys } /^\[output\]/ && out != "" { print out }' > "$tmp/$name.toml"
    printf '%b' "$tail" >> "$tmp/$name.toml"
    echo "$tmp/$name.toml"
}

lights='\n[[light]]\nkind = "point"\nposition = [0.3, 0.4, 0.5]\nquadratic = 2.0\ndiffuse = [0.9, 0.5, 0.2]\n'
lights+='\n[[light]]\nkind = "spot"\nposition = [-0.2, 0.6, 0.6]\ndirection = [0.3, -0.6, -0.7]\ninner_deg = 12.0\nouter_deg = 40.0\nlinear = 0.5\n'
lights+='\n[[light]]\ndirection = [-1.0, 0.2, 0.3]\ndiffuse = [0.2, 0.3, 0.9]\nspecular = [0.5, 0.5, 1.0]\nambient = [0.0, 0.0, 0.0]\n'

# shadows (binaries that have them)
shadows=""
if "$phong" render --help 2>/dev/null | grep -q -- '--shadow'; then shadows=1; fi

for scene in "$assets"/*/*.toml; do
    name="$(basename "$scene" .toml)"
    for size in "1280 720" "1920 1080"; do
        set -- $size
        job "$name-$1x$2" render "$scene" --width "$1" --height "$2"
    done
    s="--width 640 --height 360"
    job "$name-gouraud" render "$scene" $s --shading gouraud
    job "$name-flat" render "$scene" $s --shading flat
    job "$name-trilinear" render "$scene" $s --filter trilinear
    job "$name-nearest" render "$scene" $s --filter nearest
    job "$name-msaa4" render "$scene" $s --samples 4
    job "$name-msaa2" render "$scene" $s --samples 2
    job "$name-terms" render "$scene" $s --terms diffuse,specular
    job "$name-threads1" render "$scene" $s --threads 1
    job "$name-lights" render "$(variant "$scene" "$name-lights" "" "" "$lights")" $s
    job "$name-lights-flat" render "$(variant "$scene" "$name-lights-flat" "" "" "$lights")" $s --shading flat
    job "$name-lights-gouraud" render "$(variant "$scene" "$name-lights-gouraud" "" "" "$lights")" $s --shading gouraud
    job "$name-blinn-gated" render "$(variant "$scene" "$name-blinn" 'specular_model = "blinn-phong"\ngate_specular = true' "" "$lights")" $s
    job "$name-gated" render "$(variant "$scene" "$name-gated" 'gate_specular = true' "" "")" $s
    job "$name-cull-back" render "$(variant "$scene" "$name-cull" 'cull = "back"' "" "")" $s
    job "$name-cull-front-2s" render "$(variant "$scene" "$name-cullf" 'cull = "front"\ntwo_sided = true' "" "")" $s
    job "$name-two-sided" render "$(variant "$scene" "$name-2s" 'two_sided = true' "" "$lights")" $s
    job "$name-srgb" render "$(variant "$scene" "$name-srgb" "" 'color = "srgb"\nexposure = 1.5\ntone_map = "reinhard"' "")" $s
    job "$name-aces" render "$(variant "$scene" "$name-aces" 'filter = "trilinear"' 'color = "srgb"\ntone_map = "aces"' "")" $s
    job "$name-maps" render "$(variant "$scene" "$name-maps" "specular_texture = \"$grey_map\"\nemissive_texture = \"$grey_map\"\nemissive = [0.3, 0.1, 0.0]\nnormal_texture = \"$normal_map\"" "" "")" $s
    job "$name-maps-msaa" render "$(variant "$scene" "$name-mapsm" "normal_texture = \"$normal_map\"\nshininess = 7.5" "" "")" $s --samples 4
    if [ -n "$shadows" ]; then
        job "$name-shadow-hard" render "$scene" $s --shadow hard --ground
        job "$name-shadow-pcf-lights" render "$(variant "$scene" "$name-shl" "" "" "$lights")" $s --shadow pcf --ground
        job "$name-shadow-gouraud" render "$scene" $s --shadow pcf --ground --shading gouraud
        job "$name-shadow-msaa" render "$scene" $s --shadow hard --ground --samples 4
        job "$name-shadow-maps" render "$(variant "$scene" "$name-shm" "normal_texture = \"$normal_map\"" "" "")" $s --shadow pcf
    fi
    job "$name-sheet-terms" terms "$scene" $s
    job "$name-sheet-compare" compare "$scene" $s
done
for mesh in "$assets"/*/*.obj "$assets"/*/*.glb "$assets"/*/*.gltf "$assets"/*/*.stl "$assets"/*/*.ply; do
    [ -e "$mesh" ] || continue
    name="mesh-$(basename "$mesh")"
    job "$name" render "$mesh" --width 640 --height 360
    job "$name-maps" render "$mesh" --width 640 --height 360 --gltf-maps
done
job demo-1280x720 demo --width 1280 --height 720
job demo-1920x1080 demo --width 1920 --height 1080
job demo-msaa8 demo --width 640 --height 360 --samples 8

# run them, two at a time
mkdir -p "$tmp/png"
run_one() {
    local name="$1" cmd="$2"; shift 2
    if "$PHONG" "$cmd" "$@" -o "$PNG/$name.png" 2> "$PNG/$name.err"; then :; else echo "exit $?" >> "$PNG/$name.err"; fi
}
export -f run_one
export PHONG="$phong" PNG="$tmp/png"
python3 - "$jobs" <<'EOF' > "$tmp/argv"
import sys, shlex
for line in open(sys.argv[1], 'rb').read().split(b'\0\n'):
    if line:
        print(' '.join(shlex.quote(a.decode()) for a in line.split(b'\0')))
EOF
xargs -P 2 -L 1 bash -c 'run_one "$@"' _ < "$tmp/argv"
: > "$out"
for f in "$tmp"/png/*.err; do
    name="$(basename "$f" .err)"
    if [ -s "$f" ]; then
        echo "error $name: $(tr '\n' ' ' < "$f")" >> "$out"
    fi
    if [ -e "$tmp/png/$name.png" ]; then
        echo "$(sha256sum < "$tmp/png/$name.png" | cut -c1-64) $name" >> "$out"
    fi
done
echo "$(grep -vc '^error' "$out") images, $(grep -c '^error' "$out" || true) errors: $out" >&2
