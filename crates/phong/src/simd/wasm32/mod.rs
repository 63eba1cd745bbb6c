//! SIMD128 on wasm32 (the web page): the [`Simd128`] token and the stages'
//! SIMD128 paths, each beside the portable code it is held to, byte for
//! byte, by the same tests as the AVX2 ones (run under WASI on Node.js):
//!
//! - `raster`: the rasterizer's coverage and depth test in rows of eight
//!   pixels (two 4-lane halves), with the hidden-block test, and the
//!   varyings' interpolation, as `simd::x86_64::raster` does them.
//!
//! WebAssembly has no run-time feature test: a module either was compiled
//! with SIMD128 (`-C target-feature=+simd128`, as scripts/build-web.sh
//! does) or not, and an engine without SIMD128 refuses the whole module.
//! So [`Simd128::new`] answers at compile time.

#![allow(unsafe_code)]

pub(crate) mod raster;

/// Proof that this module was compiled with SIMD128.
#[derive(Clone, Copy, Debug)]
pub struct Simd128(());

impl Simd128 {
    /// The token (called by [`super::Isa::detect`]).
    pub(crate) fn new() -> Option<Simd128> {
        Some(Simd128(()))
    }
}
