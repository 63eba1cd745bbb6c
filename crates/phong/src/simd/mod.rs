//! The numbers the model is written over: one fragment at a time, or many.
//!
//! The lighting model ([`crate::lighting`]) and its small functions
//! ([`crate::math`]: normalize, pow) are written once, generic over a
//! [`Simd`] token whose [`Simd::F`] holds one float per lane:
//!
//! | token | `F` | where it runs |
//! |---|---|---|
//! | [`Scalar`] | `f32` | one fragment: vertices (Gouraud), maps, `explain`, tests |
//! | [`portable::Portable`] | [`portable::F`]`<N>` | N fragments, plain loops the compiler vectorises |
//! | `x86_64::Avx2` | `x86_64::F8` (one `__m256`) | the fused pass, eight fragments in AVX2 registers |
//! | `wasm32::Simd128` | `wasm32::F4` (one `v128`) | the web page's fused pass, four fragments in SIMD128 |
//!
//! Every operation of [`Real`] is one IEEE operation per lane (no fused
//! multiply-add, no reassociation), so each instantiation gives each lane
//! the bits the scalar one gives: the fast paths are the formula, not a
//! copy of it. The AVX2 token exists only after the CPU was found to have
//! AVX2 ([`Isa::detect`], the one place that looks), which is what makes
//! its safe operations sound.

pub mod portable;
#[cfg(all(target_arch = "wasm32", target_feature = "simd128"))]
pub mod wasm32;
#[cfg(target_arch = "x86_64")]
pub mod x86_64;

use std::ops::{Add, BitAnd, BitOr, Div, Mul, Neg, Not, Sub};

/// Asks for the cache line holding `value` ahead of its use: where a
/// stage reads memory in an order the processor cannot foresee (a mesh's
/// vertices by its indices). Nothing on other targets.
#[inline(always)]
pub fn prefetch<T>(value: &T) {
    // SAFETY: SSE is part of x86-64; a prefetch reads nothing the
    // program sees and cannot fault.
    #[cfg(target_arch = "x86_64")]
    unsafe {
        std::arch::x86_64::_mm_prefetch::<{ std::arch::x86_64::_MM_HINT_T0 }>(value as *const T as *const i8)
    };
    #[cfg(not(target_arch = "x86_64"))]
    let _ = value;
}

#[cfg(all(target_arch = "wasm32", target_feature = "simd128"))]
pub use wasm32::fused;
/// The chapter's case in one pass (interpolation, fragment shader and
/// output merge), in this target's instructions: AVX2 on x86-64, SIMD128
/// on the web page; each takes an [`Isa`] and gives its kernels only
/// where the ISA has its token.
#[cfg(target_arch = "x86_64")]
pub use x86_64::fused;

/// No fused pass on this target: every draw call takes the general path.
#[cfg(not(any(target_arch = "x86_64", all(target_arch = "wasm32", target_feature = "simd128"))))]
pub mod fused {
    use crate::pipeline::fragment::{FragmentUniforms, TileTarget};
    use crate::pipeline::output::TileRows;
    use crate::pipeline::raster::TileFragments;
    use crate::pipeline::setup::Triangles;

    /// No kernel exists here.
    #[derive(Clone, Debug)]
    pub enum Kernel {}

    /// None: the general path computes every draw call.
    pub fn kernels(_: super::Isa, _: &[FragmentUniforms]) -> Option<Vec<Kernel>> {
        None
    }

    /// Never called: there are no kernels.
    pub fn shade_tile(
        _: &[Kernel],
        _: &Triangles,
        _: &mut TileFragments,
        _: TileTarget,
        _: [u8; 3],
        _: &mut TileRows,
        _: bool,
    ) {
    }

    /// Never called: there are no kernels.
    pub fn clear_tile(_: TileTarget, _: [u8; 3], _: &mut TileRows) {}
}

/// An instruction set, as a token: what makes numbers of its kind.
pub trait Simd: Copy {
    /// One float per lane.
    type F: Real;
    /// `x` in every lane.
    fn splat(self, x: f32) -> Self::F;
    /// The integer `x` in every lane.
    fn splat_bits(self, x: i32) -> Bits<Self>;
}

/// The lanes' integers, for the bit-level parts of normalize and pow.
pub type Bits<S> = <<S as Simd>::F as Real>::Bits;
/// The lanes' masks.
pub type Mask<S> = <<S as Simd>::F as Real>::Mask;

/// A float in each lane, with the operations the model needs, each one
/// IEEE operation per lane.
pub trait Real:
    Copy + Add<Output = Self> + Sub<Output = Self> + Mul<Output = Self> + Div<Output = Self> + Neg<Output = Self>
{
    /// One truth value per lane.
    type Mask: LaneMask;
    /// One 32-bit integer per lane.
    type Bits: LaneBits<Mask = Self::Mask, Float = Self>;
    /// `self > o ? self : o`: `o` where either is NaN (as x86's maxps).
    fn max(self, o: Self) -> Self;
    /// `self < o ? self : o`: `o` where either is NaN.
    fn min(self, o: Self) -> Self;
    /// `self > o`, false for NaN.
    fn gt(self, o: Self) -> Self::Mask;
    /// `self < o`, false for NaN.
    fn lt(self, o: Self) -> Self::Mask;
    /// `self ≥ o`, false for NaN.
    fn ge(self, o: Self) -> Self::Mask;
    /// √self, correctly rounded.
    fn sqrt(self) -> Self;
    /// The float's bits as an integer.
    fn to_bits(self) -> Self::Bits;
    /// `t` where `m` is on, else `f`.
    fn select(m: Self::Mask, t: Self, f: Self) -> Self;
    /// `self` where `m` is on, else +0: [`Real::select`] with a zero, in
    /// one bitwise and.
    fn and(self, m: Self::Mask) -> Self;
}

/// A 32-bit integer in each lane (wrapping arithmetic, signed compares).
pub trait LaneBits:
    Copy + Add<Output = Self> + Sub<Output = Self> + BitAnd<Output = Self> + BitOr<Output = Self>
{
    /// The lanes' masks.
    type Mask;
    /// The float of the same lanes.
    type Float;
    /// The bits as a float.
    fn to_float_bits(self) -> Self::Float;
    /// The integer's value as a float (`i as f32`).
    fn to_float(self) -> Self::Float;
    /// Logical shift right by `K`.
    fn shr<const K: i32>(self) -> Self;
    /// Shift left by `K`.
    fn shl<const K: i32>(self) -> Self;
    /// `self > o`, signed.
    fn gt(self, o: Self) -> Self::Mask;
}

/// A truth value in each lane.
pub trait LaneMask: Copy + BitAnd<Output = Self> + BitOr<Output = Self> + Not<Output = Self> {}

/// One fragment at a time: plain `f32`.
#[derive(Clone, Copy, Debug, Default)]
pub struct Scalar;

impl Simd for Scalar {
    type F = f32;
    #[inline(always)]
    fn splat(self, x: f32) -> f32 {
        x
    }
    #[inline(always)]
    fn splat_bits(self, x: i32) -> i32 {
        x
    }
}

impl Real for f32 {
    type Mask = bool;
    type Bits = i32;
    #[inline(always)]
    fn max(self, o: f32) -> f32 {
        if self > o {
            self
        } else {
            o
        }
    }
    #[inline(always)]
    fn min(self, o: f32) -> f32 {
        if self < o {
            self
        } else {
            o
        }
    }
    #[inline(always)]
    fn gt(self, o: f32) -> bool {
        self > o
    }
    #[inline(always)]
    fn lt(self, o: f32) -> bool {
        self < o
    }
    #[inline(always)]
    fn ge(self, o: f32) -> bool {
        self >= o
    }
    #[inline(always)]
    fn sqrt(self) -> f32 {
        f32::sqrt(self)
    }
    #[inline(always)]
    fn to_bits(self) -> i32 {
        f32::to_bits(self) as i32
    }
    #[inline(always)]
    fn select(m: bool, t: f32, f: f32) -> f32 {
        if m {
            t
        } else {
            f
        }
    }
    #[inline(always)]
    fn and(self, m: bool) -> f32 {
        if m {
            self
        } else {
            0.0
        }
    }
}

impl LaneBits for i32 {
    type Mask = bool;
    type Float = f32;
    #[inline(always)]
    fn to_float_bits(self) -> f32 {
        f32::from_bits(self as u32)
    }
    #[inline(always)]
    fn to_float(self) -> f32 {
        self as f32
    }
    #[inline(always)]
    fn shr<const K: i32>(self) -> i32 {
        ((self as u32) >> K) as i32
    }
    #[inline(always)]
    fn shl<const K: i32>(self) -> i32 {
        ((self as u32) << K) as i32
    }
    #[inline(always)]
    fn gt(self, o: i32) -> bool {
        self > o
    }
}

impl LaneMask for bool {}

/// A vector of three components, each a number of lanes `T`: `V3<f32>` is
/// one vector, `V3<F<8>>` eight.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct V3<T> {
    /// x, in every lane.
    pub x: T,
    /// y.
    pub y: T,
    /// z.
    pub z: T,
}

impl<T: Real> V3<T> {
    /// The same constant vector in every lane.
    #[inline(always)]
    pub fn splat<S: Simd<F = T>>(s: S, v: glam::Vec3) -> V3<T> {
        V3 { x: s.splat(v.x), y: s.splat(v.y), z: s.splat(v.z) }
    }

    /// a·b = a_x b_x + a_y b_y + a_z b_z, in that order.
    #[inline(always)]
    pub fn dot(self, o: V3<T>) -> T {
        self.x * o.x + self.y * o.y + self.z * o.z
    }

    /// The vector times one number per lane.
    #[inline(always)]
    pub fn scale(self, k: T) -> V3<T> {
        V3 { x: self.x * k, y: self.y * k, z: self.z * k }
    }

    /// The vector over one number per lane.
    #[inline(always)]
    pub fn over(self, k: T) -> V3<T> {
        V3 { x: self.x / k, y: self.y / k, z: self.z / k }
    }

    /// Each component where `m` is on, else 0.
    #[inline(always)]
    pub fn and(self, m: T::Mask) -> V3<T> {
        V3 { x: self.x.and(m), y: self.y.and(m), z: self.z.and(m) }
    }

    /// Each component where `m` is on, else `o`'s.
    #[inline(always)]
    pub fn select(m: T::Mask, t: V3<T>, f: V3<T>) -> V3<T> {
        V3 { x: T::select(m, t.x, f.x), y: T::select(m, t.y, f.y), z: T::select(m, t.z, f.z) }
    }
}

impl From<glam::Vec3> for V3<f32> {
    #[inline(always)]
    fn from(v: glam::Vec3) -> V3<f32> {
        V3 { x: v.x, y: v.y, z: v.z }
    }
}

impl From<V3<f32>> for glam::Vec3 {
    #[inline(always)]
    fn from(v: V3<f32>) -> glam::Vec3 {
        glam::Vec3::new(v.x, v.y, v.z)
    }
}

macro_rules! componentwise {
    ($trait:ident, $f:ident, $op:tt) => {
        impl<T: Real> $trait for V3<T> {
            type Output = V3<T>;
            #[inline(always)]
            fn $f(self, o: V3<T>) -> V3<T> {
                V3 { x: self.x $op o.x, y: self.y $op o.y, z: self.z $op o.z }
            }
        }
    };
}
componentwise!(Add, add, +);
componentwise!(Sub, sub, -);
// the component-wise product ⊗
componentwise!(Mul, mul, *);

impl<T: Real> Neg for V3<T> {
    type Output = V3<T>;
    #[inline(always)]
    fn neg(self) -> V3<T> {
        V3 { x: -self.x, y: -self.y, z: -self.z }
    }
}

/// The instruction sets this CPU has, found once per process: the one
/// place phong asks the CPU what it can do.
#[derive(Clone, Copy, Debug)]
pub enum Isa {
    /// AVX2 (x86-64): the fused pass and the gathers.
    #[cfg(target_arch = "x86_64")]
    Avx2(x86_64::Avx2),
    /// SIMD128 (wasm32 compiled with it): the rasterizer and interpolation.
    #[cfg(all(target_arch = "wasm32", target_feature = "simd128"))]
    Simd128(wasm32::Simd128),
    /// Whatever the target has without asking: SSE2 on x86-64, SIMD128 on
    /// wasm32 where compiled with it (the lane loops the compiler
    /// vectorises), scalar code elsewhere.
    Portable,
}

impl Isa {
    /// What this CPU has (asked once, then remembered), unless the
    /// environment variable `PHONG_PORTABLE` is set: then the portable
    /// lanes, as a CPU without AVX2 runs them.
    pub fn detect() -> Isa {
        static ISA: std::sync::OnceLock<Isa> = std::sync::OnceLock::new();
        *ISA.get_or_init(|| {
            if std::env::var_os("PHONG_PORTABLE").is_some() {
                return Isa::Portable;
            }
            #[cfg(target_arch = "x86_64")]
            if let Some(avx2) = x86_64::Avx2::new() {
                return Isa::Avx2(avx2);
            }
            #[cfg(all(target_arch = "wasm32", target_feature = "simd128"))]
            if let Some(simd128) = wasm32::Simd128::new() {
                return Isa::Simd128(simd128);
            }
            Isa::Portable
        })
    }

    /// The AVX2 token, if this CPU has AVX2.
    #[cfg(target_arch = "x86_64")]
    pub fn avx2(self) -> Option<x86_64::Avx2> {
        match self {
            Isa::Avx2(t) => Some(t),
            Isa::Portable => None,
        }
    }

    /// The SIMD128 token, where this module was compiled with SIMD128.
    #[cfg(all(target_arch = "wasm32", target_feature = "simd128"))]
    pub fn simd128(self) -> Option<wasm32::Simd128> {
        match self {
            Isa::Simd128(t) => Some(t),
            Isa::Portable => None,
        }
    }
}
