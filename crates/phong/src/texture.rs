//! The texture sampler behind `texture(s_tex0, v_texCoord)`.
//!
//! Texture coordinates (s, t) in [0, 1] cover the image once; (0, 0) is the
//! bottom-left corner of the image, as in OpenGL, so texel rows are kept
//! bottom row first. Wrap mode is REPEAT. Bilinear filtering follows GL on
//! level 0: `u = s·W − 0.5`, the four texels around `u`, weighted by its
//! fraction. For a power-of-two size `u` is taken in fixed point with 8
//! bits below the texel, as llvmpipe does: `U = round(s·W·256) − 128`,
//! texel `(U >> 8) mod W`, weight `(U mod 256) / 256`; REPEAT is then the
//! `mod W` of a whole number, a bit mask.
//!
//! Beyond the chapter ([`Texture::sample_lod`]): trilinear filtering over
//! box-filtered mip levels (built once, on first use), the level chosen from
//! the level of detail λ = log2 ρ the fragment stage finds per 2×2 quad as
//! GL does; and texels decoded from sRGB to linear before filtering.

use glam::{Vec2, Vec3};

use crate::options::Filter;

/// An RGB8 image, bottom row first (the shader reads no alpha, so none is
/// kept: a quarter fewer bytes for the sampler to wait for, where a large
/// texture's texels come from memory).
#[derive(Clone, Debug, PartialEq)]
pub struct Texture {
    pub(crate) width: u32,
    pub(crate) height: u32,
    /// Rows from the bottom of the image up, each `width` texels, then
    /// [`PADDING`] texels more: the AVX2 sampler reads 8 bytes at a texel.
    pub(crate) texels: Vec<[u8; 3]>,
    /// Mip levels 1, 2, … (each half the one before, down to 1×1), built
    /// the first time trilinear filtering asks for them.
    mips: std::sync::OnceLock<Vec<Level>>,
    /// The same, averaged in linear light, for textures read as sRGB.
    srgb_mips: std::sync::OnceLock<Vec<Level>>,
}

/// One texel a sample reads, and its weight in the sample.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tap {
    /// Column, from the left.
    pub x: u32,
    /// Row, from the bottom.
    pub y: u32,
    /// Its weight (the weights of a sample sum to 1).
    pub weight: f32,
    /// Its stored 8-bit value.
    pub rgb: [u8; 3],
}

/// Texels after the last row, so that an 8-byte load at any texel stays in
/// the buffer.
const PADDING: usize = 3;

/// One mip level, bottom row first.
#[derive(Clone, Debug, PartialEq)]
struct Level {
    width: usize,
    height: usize,
    texels: Vec<[u8; 3]>,
}

impl Texture {
    /// From RGBA8 rows in file order (top row first, as image files store
    /// them; the alpha is dropped). `None` if the buffer does not match the
    /// size or the size is 0.
    pub fn from_rgba8_top_down(width: u32, height: u32, rgba: &[u8]) -> Option<Texture> {
        let (w, h) = (width as usize, height as usize);
        if w == 0 || h == 0 || rgba.len() != w.checked_mul(h)?.checked_mul(4)? {
            return None;
        }
        let mut texels = Vec::with_capacity(w * h + PADDING);
        for row in rgba.chunks_exact(w * 4).rev() {
            texels.extend(row.chunks_exact(4).map(|p| [p[0], p[1], p[2]]));
        }
        texels.extend([[0; 3]; PADDING]);
        Some(Texture { width, height, texels, mips: Default::default(), srgb_mips: Default::default() })
    }

    /// Level 0's texels, rows from the bottom of the image up (GL's
    /// texture coordinate (0, 0) is the first): what a GPU upload takes.
    pub fn texels(&self) -> &[[u8; 3]] {
        &self.texels[..self.width as usize * self.height as usize]
    }

    /// Level 0 as RGB8 rows in file order (top row first): the image a
    /// PNG of the texture holds, which [`Texture::from_rgba8_top_down`]
    /// reads back to the same texture.
    pub fn top_down_rgb8(&self) -> Vec<u8> {
        let w = self.width as usize;
        self.texels().chunks_exact(w).rev().flatten().flatten().copied().collect()
    }

    /// Mip levels 1, 2, … down to 1×1, as trilinear filtering reads them
    /// (averaged in linear light with `srgb`): width, height and texels,
    /// rows from the bottom up. What a GPU upload of the mip chain takes.
    pub fn mip_levels(&self, srgb: bool) -> Vec<(u32, u32, &[[u8; 3]])> {
        self.mips(srgb).iter().map(|l| (l.width as u32, l.height as u32, &l.texels[..])).collect()
    }

    /// A texture of one colour: handy for tests.
    pub fn solid(rgb: [u8; 3]) -> Texture {
        let mut texels = vec![rgb];
        texels.extend([[0; 3]; PADDING]);
        Texture { width: 1, height: 1, texels, mips: Default::default(), srgb_mips: Default::default() }
    }

    /// Texels across.
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Texels down.
    pub fn height(&self) -> u32 {
        self.height
    }

    /// The texel in column `x`, row `y` counted from the bottom, as RGB in
    /// 0 ..= 255.
    #[inline(always)]
    fn texel(&self, x: usize, y: usize) -> Rgba {
        Rgba::from_bytes(self.texels[y * self.width as usize + x])
    }

    /// Samples the texture at texture coordinate `uv` (s, t).
    #[inline(always)]
    pub fn sample(&self, uv: Vec2, filter: Filter) -> Vec3 {
        let (w, h) = (self.width as usize, self.height as usize);
        match filter {
            Filter::Nearest => {
                // REPEAT: only the fractional part matters. Taking it first
                // keeps huge coordinates from overflowing the texel index; a
                // NaN reads texel 0.
                let (x, y) = nearest_texel(wrap_unit(uv.x), wrap_unit(uv.y), w, h);
                self.texel(x, y).to_unorm_rgb()
            }
            Filter::Bilinear => {
                let ([x0, y0, x1, y1], a, b) = bilinear_taps(uv, w, h);
                let bottom = self.texel(x0, y0).lerp(self.texel(x1, y0), a);
                let top = self.texel(x0, y1).lerp(self.texel(x1, y1), a);
                bottom.lerp(top, b).to_unorm_rgb()
            }
            // without a level of detail, trilinear is bilinear on level 0
            Filter::Trilinear => self.sample(uv, Filter::Bilinear),
        }
    }

    /// The texels [`Texture::sample`] reads at `uv` on level 0, each with
    /// its weight: one for nearest, four for bilinear (column and row
    /// counted from the bottom left, as GL does). For `phong explain`.
    pub fn taps(&self, uv: Vec2, filter: Filter) -> Vec<Tap> {
        let (w, h) = (self.width as usize, self.height as usize);
        let tap =
            |x: usize, y: usize, weight: f32| Tap { x: x as u32, y: y as u32, weight, rgb: self.texels[y * w + x] };
        match filter {
            Filter::Nearest => {
                let (x, y) = nearest_texel(wrap_unit(uv.x), wrap_unit(uv.y), w, h);
                vec![tap(x, y, 1.0)]
            }
            Filter::Bilinear | Filter::Trilinear => {
                let ([x0, y0, x1, y1], a, b) = bilinear_taps(uv, w, h);
                vec![
                    tap(x0, y0, (1.0 - a) * (1.0 - b)),
                    tap(x1, y0, a * (1.0 - b)),
                    tap(x0, y1, (1.0 - a) * b),
                    tap(x1, y1, a * b),
                ]
            }
        }
    }

    /// Builds the mip levels now (they are otherwise built on first use):
    /// those for stored values, or with `srgb` those averaged in linear
    /// light.
    pub fn prepare_mipmaps(&self, srgb: bool) {
        let _ = self.mips(srgb);
    }

    /// Levels 1, 2, …: each texel the rounded mean of the 2×2 texels above
    /// it (at an odd edge, the last row or column is used twice); with
    /// `srgb` the mean is taken in linear light and encoded back.
    fn mips(&self, srgb: bool) -> &[Level] {
        let lock = if srgb { &self.srgb_mips } else { &self.mips };
        lock.get_or_init(|| {
            use crate::colour::{srgb_decode, srgb_encode, to_unorm8};
            let mean = |four: [[u8; 3]; 4], c: usize| -> u8 {
                if srgb {
                    let sum: f32 = four.iter().map(|t| srgb_decode(t[c] as f32 / 255.0)).sum();
                    to_unorm8(srgb_encode(sum / 4.0))
                } else {
                    ((four.iter().map(|t| t[c] as u32).sum::<u32>() + 2) / 4) as u8
                }
            };
            let mut levels: Vec<Level> = Vec::new();
            let (mut w, mut h) = (self.width as usize, self.height as usize);
            while w > 1 || h > 1 {
                let above = levels.last().map_or(&self.texels, |l| &l.texels);
                let (nw, nh) = ((w / 2).max(1), (h / 2).max(1));
                let mut texels = Vec::with_capacity(nw * nh);
                for y in 0..nh {
                    for x in 0..nw {
                        let (x0, y0) = ((2 * x).min(w - 1), (2 * y).min(h - 1));
                        let (x1, y1) = ((2 * x + 1).min(w - 1), (2 * y + 1).min(h - 1));
                        let four = [above[y0 * w + x0], above[y0 * w + x1], above[y1 * w + x0], above[y1 * w + x1]];
                        texels.push(std::array::from_fn(|c| mean(four, c)));
                    }
                }
                levels.push(Level { width: nw, height: nh, texels });
                (w, h) = (nw, nh);
            }
            levels
        })
    }

    /// The general sampler, beyond the chapter. `lod` is the level of
    /// detail λ (log2 of texels per pixel; ignored unless `filter` is
    /// trilinear, and λ ≤ 0 magnifies: bilinear on level 0); with `srgb`,
    /// texels are decoded from sRGB to linear light before they are
    /// filtered. With λ ≤ 0 and no decoding this is [`Texture::sample`].
    pub fn sample_lod(&self, uv: Vec2, filter: Filter, lod: f32, srgb: bool) -> Vec3 {
        let base = (self.width as usize, self.height as usize, &self.texels[..]);
        match filter {
            Filter::Trilinear if lod > 0.0 => {
                let mips = self.mips(srgb);
                let level = |i: usize| -> (usize, usize, &[[u8; 3]]) {
                    match i {
                        0 => base,
                        _ => {
                            let l = &mips[i - 1];
                            (l.width, l.height, &l.texels[..])
                        }
                    }
                };
                let d = lod.min(mips.len() as f32);
                let i = d as usize; // floor: d ≥ 0
                let f = d - i as f32;
                let a = sample_level(level(i), uv, true, srgb);
                if f == 0.0 || i == mips.len() {
                    return a;
                }
                a + (sample_level(level(i + 1), uv, true, srgb) - a) * f
            }
            Filter::Nearest => sample_level(base, uv, false, srgb),
            _ => sample_level(base, uv, true, srgb),
        }
    }
}

/// GL_NEAREST: the texel that wrapped coordinates (s, t) in [0, 1) fall in,
/// in a w × h level.
#[inline(always)]
fn nearest_texel(s: f32, t: f32, w: usize, h: usize) -> (usize, usize) {
    (((s * w as f32) as usize).min(w - 1), ((t * h as f32) as usize).min(h - 1))
}

/// GL_LINEAR with REPEAT: the texel columns x0, x1 and rows y0, y1 around
/// (s, t) in a w × h level, and the weights of x1 and y1.
#[inline(always)]
fn bilinear_taps(uv: Vec2, w: usize, h: usize) -> ([usize; 4], f32, f32) {
    if w.is_power_of_two() && h.is_power_of_two() {
        let (x0, a) = fixed_taps(uv.x, w);
        let (y0, b) = fixed_taps(uv.y, h);
        return ([x0, y0, (x0 + 1) & (w - 1), (y0 + 1) & (h - 1)], a, b);
    }
    let (s, t) = (wrap_unit(uv.x), wrap_unit(uv.y));
    let u = s * w as f32 - 0.5;
    let v = t * h as f32 - 0.5;
    let (u0, v0) = (crate::math::floor(u), crate::math::floor(v));
    // u0 is in [−1, w − 1] (s is in [0, 1)): wrapping needs no division,
    // only the two ends
    let x0 = if u0 < 0.0 { w - 1 } else { u0 as usize };
    let y0 = if v0 < 0.0 { h - 1 } else { v0 as usize };
    let x1 = if x0 + 1 == w { 0 } else { x0 + 1 };
    let y1 = if y0 + 1 == h { 0 } else { y0 + 1 };
    ([x0, y0, x1, y1], u - u0, v - v0)
}

/// One axis of [`bilinear_taps`] for a power-of-two size n: the first
/// texel and the weight of the next, from s in fixed point with 8 bits
/// below the texel. A coordinate too large for that (|s·n·256| ≥ 2³¹) or
/// NaN reads texel 0 (as x86's float-to-integer conversion gives i32::MIN
/// for both).
#[inline(always)]
fn fixed_taps(s: f32, n: usize) -> (usize, f32) {
    let scaled = s * (n * 256) as f32; // exact: n is a power of two
    let fixed = if scaled.abs() < 2_147_483_648.0 { scaled.round_ties_even() as i32 } else { i32::MIN };
    let u = fixed.wrapping_sub(128); // the half-texel offset of texel centres
    (((u >> 8) as usize) & (n - 1), (u & 255) as f32 * (1.0 / 256.0))
}

/// Nearest or bilinear sampling of one level (w, h, texels) in plain f32,
/// texels decoded from sRGB first when asked.
fn sample_level((w, h, texels): (usize, usize, &[[u8; 3]]), uv: Vec2, bilinear: bool, srgb: bool) -> Vec3 {
    let read = |x: usize, y: usize| {
        let [r, g, b] = texels[y * w + x];
        let c = Vec3::new(r as f32, g as f32, b as f32) / 255.0;
        if srgb {
            use crate::colour::srgb_decode;
            Vec3::new(srgb_decode(c.x), srgb_decode(c.y), srgb_decode(c.z))
        } else {
            c
        }
    };
    if !bilinear {
        let (x, y) = nearest_texel(wrap_unit(uv.x), wrap_unit(uv.y), w, h);
        return read(x, y);
    }
    let ([x0, y0, x1, y1], a, b) = bilinear_taps(uv, w, h);
    let bottom = read(x0, y0).lerp(read(x1, y0), a);
    let top = read(x0, y1).lerp(read(x1, y1), a);
    bottom.lerp(top, b)
}

/// Four channels in 0 ..= 255 as floats: one SSE2 register on x86-64 (part
/// of every x86-64 CPU), so a texel converts and blends in a few
/// instructions; plain floats elsewhere, with the same operations.
#[derive(Clone, Copy)]
struct Rgba(#[cfg(target_arch = "x86_64")] std::arch::x86_64::__m128, #[cfg(not(target_arch = "x86_64"))] [f32; 4]);

impl Rgba {
    #[inline(always)]
    fn from_bytes([r, g, b]: [u8; 3]) -> Rgba {
        #[cfg(target_arch = "x86_64")]
        // SAFETY: SSE2 is part of x86-64.
        unsafe {
            use std::arch::x86_64::*;
            let z = _mm_setzero_si128();
            let v = _mm_cvtsi32_si128(i32::from_le_bytes([r, g, b, 0]));
            Rgba(_mm_cvtepi32_ps(_mm_unpacklo_epi16(_mm_unpacklo_epi8(v, z), z)))
        }
        #[cfg(not(target_arch = "x86_64"))]
        Rgba([r, g, b, 0].map(f32::from))
    }

    /// self + (o − self)·t
    #[inline(always)]
    fn lerp(self, o: Rgba, t: f32) -> Rgba {
        #[cfg(target_arch = "x86_64")]
        // SAFETY: SSE2 is part of x86-64.
        unsafe {
            use std::arch::x86_64::*;
            Rgba(_mm_add_ps(self.0, _mm_mul_ps(_mm_sub_ps(o.0, self.0), _mm_set1_ps(t))))
        }
        #[cfg(not(target_arch = "x86_64"))]
        Rgba(std::array::from_fn(|i| self.0[i] + (o.0[i] - self.0[i]) * t))
    }

    /// RGB scaled to [0, 1], as unorm8 values read in GL.
    #[inline(always)]
    fn to_unorm_rgb(self) -> Vec3 {
        #[cfg(target_arch = "x86_64")]
        // SAFETY: SSE2 is part of x86-64.
        let c: [f32; 4] = unsafe {
            use std::arch::x86_64::*;
            std::mem::transmute(_mm_mul_ps(self.0, _mm_set1_ps(1.0 / 255.0)))
        };
        #[cfg(not(target_arch = "x86_64"))]
        let c = self.0.map(|x| x * (1.0 / 255.0));
        Vec3::new(c[0], c[1], c[2])
    }
}

/// The fractional part in [0, 1) that REPEAT keeps; 0 for NaN or infinity.
#[inline]
fn wrap_unit(x: f32) -> f32 {
    // Beyond 2²² every f32 is an integer: its fraction is 0.
    if x.is_nan() || x.abs() >= 4_194_304.0 {
        return 0.0;
    }
    let f = x - crate::math::floor(x);
    if f < 1.0 {
        f
    } else {
        0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mip_levels_average_stored_values_or_linear_light() {
        let t = two_by_one();
        // black and white: 128 as stored values, 188 (sRGB of 0.5) in light
        assert_eq!(t.mips(false)[0].texels[0], [128, 128, 128]);
        assert_eq!(t.mips(true)[0].texels[0], [188, 188, 188]);
        // a 5 × 3 texture goes down to 1 × 1 in 2 levels: 2 × 1, then 1 × 1
        let odd = Texture::from_rgba8_top_down(5, 3, &[7; 5 * 3 * 4]).unwrap();
        let sizes: Vec<_> = odd.mips(false).iter().map(|l| (l.width, l.height)).collect();
        assert_eq!(sizes, [(2, 1), (1, 1)]);
        assert!(odd.mips(false).iter().all(|l| l.texels.iter().all(|&t| t == [7; 3])));
    }

    fn two_by_one() -> Texture {
        // file order: one row, black then white
        Texture::from_rgba8_top_down(2, 1, &[0, 0, 0, 255, 255, 255, 255, 255]).unwrap()
    }

    #[test]
    fn bilinear_blends_between_texel_centres() {
        let t = two_by_one();
        // texel centres at s = 0.25 and 0.75
        assert_eq!(t.sample(Vec2::new(0.25, 0.5), Filter::Bilinear), Vec3::ZERO);
        assert_eq!(t.sample(Vec2::new(0.75, 0.5), Filter::Bilinear), Vec3::ONE);
        let mid = t.sample(Vec2::new(0.5, 0.5), Filter::Bilinear);
        assert!((mid.x - 0.5).abs() < 1e-6);
        // s = 0 sits between the last texel (white, wrapped) and the first
        let edge = t.sample(Vec2::new(0.0, 0.5), Filter::Bilinear);
        assert!((edge.x - 0.5).abs() < 1e-6);
    }

    #[test]
    fn repeat_wraps_any_coordinate() {
        let t = two_by_one();
        for s in [0.25f32, 1.25, -0.75, 1000.25] {
            assert_eq!(t.sample(Vec2::new(s, 0.0), Filter::Nearest), Vec3::ZERO, "s = {s}");
        }
        assert!(t.sample(Vec2::new(f32::NAN, f32::INFINITY), Filter::Bilinear).is_finite());
    }

    #[cfg(target_arch = "x86_64")]
    #[test]
    fn eight_lane_bilinear_gives_the_scalar_bits() {
        let Some(avx2) = crate::simd::Isa::detect().avx2() else {
            eprintln!("skip: no AVX2 on this CPU: nothing to compare the scalar sampler with");
            return;
        };
        // a size in general, and a power of two (its fixed-point path)
        for (w, h) in [(37u32, 23u32), (64, 16)] {
            lanes_match_scalar(avx2, w, h);
        }
    }

    #[cfg(target_arch = "x86_64")]
    fn lanes_match_scalar(avx2: crate::simd::x86_64::Avx2, w: u32, h: u32) {
        let rgba: Vec<u8> = (0..w * h * 4).map(|i| (i * 7919 % 251) as u8).collect();
        let t = Texture::from_rgba8_top_down(w, h, &rgba).unwrap();
        let mut seed = 1u32;
        let mut next = || {
            seed = seed.wrapping_mul(1664525).wrapping_add(1013904223);
            (seed >> 8) as f32 / (1 << 24) as f32 * 6.0 - 3.0
        };
        let specials = [f32::NAN, f32::INFINITY, -1e30, 1e30, -0.0, 1.0, -1.0, 0.99999994];
        // ties of the fixed point's rounding, and coordinates at its range
        let edges = [0.5 / (w * 512) as f32, 1.5 / (w * 512) as f32, -0.5 / (w * 512) as f32, 2.5 / (w * 512) as f32];
        let big = [2_147_483_648.0 / (w * 256) as f32, -2_147_483_648.0 / (w * 256) as f32, 1e7, -1e7];
        for round in 0..500 {
            let mut s = crate::simd::portable::F8::default();
            let mut tt = crate::simd::portable::F8::default();
            for i in 0..8 {
                s.0[i] = match round {
                    0 => specials[i],
                    2 => edges[i % 4],
                    3 => big[i % 4],
                    _ => next(),
                };
                tt.0[i] = match round {
                    1 => specials[7 - i],
                    2 => big[i % 4],
                    3 => edges[i % 4],
                    _ => next(),
                };
            }
            let got = crate::simd::x86_64::texture::sample_bilinear(avx2, &t, s, tt);
            for i in 0..8 {
                let want = t.sample(Vec2::new(s.0[i], tt.0[i]), Filter::Bilinear);
                let lane = Vec3::new(got.x.0[i], got.y.0[i], got.z.0[i]);
                assert_eq!(
                    lane.to_array().map(f32::to_bits),
                    want.to_array().map(f32::to_bits),
                    "({}, {})",
                    s.0[i],
                    tt.0[i]
                );
            }
        }
    }

    #[test]
    fn row_zero_is_the_bottom_of_the_image() {
        // file order: top row red, bottom row blue
        let t = Texture::from_rgba8_top_down(1, 2, &[255, 0, 0, 255, 0, 0, 255, 255]).unwrap();
        assert_eq!(t.sample(Vec2::new(0.5, 0.1), Filter::Nearest), Vec3::new(0.0, 0.0, 1.0));
        assert_eq!(t.sample(Vec2::new(0.5, 0.9), Filter::Nearest), Vec3::new(1.0, 0.0, 0.0));
    }
}

/// glTF's `alphaMode` MASK (beyond the chapter): a fragment whose alpha,
/// `factor` × the texture's alpha, is below `cutoff` is discarded before
/// the depth test, as GL's `discard` in the fragment shader drops it
/// (foliage, fences, decals).
#[derive(Clone, Debug)]
pub struct AlphaMask {
    /// glTF `alphaCutoff` (0.5 by default).
    pub cutoff: f32,
    /// The base colour factor's alpha.
    pub factor: f32,
    /// The base colour texture's alpha, as a grey texture (r = g = b = a),
    /// read at the fragment's texture coordinate with the object's filter.
    pub alpha: Option<std::sync::Arc<Texture>>,
}

/// A blended surface's opacity (glTF `alphaMode` BLEND, an MTL's `d` below
/// 1): α = factor × the texture's alpha, and the fragment's colour c = α ·
/// src + (1 − α) · dst over what is drawn behind it.
#[derive(Clone, Debug, PartialEq)]
pub struct Opacity {
    /// glTF's base colour factor's alpha, an MTL's `d`.
    pub factor: f32,
    /// The base colour texture's alpha (an MTL's `map_d`), as a grey
    /// texture (r = g = b = a), read at the fragment's texture coordinate
    /// with the object's filter.
    pub alpha: Option<std::sync::Arc<Texture>>,
}

impl Opacity {
    /// α at texture coordinate `uv`.
    #[inline]
    pub fn at(&self, uv: Vec2, filter: Filter) -> f32 {
        match &self.alpha {
            Some(t) => (self.factor * t.sample(uv, filter).x).clamp(0.0, 1.0),
            None => self.factor.clamp(0.0, 1.0),
        }
    }
}

impl AlphaMask {
    /// Whether a fragment at texture coordinate `uv` is kept.
    #[inline]
    pub fn keeps(&self, uv: Vec2, filter: Filter) -> bool {
        let a = match &self.alpha {
            Some(t) => self.factor * t.sample(uv, filter).x,
            None => self.factor,
        };
        a >= self.cutoff
    }
}
