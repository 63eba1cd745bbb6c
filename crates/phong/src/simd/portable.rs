//! Many fragments at once, portably: `F<N>` holds one value for each of N
//! lanes.
//!
//! Every operation is a plain loop over the lanes, which the compiler turns
//! into SIMD instructions: AVX2 where a stage is compiled for it (behind
//! the [`super::Isa`] token), SSE2 otherwise, SIMD128 on wasm32. The rasterizer works on groups of eight
//! (`F8`, one AVX2 register); the fragment stage shades sixteen (`F16`) so
//! that two independent chains of arithmetic interleave and hide each
//! other's latency. The lanes do exactly what the scalar code does,
//! operation for operation, so every path gives the same bits.

#![allow(clippy::needless_range_loop)] // lane loops are the point here

use std::ops::{Add, BitAnd, BitOr, Div, Mul, Neg, Not, Sub};

use super::{LaneBits, LaneMask, Real, Simd, V3};

/// N lanes, portably: the token of plain lane loops (always available).
#[derive(Clone, Copy, Debug, Default)]
pub struct Portable<const N: usize>;

impl<const N: usize> Simd for Portable<N> {
    type F = F<N>;
    #[inline(always)]
    fn splat(self, x: f32) -> F<N> {
        F([x; N])
    }
    #[inline(always)]
    fn splat_bits(self, x: i32) -> I<N> {
        I([x; N])
    }
}

/// Lanes of the rasterizer's groups.
pub const LANES: usize = 8;

/// N floats, one per lane.
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C, align(32))]
pub struct F<const N: usize>(pub [f32; N]);
/// Eight lanes: one AVX2 register.
pub type F8 = F<8>;
/// Sixteen lanes: the fragment stage's groups.
pub type F16 = F<16>;

impl<const N: usize> Default for F<N> {
    fn default() -> Self {
        F([0.0; N])
    }
}

macro_rules! lanewise {
    ($trait:ident, $f:ident, $op:tt) => {
        impl<const N: usize> $trait for F<N> {
            type Output = F<N>;
            #[inline(always)]
            fn $f(self, o: F<N>) -> F<N> {
                let mut r = [0.0; N];
                for i in 0..N {
                    r[i] = self.0[i] $op o.0[i];
                }
                F(r)
            }
        }
    };
}
lanewise!(Add, add, +);
lanewise!(Sub, sub, -);
lanewise!(Mul, mul, *);
lanewise!(Div, div, /);

impl<const N: usize> F<N> {
    /// `x` in every lane.
    #[inline(always)]
    pub fn splat(x: f32) -> F<N> {
        F([x; N])
    }

    #[inline(always)]
    fn zip(self, o: F<N>, f: impl Fn(f32, f32) -> f32) -> F<N> {
        let mut r = [0.0; N];
        for i in 0..N {
            r[i] = f(self.0[i], o.0[i]);
        }
        F(r)
    }

    /// max(self, o), with o chosen when self is NaN (as `f32::max` with a
    /// non-NaN `o`).
    #[inline(always)]
    pub fn max(self, o: F<N>) -> F<N> {
        self.zip(o, |a, b| if a > b { a } else { b })
    }

    /// min(self, o), with o chosen when self is NaN.
    #[inline(always)]
    pub fn min(self, o: F<N>) -> F<N> {
        self.zip(o, |a, b| if a < b { a } else { b })
    }

    /// Lanes `from .. from + K` as a narrower vector.
    #[inline(always)]
    pub fn part<const K: usize>(self, from: usize) -> F<K> {
        F(std::array::from_fn(|i| self.0[from + i]))
    }
}

impl<const N: usize> Neg for F<N> {
    type Output = F<N>;
    #[inline(always)]
    fn neg(self) -> F<N> {
        F(self.0.map(|x| -x))
    }
}

impl<const N: usize> F<N> {
    #[inline(always)]
    fn compare(self, o: F<N>, f: impl Fn(f32, f32) -> bool) -> M<N> {
        let mut r = [0; N];
        for i in 0..N {
            r[i] = if f(self.0[i], o.0[i]) { u32::MAX } else { 0 };
        }
        M(r)
    }
}

impl<const N: usize> Real for F<N> {
    type Mask = M<N>;
    type Bits = I<N>;
    #[inline(always)]
    fn max(self, o: F<N>) -> F<N> {
        F::max(self, o)
    }
    #[inline(always)]
    fn min(self, o: F<N>) -> F<N> {
        F::min(self, o)
    }
    #[inline(always)]
    fn gt(self, o: F<N>) -> M<N> {
        self.compare(o, |a, b| a > b)
    }
    #[inline(always)]
    fn lt(self, o: F<N>) -> M<N> {
        self.compare(o, |a, b| a < b)
    }
    #[inline(always)]
    fn ge(self, o: F<N>) -> M<N> {
        self.compare(o, |a, b| a >= b)
    }
    #[inline(always)]
    fn sqrt(self) -> F<N> {
        F(self.0.map(f32::sqrt))
    }
    #[inline(always)]
    fn to_bits(self) -> I<N> {
        I(self.0.map(|x| x.to_bits() as i32))
    }
    #[inline(always)]
    fn select(m: M<N>, t: F<N>, f: F<N>) -> F<N> {
        m.select(t, f)
    }
    #[inline(always)]
    fn and(self, m: M<N>) -> F<N> {
        let mut r = [0.0; N];
        for i in 0..N {
            r[i] = f32::from_bits(self.0[i].to_bits() & m.0[i]);
        }
        F(r)
    }
}

/// [`crate::colour::to_unorm8`] of three colour channels, packed
/// per lane as `r | g << 8 | b << 16`.
///
/// Written with SSE2 intrinsics, which every x86-64 CPU has (four lanes at
/// a time): left to itself the compiler turns this into scalar code. Same
/// operations as the scalar version, so the same bytes.
#[inline(always)]
pub fn pack_rgb8<const N: usize>(r: F<N>, g: F<N>, b: F<N>) -> [u32; N] {
    let mut out = [0u32; N];
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::x86_64::*;
        assert!(N.is_multiple_of(4));
        for quarter in 0..N / 4 {
            // SAFETY: SSE2 is part of x86-64; the pointers cover four lanes.
            unsafe {
                let unorm = |c: &F<N>| {
                    let v = _mm_loadu_ps(c.0.as_ptr().add(4 * quarter));
                    // max(c, 0) with NaN → 0, then min(c, 1): operand order
                    // as in the scalar code (maxps returns the second operand
                    // when either is NaN)
                    let v = _mm_max_ps(v, _mm_setzero_ps());
                    let v = _mm_min_ps(v, _mm_set1_ps(1.0));
                    let t = _mm_add_ps(_mm_mul_ps(v, _mm_set1_ps(255.0 / 256.0)), _mm_set1_ps(32768.0));
                    _mm_and_si128(_mm_castps_si128(t), _mm_set1_epi32(0xff))
                };
                let px = _mm_or_si128(
                    _mm_or_si128(unorm(&r), _mm_slli_epi32::<8>(unorm(&g))),
                    _mm_slli_epi32::<16>(unorm(&b)),
                );
                _mm_storeu_si128(out.as_mut_ptr().add(4 * quarter) as *mut __m128i, px);
            }
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    for i in 0..N {
        use crate::colour::to_unorm8;
        out[i] = to_unorm8(r.0[i]) as u32 | (to_unorm8(g.0[i]) as u32) << 8 | (to_unorm8(b.0[i]) as u32) << 16;
    }
    out
}

/// A lane mask: all bits set in a lane that is on, none in one that is off.
/// (32-bit lanes like the data, so that selects stay SIMD.)
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(C, align(32))]
pub struct M<const N: usize>(pub [u32; N]);
/// Eight masks.
pub type M8 = M<8>;

impl<const N: usize> Default for M<N> {
    fn default() -> Self {
        M([0; N])
    }
}

impl<const N: usize> M<N> {
    /// Every lane on.
    pub const ALL: M<N> = M([u32::MAX; N]);

    /// On where both are.
    #[inline(always)]
    pub fn and(self, o: M<N>) -> M<N> {
        let mut r = [0; N];
        for i in 0..N {
            r[i] = self.0[i] & o.0[i];
        }
        M(r)
    }

    /// Whether any lane is on.
    #[inline(always)]
    pub fn any(self) -> bool {
        let mut acc = 0;
        for i in 0..N {
            acc |= self.0[i];
        }
        acc != 0
    }

    /// Whether lane `i` is on.
    #[inline(always)]
    pub fn on(self, i: usize) -> bool {
        self.0[i] != 0
    }

    /// `t` where on, else `f`, bit by bit.
    #[inline(always)]
    pub fn select_u32(self, t: [u32; N], f: [u32; N]) -> [u32; N] {
        let mut r = [0; N];
        for i in 0..N {
            r[i] = (self.0[i] & t[i]) | (!self.0[i] & f[i]);
        }
        r
    }

    /// `t` where on, else `f`.
    #[inline(always)]
    pub fn select(self, t: F<N>, f: F<N>) -> F<N> {
        F(self.select_u32(t.0.map(f32::to_bits), f.0.map(f32::to_bits)).map(f32::from_bits))
    }
}

impl<const N: usize> BitAnd for M<N> {
    type Output = M<N>;
    #[inline(always)]
    fn bitand(self, o: M<N>) -> M<N> {
        self.and(o)
    }
}

impl<const N: usize> BitOr for M<N> {
    type Output = M<N>;
    #[inline(always)]
    fn bitor(self, o: M<N>) -> M<N> {
        let mut r = [0; N];
        for i in 0..N {
            r[i] = self.0[i] | o.0[i];
        }
        M(r)
    }
}

impl<const N: usize> Not for M<N> {
    type Output = M<N>;
    #[inline(always)]
    fn not(self) -> M<N> {
        M(self.0.map(|m| !m))
    }
}

impl<const N: usize> LaneMask for M<N> {}

/// N 32-bit integer lanes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(C, align(32))]
pub struct I<const N: usize>(pub [i32; N]);
/// Eight integers.
pub type I8 = I<8>;

impl<const N: usize> I<N> {
    /// `x` in every lane.
    #[inline(always)]
    pub fn splat(x: i32) -> I<N> {
        I([x; N])
    }

    /// 0, k, 2k, …
    #[inline(always)]
    pub fn ramp(k: i32) -> I<N> {
        let mut r = [0; N];
        for i in 0..N {
            r[i] = k * i as i32;
        }
        I(r)
    }

    /// Lane-wise sum, wrapping (edge values never come near i32's range).
    #[inline(always)]
    pub fn plus(self, o: I<N>) -> I<N> {
        let mut r = [0; N];
        for i in 0..N {
            r[i] = self.0[i].wrapping_add(o.0[i]);
        }
        I(r)
    }

    /// Lane-wise bitwise or.
    #[inline(always)]
    pub fn bits_or(self, o: I<N>) -> I<N> {
        let mut r = [0; N];
        for i in 0..N {
            r[i] = self.0[i] | o.0[i];
        }
        I(r)
    }

    /// On where the lane is ≥ 0.
    #[inline(always)]
    pub fn non_negative(self) -> M<N> {
        let mut r = [0; N];
        for i in 0..N {
            // the sign bit, spread over the lane and inverted
            r[i] = !((self.0[i] >> 31) as u32);
        }
        M(r)
    }

    /// Each lane as a float.
    #[inline(always)]
    pub fn to_f32(self) -> F<N> {
        let mut r = [0.0; N];
        for i in 0..N {
            r[i] = self.0[i] as f32;
        }
        F(r)
    }
}

macro_rules! integer_lanewise {
    ($trait:ident, $f:ident, $op:ident) => {
        impl<const N: usize> $trait for I<N> {
            type Output = I<N>;
            #[inline(always)]
            fn $f(self, o: I<N>) -> I<N> {
                let mut r = [0; N];
                for i in 0..N {
                    r[i] = self.0[i].$op(o.0[i]);
                }
                I(r)
            }
        }
    };
}
integer_lanewise!(Add, add, wrapping_add);
integer_lanewise!(Sub, sub, wrapping_sub);
integer_lanewise!(BitAnd, bitand, bitand);
integer_lanewise!(BitOr, bitor, bitor);

impl<const N: usize> LaneBits for I<N> {
    type Mask = M<N>;
    type Float = F<N>;
    #[inline(always)]
    fn to_float_bits(self) -> F<N> {
        F(self.0.map(|b| f32::from_bits(b as u32)))
    }
    #[inline(always)]
    fn to_float(self) -> F<N> {
        self.to_f32()
    }
    #[inline(always)]
    fn shr<const K: i32>(self) -> I<N> {
        I(self.0.map(|b| ((b as u32) >> K) as i32))
    }
    #[inline(always)]
    fn shl<const K: i32>(self) -> I<N> {
        I(self.0.map(|b| ((b as u32) << K) as i32))
    }
    #[inline(always)]
    fn gt(self, o: I<N>) -> M<N> {
        let mut r = [0; N];
        for i in 0..N {
            r[i] = if self.0[i] > o.0[i] { u32::MAX } else { 0 };
        }
        M(r)
    }
}

/// Vectors in N lanes: x, y, z each an `F<N>`.
pub type V<const N: usize> = V3<F<N>>;
/// Eight vectors.
pub type V8 = V<8>;
/// Sixteen vectors.
pub type V16 = V<16>;
