#!/usr/bin/env bash
# Builds the web page into web/dist/: index.html, phong_web.js and
# phong_web_bg.wasm (the renderer and the viewer compiled to WebAssembly
# with SIMD128), and samples/ (the shared sample scenes, where
# ../shared/assets is there). Installs what it needs: the wasm32 target
# (rustup) and wasm-bindgen-cli at the version of the wasm-bindgen crate in
# Cargo.lock (cargo install; about 3 minutes once).
#   scripts/build-web.sh && python3 -m http.server -d web/dist 8000
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
cd "$here"
version="$(grep -A1 '^name = "wasm-bindgen"$' Cargo.lock | sed -n 's/^version = "\(.*\)"$/\1/p')"
[ -n "$version" ] || { echo "build-web: no wasm-bindgen in Cargo.lock"; exit 1; }
if ! rustup target list --installed | grep -qx wasm32-unknown-unknown; then
    rustup target add wasm32-unknown-unknown
fi
if [ "$(wasm-bindgen --version 2> /dev/null | cut -d' ' -f2)" != "$version" ]; then
    echo "build-web: installing wasm-bindgen-cli $version (it must equal the crate's)"
    cargo install wasm-bindgen-cli --version "$version"
fi
# SIMD128 for the portable lanes; no debug info in the .wasm
CARGO_TARGET_WASM32_UNKNOWN_UNKNOWN_RUSTFLAGS="-C target-feature=+simd128" CARGO_PROFILE_RELEASE_DEBUG=0 \
    cargo build --release --locked -p phong-web --target wasm32-unknown-unknown
dist="$here/web/dist"
rm -rf "$dist"
mkdir -p "$dist"
wasm-bindgen --target web --no-typescript --out-dir "$dist" target/wasm32-unknown-unknown/release/phong_web.wasm
# (binaryen's wasm-opt only when asked for: Debian 12's, version 108, made a
# module the page never became ready with)
if [ -n "${PHONG_WASM_OPT:-}" ] && command -v wasm-opt > /dev/null; then
    wasm-opt -O2 --enable-simd --enable-bulk-memory --enable-nontrapping-float-to-int --enable-sign-ext \
        --enable-mutable-globals "$dist/phong_web_bg.wasm" -o "$dist/phong_web_bg.wasm"
fi
cp web/index.html "$dist/"

# the sample scenes, each with the files it names and its licence
assets="${SHARED:-$here/../shared}/assets"
if [ -d "$assets" ]; then
    mkdir -p "$dist/samples"
    entries=()
    for scene in "$assets"/*/*.toml; do
        dir="$(dirname "$scene")"
        name="$(basename "$dir")"
        files=("$(basename "$scene")")
        while IFS= read -r f; do files+=("$f"); done < <(sed -n 's/^[a-z_]*\(mesh\|texture\) = "\([^"]*\)"$/\2/p' "$scene" | sort -u)
        mkdir -p "$dist/samples/$name"
        for f in "${files[@]}"; do cp "$dir/$f" "$dist/samples/$name/"; done
        for f in LICENSE.md SOURCE.txt copyright; do [ -f "$dir/$f" ] && cp "$dir/$f" "$dist/samples/$name/"; done
        list="$(printf '"%s",' "${files[@]}")"
        entries+=("{\"name\":\"$name\",\"title\":\"$name\",\"files\":[${list%,}]}")
    done
    (IFS=,; echo "[${entries[*]}]") > "$dist/samples/index.json"
fi
echo "build-web: $(du -sh "$dist" | cut -f1) in $dist; serve it with: python3 -m http.server -d web/dist 8000"
