#!/usr/bin/env bash
# The library's tests compiled to WebAssembly with SIMD128, as the web page
# is, and run on Node.js (web/test/wasi-run.mjs, a JavaScript WASI): the
# SIMD128 rasterizer held to the portable one bit for bit
# (tests/rasterizer.rs), the SIMD128 fused pass to the general path
# (tests/fused.rs), and whole frames, shadows and kept geometry through
# the page's paths. Installs the wasm32-wasip1 target (rustup)
# where it is missing, and the runner's npm package.
# Needs: Node.js 20 or later and npm.
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
cd "$here"
if ! rustup target list --installed | grep -qx wasm32-wasip1; then
    rustup target add wasm32-wasip1
fi
(cd web/test && npm ci --no-audit --no-fund --silent)
export CARGO_TARGET_WASM32_WASIP1_RUNNER="node $here/web/test/wasi-run.mjs --dir $here/crates/phong/tests --scratch $here/target/tmp"
export CARGO_TARGET_WASM32_WASIP1_RUSTFLAGS="-C target-feature=+simd128" CARGO_PROFILE_RELEASE_DEBUG=0
cargo test --release --locked -p phong --target wasm32-wasip1 \
    --test rasterizer --test fused --test kept_geometry --test shadows --test lighting --test extensions \
    --test analytic_sphere
# and the SIMD128 modules' own tests (the sampler and the 8-bit packing
# against the scalar code)
cargo test --release --locked -p phong --target wasm32-wasip1 --lib -- simd::wasm32
