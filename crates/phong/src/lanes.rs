//! Eight fragments at once: `F8` holds one value for each of eight lanes.
//!
//! Every operation is a plain loop over the eight lanes, which the compiler
//! turns into one SIMD instruction: AVX2 where the CPU has it (the fragment
//! stage checks at run time), two SSE2 instructions otherwise. The lanes do
//! exactly what the scalar code does, operation for operation, so both paths
//! give the same bits.

#![allow(clippy::needless_range_loop)] // lane loops are the point here

use std::ops::{Add, Div, Mul, Sub};

/// Lanes per batch.
pub const LANES: usize = 8;

#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[repr(C, align(32))]
pub struct F8(pub [f32; LANES]);

macro_rules! lanewise {
    ($trait:ident, $f:ident, $op:tt) => {
        impl $trait for F8 {
            type Output = F8;
            #[inline(always)]
            fn $f(self, o: F8) -> F8 {
                let mut r = [0.0; LANES];
                for i in 0..LANES {
                    r[i] = self.0[i] $op o.0[i];
                }
                F8(r)
            }
        }
    };
}
lanewise!(Add, add, +);
lanewise!(Sub, sub, -);
lanewise!(Mul, mul, *);
lanewise!(Div, div, /);

impl F8 {
    #[inline(always)]
    pub fn splat(x: f32) -> F8 {
        F8([x; LANES])
    }

    #[inline(always)]
    fn map(self, f: impl Fn(f32) -> f32) -> F8 {
        let mut r = [0.0; LANES];
        for i in 0..LANES {
            r[i] = f(self.0[i]);
        }
        F8(r)
    }

    #[inline(always)]
    fn zip(self, o: F8, f: impl Fn(f32, f32) -> f32) -> F8 {
        let mut r = [0.0; LANES];
        for i in 0..LANES {
            r[i] = f(self.0[i], o.0[i]);
        }
        F8(r)
    }

    #[inline(always)]
    pub fn sqrt(self) -> F8 {
        self.map(f32::sqrt)
    }

    /// max(self, o), with o chosen when self is NaN (as `f32::max`).
    #[inline(always)]
    pub fn max(self, o: F8) -> F8 {
        self.zip(o, |a, b| if a > b { a } else { b })
    }

    /// min(self, o), with o chosen when self is NaN.
    #[inline(always)]
    pub fn min(self, o: F8) -> F8 {
        self.zip(o, |a, b| if a < b { a } else { b })
    }

    /// `t` where `mask` is set, else `f`.
    #[inline(always)]
    pub fn select(mask: [bool; LANES], t: F8, f: F8) -> F8 {
        let mut r = [0.0; LANES];
        for i in 0..LANES {
            r[i] = if mask[i] { t.0[i] } else { f.0[i] };
        }
        F8(r)
    }

    /// On where self < o (false for NaN).
    #[inline(always)]
    pub fn lt(self, o: F8) -> M8 {
        let mut r = [0; LANES];
        for i in 0..LANES {
            r[i] = if self.0[i] < o.0[i] { u32::MAX } else { 0 };
        }
        M8(r)
    }

    #[inline(always)]
    pub fn gt(self, o: F8) -> [bool; LANES] {
        let mut r = [false; LANES];
        for i in 0..LANES {
            r[i] = self.0[i] > o.0[i];
        }
        r
    }
}

/// [`crate::pipeline::output::to_unorm8`] of three colour channels, packed
/// per lane as `r | g << 8 | b << 16`.
///
/// Written with SSE2 intrinsics, which every x86-64 CPU has (in two halves
/// of four lanes): left to itself the compiler turns this into scalar code.
/// Same operations as the scalar version, so the same bytes.
#[inline(always)]
pub fn pack_rgb8(r: F8, g: F8, b: F8) -> [u32; LANES] {
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::x86_64::*;
        let mut out = [0u32; LANES];
        for half in 0..2 {
            // SAFETY: SSE2 is part of x86-64; the pointers cover four lanes.
            unsafe {
                let unorm = |c: &F8| {
                    let v = _mm_loadu_ps(c.0.as_ptr().add(4 * half));
                    // max(c, 0) with NaN → 0, then min(c, 1): operand order as
                    // in the scalar code (maxps returns the second operand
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
                _mm_storeu_si128(out.as_mut_ptr().add(4 * half) as *mut __m128i, px);
            }
        }
        out
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        let mut out = [0u32; LANES];
        for i in 0..LANES {
            out[i] = crate::pipeline::output::to_unorm8(r.0[i]) as u32
                | (crate::pipeline::output::to_unorm8(g.0[i]) as u32) << 8
                | (crate::pipeline::output::to_unorm8(b.0[i]) as u32) << 16;
        }
        out
    }
}

/// A lane mask: all bits set in a lane that is on, none in one that is off.
/// (32-bit lanes like the data, so that selects stay SIMD.)
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[repr(C, align(32))]
pub struct M8(pub [u32; LANES]);

impl M8 {
    pub const ALL: M8 = M8([u32::MAX; LANES]);

    #[inline(always)]
    pub fn and(self, o: M8) -> M8 {
        let mut r = [0; LANES];
        for i in 0..LANES {
            r[i] = self.0[i] & o.0[i];
        }
        M8(r)
    }

    #[inline(always)]
    pub fn any(self) -> bool {
        let mut acc = 0;
        for i in 0..LANES {
            acc |= self.0[i];
        }
        acc != 0
    }

    #[inline(always)]
    pub fn on(self, i: usize) -> bool {
        self.0[i] != 0
    }

    /// `t` where on, else `f`, bit by bit.
    #[inline(always)]
    pub fn select_u32(self, t: [u32; LANES], f: [u32; LANES]) -> [u32; LANES] {
        let mut r = [0; LANES];
        for i in 0..LANES {
            r[i] = (self.0[i] & t[i]) | (!self.0[i] & f[i]);
        }
        r
    }

    #[inline(always)]
    pub fn select(self, t: F8, f: F8) -> F8 {
        F8(self.select_u32(t.0.map(f32::to_bits), f.0.map(f32::to_bits)).map(f32::from_bits))
    }
}

/// Eight 32-bit integer lanes.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[repr(C, align(32))]
pub struct I8(pub [i32; LANES]);

impl I8 {
    #[inline(always)]
    pub fn splat(x: i32) -> I8 {
        I8([x; LANES])
    }

    /// 0, k, 2k, … 7k.
    #[inline(always)]
    pub fn ramp(k: i32) -> I8 {
        let mut r = [0; LANES];
        for i in 0..LANES {
            r[i] = k * i as i32;
        }
        I8(r)
    }

    /// Lane-wise sum, wrapping (edge values never come near i32's range).
    #[inline(always)]
    pub fn plus(self, o: I8) -> I8 {
        let mut r = [0; LANES];
        for i in 0..LANES {
            r[i] = self.0[i].wrapping_add(o.0[i]);
        }
        I8(r)
    }

    #[inline(always)]
    pub fn bits_or(self, o: I8) -> I8 {
        let mut r = [0; LANES];
        for i in 0..LANES {
            r[i] = self.0[i] | o.0[i];
        }
        I8(r)
    }

    /// On where the lane is ≥ 0.
    #[inline(always)]
    pub fn non_negative(self) -> M8 {
        let mut r = [0; LANES];
        for i in 0..LANES {
            // the sign bit, spread over the lane and inverted
            r[i] = !((self.0[i] >> 31) as u32);
        }
        M8(r)
    }

    #[inline(always)]
    pub fn to_f32(self) -> F8 {
        let mut r = [0.0; LANES];
        for i in 0..LANES {
            r[i] = self.0[i] as f32;
        }
        F8(r)
    }
}

/// A vector of eight lanes: x, y, z each an `F8`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct V8 {
    pub x: F8,
    pub y: F8,
    pub z: F8,
}

impl V8 {
    #[inline(always)]
    pub fn splat(v: glam::Vec3) -> V8 {
        V8 { x: F8::splat(v.x), y: F8::splat(v.y), z: F8::splat(v.z) }
    }

    #[inline(always)]
    pub fn dot(self, o: V8) -> F8 {
        self.x * o.x + self.y * o.y + self.z * o.z
    }

    #[inline(always)]
    pub fn scale(self, k: F8) -> V8 {
        V8 { x: self.x * k, y: self.y * k, z: self.z * k }
    }

    /// [`crate::math::normalize`] lane by lane: unit length by a fast
    /// reciprocal square root, or zero where |v|² is zero, infinite or NaN.
    #[inline(always)]
    pub fn normalize_or_zero(self) -> V8 {
        let d = self.x * self.x + self.y * self.y + self.z * self.z;
        let mut r = F8::default();
        let mut ok = M8::default();
        for i in 0..LANES {
            let x = d.0[i];
            let half = 0.5 * x;
            let y = f32::from_bits(0x5f37_5a86u32.wrapping_sub(x.to_bits() >> 1));
            let y = y * (1.5 - half * y * y);
            r.0[i] = y * (1.5 - half * y * y);
            let bits = x.to_bits() as i32;
            ok.0[i] = ((bits > 0) & (bits < 0x7f80_0000)) as u32 * u32::MAX;
        }
        let zero = F8::splat(0.0);
        V8 { x: ok.select(self.x * r, zero), y: ok.select(self.y * r, zero), z: ok.select(self.z * r, zero) }
    }
}

macro_rules! componentwise {
    ($trait:ident, $f:ident, $op:tt) => {
        impl $trait for V8 {
            type Output = V8;
            #[inline(always)]
            fn $f(self, o: V8) -> V8 {
                V8 {
                    x: self.x $op o.x,
                    y: self.y $op o.y,
                    z: self.z $op o.z,
                }
            }
        }
    };
}
componentwise!(Add, add, +);
componentwise!(Sub, sub, -);
// the component-wise product ⊗
componentwise!(Mul, mul, *);

/// [`crate::math::pow`] in eight lanes, the same operations in the same
/// order.
#[inline(always)]
pub fn pow(x: F8, y: F8) -> F8 {
    let mut r = [0.0; LANES];
    for i in 0..LANES {
        r[i] = crate::math::pow(x.0[i], y.0[i]);
    }
    F8(r)
}
