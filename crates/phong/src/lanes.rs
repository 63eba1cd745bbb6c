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

    /// `t` where `mask` is set, else `f`.
    #[inline(always)]
    pub fn select(mask: [bool; LANES], t: F8, f: F8) -> F8 {
        let mut r = [0.0; LANES];
        for i in 0..LANES {
            r[i] = if mask[i] { t.0[i] } else { f.0[i] };
        }
        F8(r)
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

    /// Unit length, or zero where the length is zero (or not finite), as
    /// `Vec3::normalize_or_zero` does lane by lane.
    #[inline(always)]
    pub fn normalize_or_zero(self) -> V8 {
        let len = self.dot(self).sqrt();
        let rcp = F8::splat(1.0) / len;
        let mut ok = [false; LANES];
        for i in 0..LANES {
            ok[i] = rcp.0[i].is_finite() && rcp.0[i] > 0.0;
        }
        let zero = F8::splat(0.0);
        V8 {
            x: F8::select(ok, self.x * rcp, zero),
            y: F8::select(ok, self.y * rcp, zero),
            z: F8::select(ok, self.z * rcp, zero),
        }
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
