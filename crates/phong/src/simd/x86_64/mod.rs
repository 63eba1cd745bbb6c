//! AVX2 on x86-64: the [`Avx2`] token, its eight-lane numbers, and the
//! stages' AVX2 paths (each beside the portable code it is held to, byte
//! for byte, by tests):
//!
//! - `fused`: interpolation, the fragment shader and the output merge of
//!   the chapter's case in one pass (the model itself is
//!   [`crate::lighting`], instantiated here with [`F8`]);
//! - `raster`: the rasterizer's coverage and depth test in 8-pixel rows;
//! - `texture`: the bilinear sampler with gathers;
//! - `shadow`: the shadow test of eight fragments, the map read by gathers.
//!
//! A value of [`Avx2`] exists only where `Avx2::new` found AVX2 (and FMA
//! is not used: every operation is the scalar one), so each operation on
//! [`F8`], [`M8`] and [`I8`], which only an `Avx2` can make, is sound.

#![allow(unsafe_code)]

pub(crate) mod fragment;
// public for the criterion benches only
#[doc(hidden)]
pub mod fused;
pub(crate) mod raster;
pub(crate) mod shadow;
pub(crate) mod texture;

use std::arch::x86_64::*;
use std::ops::{Add, BitAnd, BitOr, Div, Mul, Neg, Not, Sub};

use super::{LaneBits, LaneMask, Real, Simd};

/// Proof that this CPU has AVX2: made only by `Avx2::new`, after asking.
#[derive(Clone, Copy, Debug)]
pub struct Avx2(());

impl Avx2 {
    /// The token, if the CPU has AVX2. (Called by [`super::Isa::detect`]:
    /// the rest of phong gets the token from there.)
    pub(crate) fn new() -> Option<Avx2> {
        std::arch::is_x86_feature_detected!("avx2").then_some(Avx2(()))
    }
}

/// Eight floats in one AVX2 register.
#[derive(Clone, Copy, Debug)]
#[repr(transparent)]
pub struct F8(__m256);

/// Eight lane masks (all bits set where on), as floats' bits.
#[derive(Clone, Copy, Debug)]
#[repr(transparent)]
pub struct M8(__m256);

/// Eight 32-bit integers.
#[derive(Clone, Copy, Debug)]
#[repr(transparent)]
pub struct I8(__m256i);

/// Runs an AVX2 intrinsic. SAFETY (for every use below): an operand of
/// these types exists only where an [`Avx2`] token was made, that is on a
/// CPU with AVX2; the intrinsics touch no memory.
macro_rules! avx2 {
    ($e:expr) => {
        unsafe { $e }
    };
}

impl Simd for Avx2 {
    type F = F8;
    #[inline(always)]
    fn splat(self, x: f32) -> F8 {
        F8(avx2!(_mm256_set1_ps(x)))
    }
    #[inline(always)]
    fn splat_bits(self, x: i32) -> I8 {
        I8(avx2!(_mm256_set1_epi32(x)))
    }
}

impl Avx2 {
    /// An `__m256` of floats as lanes.
    #[inline(always)]
    pub fn f8(self, x: __m256) -> F8 {
        F8(x)
    }

    /// A mask from a compare's `__m256`.
    #[inline(always)]
    pub fn m8(self, x: __m256) -> M8 {
        M8(x)
    }
}

macro_rules! float_op {
    ($trait:ident, $f:ident, $intrinsic:ident) => {
        impl $trait for F8 {
            type Output = F8;
            #[inline(always)]
            fn $f(self, o: F8) -> F8 {
                F8(avx2!($intrinsic(self.0, o.0)))
            }
        }
    };
}
float_op!(Add, add, _mm256_add_ps);
float_op!(Sub, sub, _mm256_sub_ps);
float_op!(Mul, mul, _mm256_mul_ps);
float_op!(Div, div, _mm256_div_ps);

impl Neg for F8 {
    type Output = F8;
    #[inline(always)]
    fn neg(self) -> F8 {
        F8(avx2!(_mm256_xor_ps(self.0, _mm256_set1_ps(-0.0))))
    }
}

impl Real for F8 {
    type Mask = M8;
    type Bits = I8;
    #[inline(always)]
    fn max(self, o: F8) -> F8 {
        // maxps: the first operand where it is greater, else the second
        F8(avx2!(_mm256_max_ps(self.0, o.0)))
    }
    #[inline(always)]
    fn min(self, o: F8) -> F8 {
        F8(avx2!(_mm256_min_ps(self.0, o.0)))
    }
    #[inline(always)]
    fn gt(self, o: F8) -> M8 {
        M8(avx2!(_mm256_cmp_ps::<_CMP_GT_OQ>(self.0, o.0)))
    }
    #[inline(always)]
    fn lt(self, o: F8) -> M8 {
        M8(avx2!(_mm256_cmp_ps::<_CMP_LT_OQ>(self.0, o.0)))
    }
    #[inline(always)]
    fn ge(self, o: F8) -> M8 {
        M8(avx2!(_mm256_cmp_ps::<_CMP_GE_OQ>(self.0, o.0)))
    }
    #[inline(always)]
    fn sqrt(self) -> F8 {
        F8(avx2!(_mm256_sqrt_ps(self.0)))
    }
    #[inline(always)]
    fn to_bits(self) -> I8 {
        I8(avx2!(_mm256_castps_si256(self.0)))
    }
    #[inline(always)]
    fn select(m: M8, t: F8, f: F8) -> F8 {
        F8(avx2!(_mm256_blendv_ps(f.0, t.0, m.0)))
    }
    #[inline(always)]
    fn and(self, m: M8) -> F8 {
        F8(avx2!(_mm256_and_ps(self.0, m.0)))
    }
}

macro_rules! int_op {
    ($trait:ident, $f:ident, $intrinsic:ident) => {
        impl $trait for I8 {
            type Output = I8;
            #[inline(always)]
            fn $f(self, o: I8) -> I8 {
                I8(avx2!($intrinsic(self.0, o.0)))
            }
        }
    };
}
int_op!(Add, add, _mm256_add_epi32);
int_op!(Sub, sub, _mm256_sub_epi32);
int_op!(BitAnd, bitand, _mm256_and_si256);
int_op!(BitOr, bitor, _mm256_or_si256);

impl LaneBits for I8 {
    type Mask = M8;
    type Float = F8;
    #[inline(always)]
    fn to_float_bits(self) -> F8 {
        F8(avx2!(_mm256_castsi256_ps(self.0)))
    }
    #[inline(always)]
    fn to_float(self) -> F8 {
        F8(avx2!(_mm256_cvtepi32_ps(self.0)))
    }
    #[inline(always)]
    fn shr<const K: i32>(self) -> I8 {
        I8(avx2!(_mm256_srli_epi32::<K>(self.0)))
    }
    #[inline(always)]
    fn shl<const K: i32>(self) -> I8 {
        I8(avx2!(_mm256_slli_epi32::<K>(self.0)))
    }
    #[inline(always)]
    fn gt(self, o: I8) -> M8 {
        M8(avx2!(_mm256_castsi256_ps(_mm256_cmpgt_epi32(self.0, o.0))))
    }
}

impl BitAnd for M8 {
    type Output = M8;
    #[inline(always)]
    fn bitand(self, o: M8) -> M8 {
        M8(avx2!(_mm256_and_ps(self.0, o.0)))
    }
}

impl BitOr for M8 {
    type Output = M8;
    #[inline(always)]
    fn bitor(self, o: M8) -> M8 {
        M8(avx2!(_mm256_or_ps(self.0, o.0)))
    }
}

impl Not for M8 {
    type Output = M8;
    #[inline(always)]
    fn not(self) -> M8 {
        M8(avx2!(_mm256_xor_ps(self.0, _mm256_castsi256_ps(_mm256_set1_epi32(-1)))))
    }
}

impl LaneMask for M8 {}
