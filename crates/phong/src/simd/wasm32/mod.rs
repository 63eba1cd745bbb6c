//! SIMD128 on wasm32 (the web page): the [`Simd128`] token, its four-lane
//! numbers, and the stages' SIMD128 paths, each beside the portable code
//! it is held to, byte for byte, by the same tests as the AVX2 ones (run
//! under WASI on Node.js):
//!
//! - `fused`: interpolation, the fragment shader and the output merge of
//!   the chapter's case in one pass, four pixels at a time (the model
//!   itself is [`crate::lighting`], instantiated here with [`F4`]), as
//!   `simd::x86_64::fused` does it with eight;
//! - `raster`: the rasterizer's coverage and depth test in rows of eight
//!   pixels (two 4-lane halves; small triangles four pixels at a time),
//!   with the hidden-block test, and the varyings' interpolation, as
//!   `simd::x86_64::raster` does them;
//! - `texture`: the bilinear sampler of four texture coordinates.
//!
//! WebAssembly has no run-time feature test: a module either was compiled
//! with SIMD128 (`-C target-feature=+simd128`, as scripts/build-web.sh
//! does) or not, and an engine without SIMD128 refuses the whole module.
//! So [`Simd128::new`] answers at compile time, and the operations on
//! [`F4`], [`M4`] and [`I4`] need no token to be sound.

#![allow(unsafe_code)]

// public for the criterion benches only, as x86_64's
#[doc(hidden)]
pub mod fused;
pub(crate) mod raster;
pub(crate) mod texture;

use core::arch::wasm32::*;
use std::ops::{Add, BitAnd, BitOr, Div, Mul, Neg, Not, Sub};

use super::{LaneBits, LaneMask, Real, Simd};

/// Proof that this module was compiled with SIMD128.
#[derive(Clone, Copy, Debug)]
pub struct Simd128(());

impl Simd128 {
    /// The token (called by [`super::Isa::detect`]).
    pub(crate) fn new() -> Option<Simd128> {
        Some(Simd128(()))
    }
}

/// Four floats in one SIMD128 register.
#[derive(Clone, Copy, Debug)]
#[repr(transparent)]
pub struct F4(pub(crate) v128);

/// Four lane masks (all bits set where on).
#[derive(Clone, Copy, Debug)]
#[repr(transparent)]
pub struct M4(pub(crate) v128);

/// Four 32-bit integers.
#[derive(Clone, Copy, Debug)]
#[repr(transparent)]
pub struct I4(pub(crate) v128);

impl Simd for Simd128 {
    type F = F4;
    #[inline(always)]
    fn splat(self, x: f32) -> F4 {
        F4(f32x4_splat(x))
    }
    #[inline(always)]
    fn splat_bits(self, x: i32) -> I4 {
        I4(i32x4_splat(x))
    }
}

macro_rules! float_op {
    ($trait:ident, $f:ident, $intrinsic:ident) => {
        impl $trait for F4 {
            type Output = F4;
            #[inline(always)]
            fn $f(self, o: F4) -> F4 {
                F4($intrinsic(self.0, o.0))
            }
        }
    };
}
float_op!(Add, add, f32x4_add);
float_op!(Sub, sub, f32x4_sub);
float_op!(Mul, mul, f32x4_mul);
float_op!(Div, div, f32x4_div);

impl Neg for F4 {
    type Output = F4;
    #[inline(always)]
    fn neg(self) -> F4 {
        F4(f32x4_neg(self.0))
    }
}

impl Real for F4 {
    type Mask = M4;
    type Bits = I4;
    #[inline(always)]
    fn max(self, o: F4) -> F4 {
        // pmax(a, b) is `a < b ? b : a`: here `o < self ? self : o`, which
        // is o where either is NaN, as the trait asks (f32x4_max is not:
        // it gives NaN)
        F4(f32x4_pmax(o.0, self.0))
    }
    #[inline(always)]
    fn min(self, o: F4) -> F4 {
        // pmin(a, b) is `b < a ? b : a`: here `self < o ? self : o`
        F4(f32x4_pmin(o.0, self.0))
    }
    #[inline(always)]
    fn gt(self, o: F4) -> M4 {
        M4(f32x4_gt(self.0, o.0))
    }
    #[inline(always)]
    fn lt(self, o: F4) -> M4 {
        M4(f32x4_lt(self.0, o.0))
    }
    #[inline(always)]
    fn ge(self, o: F4) -> M4 {
        M4(f32x4_ge(self.0, o.0))
    }
    #[inline(always)]
    fn sqrt(self) -> F4 {
        F4(f32x4_sqrt(self.0))
    }
    #[inline(always)]
    fn to_bits(self) -> I4 {
        I4(self.0)
    }
    #[inline(always)]
    fn select(m: M4, t: F4, f: F4) -> F4 {
        F4(v128_bitselect(t.0, f.0, m.0))
    }
    #[inline(always)]
    fn and(self, m: M4) -> F4 {
        F4(v128_and(self.0, m.0))
    }
}

macro_rules! int_op {
    ($trait:ident, $f:ident, $intrinsic:ident) => {
        impl $trait for I4 {
            type Output = I4;
            #[inline(always)]
            fn $f(self, o: I4) -> I4 {
                I4($intrinsic(self.0, o.0))
            }
        }
    };
}
int_op!(Add, add, i32x4_add);
int_op!(Sub, sub, i32x4_sub);
int_op!(BitAnd, bitand, v128_and);
int_op!(BitOr, bitor, v128_or);

impl LaneBits for I4 {
    type Mask = M4;
    type Float = F4;
    #[inline(always)]
    fn to_float_bits(self) -> F4 {
        F4(self.0)
    }
    #[inline(always)]
    fn to_float(self) -> F4 {
        F4(f32x4_convert_i32x4(self.0))
    }
    #[inline(always)]
    fn shr<const K: i32>(self) -> I4 {
        I4(u32x4_shr(self.0, K as u32))
    }
    #[inline(always)]
    fn shl<const K: i32>(self) -> I4 {
        I4(i32x4_shl(self.0, K as u32))
    }
    #[inline(always)]
    fn gt(self, o: I4) -> M4 {
        M4(i32x4_gt(self.0, o.0))
    }
}

impl BitAnd for M4 {
    type Output = M4;
    #[inline(always)]
    fn bitand(self, o: M4) -> M4 {
        M4(v128_and(self.0, o.0))
    }
}

impl BitOr for M4 {
    type Output = M4;
    #[inline(always)]
    fn bitor(self, o: M4) -> M4 {
        M4(v128_or(self.0, o.0))
    }
}

impl Not for M4 {
    type Output = M4;
    #[inline(always)]
    fn not(self) -> M4 {
        M4(v128_not(self.0))
    }
}

impl LaneMask for M4 {}
