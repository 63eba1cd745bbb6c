//! Colour encodings: a float channel to 8 bits (the output merge's last
//! step, and the mip levels' texels), and the sRGB transfer curve.

use glam::Vec3;

/// A float colour channel to unorm8: clamped to [0, 1], rounded to nearest
/// with ties to even. NaN becomes 0, so no NaN can reach an image.
///
/// Computed as Mesa does it, in f32: adding 2^15 to c·255/256 leaves
/// round(c·255) in the low 8 bits of the sum, rounded by the FPU itself.
/// That matches the GL reference bit for bit, ties included (0.3 gives 76).
///
/// Written without branches (the clamp sends NaN to 0, and 1.0 lands on
/// 32768 + 255/256 exactly), so that eight lanes run it as SIMD.
#[inline(always)]
pub fn to_unorm8(c: f32) -> u8 {
    // max written so that NaN gives 0, as `F8::max` does
    let c = if c > 0.0 { c } else { 0.0 };
    let c = if c < 1.0 { c } else { 1.0 };
    ((c * (255.0 / 256.0) + 32768.0).to_bits() & 0xff) as u8
}

/// Each channel of `c` by [`to_unorm8`]: the pixel the output merge writes.
#[inline]
pub fn to_rgb8(c: Vec3) -> [u8; 3] {
    [to_unorm8(c.x), to_unorm8(c.y), to_unorm8(c.z)]
}

/// Linear light to the sRGB transfer curve (IEC 61966-2-1), on [0, 1].
#[inline]
pub fn srgb_encode(c: f32) -> f32 {
    // NaN → 0, as to_unorm8 does
    let c = if c > 0.0 { c.min(1.0) } else { 0.0 };
    if c <= 0.003_130_8 {
        12.92 * c
    } else {
        1.055 * c.powf(1.0 / 2.4) - 0.055
    }
}

/// The sRGB transfer curve back to linear light.
#[inline]
pub fn srgb_decode(c: f32) -> f32 {
    if c <= 0.040_45 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}
