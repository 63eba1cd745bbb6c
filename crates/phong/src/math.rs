//! Fast `pow` for the specular term, and the other small functions the
//! shaders need without a library call, each written once for any
//! [`Simd`] token: one fragment or many, the same operations.
//!
//! GLSL defines `pow(x, y)` as `exp2(y · log2(x))`, and GPUs (and llvmpipe)
//! evaluate it that way, with polynomial approximations of `log2` and
//! `exp2`. These are the same idea, accurate to a few parts in 10⁷ of the
//! result, far below the 1/255 an 8-bit image resolves, and several times
//! faster than the C library's correctly rounded `powf`. Shininess is
//! usually a whole number, and then repeated squaring is faster still (and
//! more accurate).

use crate::simd::{LaneBits, Mask, Real, Scalar, Simd, V3};

/// Rounds to the nearest integer, ties to even, for |x| < 2²²: adding and
/// subtracting 1.5·2²³ leaves no fraction bits. Baseline x86-64 has no
/// rounding instruction (SSE4.1 brought it), and `f32::round` there is a
/// library call; this is two additions.
#[inline(always)]
pub fn round(x: f32) -> f32 {
    (x + ROUND_MAGIC) - ROUND_MAGIC
}

/// 1.5·2²³: a float this size has no fraction bits, so adding and
/// subtracting it rounds to an integer ([`round`], [`exp2`]).
pub const ROUND_MAGIC: f32 = 12_582_912.0;

/// [`exp2`]'s Taylor coefficients of e^(f ln 2): (ln 2)^k / k! for k = 1..=6.
pub const EXP2_SERIES: [f32; 6] = {
    const C1: f32 = std::f32::consts::LN_2;
    const C2: f32 = C1 * C1 / 2.0;
    const C3: f32 = C2 * C1 / 3.0;
    const C4: f32 = C3 * C1 / 4.0;
    const C5: f32 = C4 * C1 / 5.0;
    const C6: f32 = C5 * C1 / 6.0;
    [C1, C2, C3, C4, C5, C6]
};

/// The largest integer ≤ x, for |x| < 2²², without a library call.
#[inline(always)]
pub fn floor(x: f32) -> f32 {
    let r = round(x);
    if r > x {
        r - 1.0
    } else {
        r
    }
}

/// x clamped to [0, 1] in every lane, with NaN → 0: max first (NaN
/// gives its second operand, 0), then min.
#[inline(always)]
pub fn clamp01<S: Simd>(s: S, x: S::F) -> S::F {
    x.max(s.splat(0.0)).min(s.splat(1.0))
}

/// 1/√x for finite x > 0, without a square root or a division: the
/// classic bit-level first guess, then two Newton steps, within 5·10⁻⁶ of
/// the true value (the 8-bit colour needs 2·10⁻³). Square roots and
/// divisions are the slowest vector instructions; this is six multiplies.
#[inline(always)]
pub fn rsqrt<S: Simd>(s: S, x: S::F) -> S::F {
    let half = s.splat(0.5) * x;
    let guess = s.splat_bits(0x5f37_5a86) - x.to_bits().shr::<1>();
    let mut y = guess.to_float_bits();
    for _ in 0..2 {
        y = y * (s.splat(1.5) - half * y * y);
    }
    y
}

/// `v` scaled to unit length with [`rsqrt`], or zero where |v|² is zero,
/// infinite or NaN (where GLSL's `normalize` is undefined).
#[inline(always)]
pub fn normalize<S: Simd>(s: S, v: V3<S::F>) -> V3<S::F> {
    let d = v.dot(v);
    let ok = is_positive_finite(s, d);
    let u = v.scale(rsqrt(s, d));
    u.and(ok)
}

/// [`normalize`] of one glam vector.
#[inline(always)]
pub fn normalize_vec3(v: glam::Vec3) -> glam::Vec3 {
    normalize(Scalar, v.into()).into()
}

/// 0 < x < ∞ (false for NaN), tested on the bits: as an integer, a positive
/// finite float lies in (0, 0x7f80_0000). Integer compares stay SIMD in
/// lane loops, where the compiler would turn float class tests into scalar
/// code.
#[inline(always)]
pub fn is_positive_finite<S: Simd>(s: S, x: S::F) -> Mask<S> {
    let bits = x.to_bits();
    bits.gt(s.splat_bits(0)) & s.splat_bits(0x7f80_0000).gt(bits)
}

/// Whether x is finite (not ±∞, not NaN), on the bits as above.
#[inline(always)]
pub fn is_finite<S: Simd>(s: S, x: S::F) -> Mask<S> {
    let magnitude = x.to_bits() & s.splat_bits(0x7fff_ffff);
    s.splat_bits(0x7f80_0000).gt(magnitude)
}

/// log2(x) for finite x > 0 (other inputs give a finite but meaningless
/// value; callers handle x ≤ 0 themselves).
#[inline(always)]
pub fn log2<S: Simd>(s: S, x: S::F) -> S::F {
    let bits = x.to_bits();
    // x = m · 2^e with m in [√½, √2): the series below converges fastest
    // around 1 (written without branches, so that lanes run it as SIMD)
    let m1 = ((bits & s.splat_bits(0x007f_ffff)) | s.splat_bits(0x3f80_0000)).to_float_bits();
    let big = m1.gt(s.splat(std::f32::consts::SQRT_2));
    let m = S::F::select(big, m1 * s.splat(0.5), m1);
    let e = (bits.shr::<23>() & s.splat_bits(0xff)) - s.splat_bits(127);
    let e = S::F::select(big, (e + s.splat_bits(1)).to_float(), e.to_float());
    // log2(m) = 2/ln 2 · atanh(t), t = (m − 1)/(m + 1), |t| ≤ 0.1716
    let one = s.splat(1.0);
    let t = (m - one) / (m + one);
    let t2 = t * t;
    let (c1, c3, c5, c7) = (s.splat(2.0), s.splat(2.0 / 3.0), s.splat(2.0 / 5.0), s.splat(2.0 / 7.0));
    let series = t * (c1 + t2 * (c3 + t2 * (c5 + t2 * c7)));
    e + series * s.splat(std::f32::consts::LOG2_E)
}

/// 2^y, for y clamped to [−126, 127] (so the result is always finite and
/// normal or zero-ish, never NaN for finite y; a NaN y stays NaN).
#[inline(always)]
pub fn exp2<S: Simd>(s: S, y: S::F) -> S::F {
    // 2^y = 2^i · 2^f with i = round(y), f in [−0.5, 0.5]; 2^f = e^(f ln 2)
    // by its Taylor series to degree 6, which is within 2·10⁻⁷ there.
    let [c1, c2, c3, c4, c5, c6] = EXP2_SERIES;
    let [c1, c2, c3, c4, c5, c6] = [s.splat(c1), s.splat(c2), s.splat(c3), s.splat(c4), s.splat(c5), s.splat(c6)];
    let y = s.splat(127.0).min(s.splat(-126.0).max(y));
    // y + MAGIC holds round(y) in its low mantissa bits: both the integer
    // for the exponent field and, less MAGIC, the float, without a
    // float-to-int conversion
    let magic = s.splat(ROUND_MAGIC);
    let t = y + magic;
    let i = t - magic;
    let f = y - i;
    let p = s.splat(1.0) + f * (c1 + f * (c2 + f * (c3 + f * (c4 + f * (c5 + f * c6)))));
    let exponent = t.to_bits() - s.splat_bits(ROUND_MAGIC.to_bits() as i32) + s.splat_bits(127);
    p * exponent.shl::<23>().to_float_bits()
}

/// An exponent prepared once for [`pow`]: sh, and where it is a whole
/// number up to [`MAX_SQUARED_EXPONENT`] (shininess usually is), its
/// digits for repeated squaring.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Exponent {
    /// x^n by squaring; bases below `floor` ([`squaring_floor`]) give 0.
    Whole {
        /// n.
        n: u32,
        /// [`squaring_floor`]`(n)`.
        floor: f32,
    },
    /// x^y as exp2(y · log2 x).
    Real(f32),
}

impl Exponent {
    /// sh, prepared.
    pub fn new(y: f32) -> Exponent {
        match whole_exponent(y) {
            Some(n) => Exponent::Whole { n, floor: squaring_floor(n) },
            None => Exponent::Real(y),
        }
    }
}

/// x^y for x in [0, 1] (the specular term's base): by repeated squaring
/// where y is a whole number up to [`MAX_SQUARED_EXPONENT`] (32 takes five
/// multiplies), else as `exp2(y · log2 x)` ([`pow_exp2`]).
#[inline(always)]
pub fn pow<S: Simd>(s: S, x: S::F, y: Exponent) -> S::F {
    match y {
        Exponent::Whole { n, floor } => pow_whole(s, x, n, floor),
        Exponent::Real(y) => pow_exp2(s, x, y),
    }
}

/// [`pow`] of one number.
#[inline(always)]
pub fn pow_f32(x: f32, y: f32) -> f32 {
    pow(Scalar, x, Exponent::new(y))
}

/// The largest exponent [`pow`] computes by squaring: up to 7 squarings
/// and 7 multiplies.
pub const MAX_SQUARED_EXPONENT: u32 = 128;

/// `y` as a whole number in 1 ..= [`MAX_SQUARED_EXPONENT`], if it is one.
#[inline(always)]
pub fn whole_exponent(y: f32) -> Option<u32> {
    (y >= 1.0 && y <= MAX_SQUARED_EXPONENT as f32 && round(y) == y).then_some(y as u32)
}

/// Bases below this give x^n < 2⁻¹²⁶, which [`pow_whole`] takes as 0: an
/// invisible difference that keeps every product a normal float (products
/// in the subnormal range are slow on many CPUs).
#[inline(always)]
pub fn squaring_floor(n: u32) -> f32 {
    exp2(Scalar, -126.0 / n as f32)
}

/// x^n by squaring, for x in [0, 1]: the multiplies of n's binary digits,
/// lowest first (x^32 = ((((x²)²)²)²)², x^24 = x⁸ · x¹⁶), each within half
/// a unit in the last place, so x^n within about n units. `floor` is
/// [`squaring_floor`]`(n)`.
#[inline(always)]
pub fn pow_whole<S: Simd>(s: S, x: S::F, n: u32, floor: f32) -> S::F {
    let mut p = x.and(!x.lt(s.splat(floor)));
    // a power of two (32, as most scenes use) is squarings alone, unrolled;
    // the loop below gives the same bits (1·p = p)
    match n {
        1 => return p,
        2 => return squarings::<_, 1>(p),
        4 => return squarings::<_, 2>(p),
        8 => return squarings::<_, 3>(p),
        16 => return squarings::<_, 4>(p),
        32 => return squarings::<_, 5>(p),
        64 => return squarings::<_, 6>(p),
        128 => return squarings::<_, 7>(p),
        _ => {}
    }
    let mut acc = s.splat(1.0);
    let mut k = n;
    loop {
        if k & 1 != 0 {
            acc = acc * p;
        }
        k >>= 1;
        if k == 0 {
            return acc;
        }
        p = p * p;
    }
}

/// p^(2^K), by K squarings.
#[inline(always)]
fn squarings<T: Real, const K: u32>(mut p: T) -> T {
    for _ in 0..K {
        p = p * p;
    }
    p
}

/// x^y for x ≥ 0, as `exp2(y · log2 x)`. At x = 0: [`pow_at_zero`].
#[inline(always)]
pub fn pow_exp2<S: Simd>(s: S, x: S::F, y: f32) -> S::F {
    let p = exp2(s, s.splat(y) * log2(s, x));
    S::F::select(x.gt(s.splat(0.0)), p, s.splat(pow_at_zero(y)))
}

/// 0^y: 0 for y ≥ 0, +∞ for y < 0. GLSL leaves pow(0, 0) undefined; GL
/// on llvmpipe, the chapter's reference, gives 0 (highp and mediump alike,
/// measured on a box seen from inside at sh = 0), which is also the limit
/// of 0^y as y → 0⁺. So at sh = 0 the specular is a step: s_s ⊗ m_s where
/// r·v > 0 (x⁰ = 1), nothing where r·v ≤ 0. (C's `powf` gives 1.)
#[inline(always)]
pub fn pow_at_zero(y: f32) -> f32 {
    if y >= 0.0 {
        0.0
    } else {
        f32::INFINITY
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pow_matches_f64_to_a_few_parts_in_a_hundred_thousand() {
        let mut worst = 0.0f64;
        for i in 1..=2000 {
            let x = i as f32 / 2000.0;
            for y in [0.5f32, 1.0, 2.0, 8.0, 32.0, 40.0, 128.0, 1000.0] {
                let want = (x as f64).powf(y as f64);
                let got = pow_f32(x, y) as f64;
                if want > 1e-30 {
                    worst = worst.max((got - want).abs() / want);
                } else {
                    assert!(got < 1e-29, "pow({x}, {y}) = {got}, want {want}");
                }
            }
        }
        assert!(worst < 2e-5, "worst relative error {worst}");
    }

    #[test]
    fn whole_exponents_square_within_a_few_parts_per_million() {
        let mut worst = 0.0f64;
        for i in 0..=4000 {
            let x = i as f32 / 4000.0;
            for n in [1u32, 2, 3, 7, 24, 32, 48, 80, 127, 128] {
                let want = (x as f64).powi(n as i32);
                let got = pow_f32(x, n as f32) as f64;
                if want >= 2f64.powi(-120) {
                    worst = worst.max((got - want).abs() / want);
                } else {
                    // at most the floor's tiny values, never subnormal work
                    assert!(got < 1e-35, "{x}^{n} = {got}, want {want}");
                }
            }
        }
        assert!(worst < 2e-5, "worst relative error {worst}");
        assert_eq!(whole_exponent(32.0), Some(32));
        assert_eq!(whole_exponent(32.5), None);
        assert_eq!(whole_exponent(0.0), None);
        assert_eq!(whole_exponent(129.0), None);
        assert_eq!(whole_exponent(f32::NAN), None);
        assert_eq!(pow_f32(1.0, 128.0), 1.0);
        assert_eq!(pow_f32(0.0, 1.0), 0.0);
    }

    #[test]
    fn rsqrt_is_within_five_parts_per_million() {
        let mut worst = 0.0f64;
        for k in 0..20000 {
            let x = 1e-6f32 * 1.0013f32.powi(k);
            let want = 1.0 / (x as f64).sqrt();
            worst = worst.max(((rsqrt(Scalar, x) as f64) - want).abs() / want);
        }
        assert!(worst < 5e-6, "{worst}");
        assert_eq!(normalize_vec3(glam::Vec3::ZERO), glam::Vec3::ZERO);
        assert_eq!(normalize_vec3(glam::Vec3::new(f32::NAN, 0.0, 1.0)), glam::Vec3::ZERO);
        assert!((normalize_vec3(glam::Vec3::new(3.0, 0.0, 4.0)) - glam::Vec3::new(0.6, 0.0, 0.8)).length() < 1e-5);
    }

    #[test]
    fn round_and_floor_agree_with_std() {
        for k in -4000..4000 {
            let x = k as f32 * 0.25 + 0.001 * (k % 7) as f32;
            assert_eq!(round(x), x.round_ties_even(), "{x}");
            assert_eq!(floor(x), x.floor(), "{x}");
        }
        assert_eq!(round(2.5), 2.0);
        assert_eq!(round(-3.5), -4.0);
        assert_eq!(floor(-0.5), -1.0);
    }

    #[test]
    fn pow_edge_cases_are_defined() {
        assert_eq!(pow_f32(0.0, 32.0), 0.0);
        assert_eq!(pow_f32(0.0, 0.0), 0.0, "as GL's pow on llvmpipe");
        assert_eq!(pow_f32(1e-30, 0.0), 1.0);
        assert_eq!(pow_f32(0.0, -1.0), f32::INFINITY);
        assert_eq!(pow_f32(1.0, 1e9), 1.0);
        assert!(pow_f32(0.5, 1e9) >= 0.0 && pow_f32(0.5, 1e9) < 1e-37);
        assert!(pow_f32(1e-30, 0.5).is_finite());
    }
}
