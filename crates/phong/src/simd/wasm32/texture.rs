//! Bilinear sampling of four texture coordinates at once in SIMD128, as
//! `simd::x86_64::texture` does eight with AVX2: the address arithmetic
//! and the blends in 4-lane vectors, each lane's two texels of a row read
//! by one 8-byte load. The same operations as [`Texture::sample`], so the
//! same bits; for a power-of-two texture the blend in integers, which
//! gives those bits exactly (below).

use core::arch::wasm32::*;

use crate::texture::Texture;

/// What the sampler needs of a texture, found once per draw call rather
/// than at every four samples: whether both sizes are powers of two (the
/// integer blend), and its constants splat (V8 builds each from a scalar,
/// or an immediate, in three or four instructions where a vector from
/// memory is one).
#[derive(Clone, Copy, Debug)]
pub struct Sampler<'a> {
    tex: &'a Texture,
    pow2: bool,
    /// n·256 along each axis, for [`fixed_taps`].
    scale: [v128; 2],
    /// n − 1 along each axis.
    mask: [v128; 2],
    /// log₂ of the width: a row's first texel index.
    shift: u32,
    /// The last texel's byte offset, the most any fetch reads from.
    end: v128,
}

impl<'a> Sampler<'a> {
    /// The sampler of `tex`.
    pub fn new(tex: &'a Texture) -> Sampler<'a> {
        let (w, h) = (tex.width as i32, tex.height as i32);
        Sampler {
            tex,
            pow2: (w as u32).is_power_of_two() && (h as u32).is_power_of_two(),
            scale: [f32x4_splat(w as f32 * 256.0), f32x4_splat(h as f32 * 256.0)],
            mask: [i32x4_splat(w - 1), i32x4_splat(h - 1)],
            shift: w.trailing_zeros(),
            end: u32x4_splat(3 * (tex.width * tex.height - 1)),
        }
    }

    /// The texture.
    pub fn texture(&self) -> &'a Texture {
        self.tex
    }
}

/// Red, green and blue of four bilinear samples at (s, t).
#[inline(always)]
pub fn bilinear(sampler: &Sampler, s: v128, t: v128) -> [v128; 3] {
    let tex = sampler.tex;
    if sampler.pow2 {
        let (x0, x1, a) = fixed_taps(s, sampler.scale[0], sampler.mask[0]);
        let (y0, y1, b) = fixed_taps(t, sampler.scale[1], sampler.mask[1]);
        let shift = sampler.shift;
        let rows = fetch(sampler, x0, x1, i32x4_shl(y0, shift), i32x4_shl(y1, shift));
        // the columns' weights as 16-bit pairs (256 − a, a), for the dot
        let a = v128_or(i32x4_sub(i32x4_splat(256), a), i32x4_shl(a, 16));
        let (bottom, top) = (row_fixed(rows[0], a), row_fixed(rows[1], a));
        std::array::from_fn(|c| rows_fixed(bottom[c], top[c], b))
    } else {
        let (w, h) = (tex.width as i32, tex.height as i32);
        let (s, t) = (wrap_unit(s), wrap_unit(t));
        let u = f32x4_sub(f32x4_mul(s, f32x4_splat(w as f32)), f32x4_splat(0.5));
        let v = f32x4_sub(f32x4_mul(t, f32x4_splat(h as f32)), f32x4_splat(0.5));
        let (u0, v0) = (floor(u), floor(v));
        let (a, b) = (f32x4_sub(u, u0), f32x4_sub(v, v0));
        let (x0, x1) = indices(u0, w);
        let (y0, y1) = indices(v0, h);
        let width = i32x4_splat(w);
        let rows = fetch(sampler, x0, x1, i32x4_mul(y0, width), i32x4_mul(y1, width));
        let (bottom, top) = (row_channels(rows[0]), row_channels(rows[1]));
        std::array::from_fn(|c| {
            let bottom = lerp(bottom[c].0, bottom[c].1, a);
            let top = lerp(top[c].0, top[c].1, a);
            f32x4_mul(lerp(bottom, top, b), f32x4_splat(1.0 / 255.0))
        })
    }
}

/// The texture's `fixed_taps` in lanes, for a power-of-two size n (`scale`
/// n·256, `mask` n − 1): the first and second texel index along one axis
/// and the second's weight in 256ths. Out of range (|s·n·256| ≥ 2³¹) or
/// NaN reads texel 0, as the scalar code's i32::MIN does.
#[inline(always)]
fn fixed_taps(s: v128, scale: v128, mask: v128) -> (v128, v128, v128) {
    let scaled = f32x4_mul(s, scale);
    let in_range = f32x4_lt(f32x4_abs(scaled), f32x4_splat(2_147_483_648.0));
    let fixed = v128_bitselect(i32x4_trunc_sat_f32x4(f32x4_nearest(scaled)), i32x4_splat(i32::MIN), in_range);
    let u = i32x4_sub(fixed, i32x4_splat(128));
    let i0 = v128_and(i32x4_shr(u, 8), mask);
    let i1 = v128_and(i32x4_add(i0, i32x4_splat(1)), mask);
    (i0, i1, v128_and(u, i32x4_splat(255)))
}

/// The texture's `wrap_unit` in lanes: the fraction in [0, 1), 0 for NaN,
/// infinities and |x| ≥ 2²².
#[inline(always)]
fn wrap_unit(x: v128) -> v128 {
    let f = f32x4_sub(x, floor(x));
    let ok = v128_and(f32x4_lt(f32x4_abs(x), f32x4_splat(4_194_304.0)), f32x4_lt(f, f32x4_splat(1.0)));
    v128_and(f, ok)
}

/// [`crate::math::floor`] in lanes (for |x| < 2²²): its two additions and
/// its correction, not f32x4_floor (which differs on −0).
#[inline(always)]
fn floor(x: v128) -> v128 {
    let magic = f32x4_splat(crate::math::ROUND_MAGIC);
    let r = f32x4_sub(f32x4_add(x, magic), magic);
    f32x4_sub(r, v128_and(f32x4_gt(r, x), f32x4_splat(1.0)))
}

/// The wrapped first and second texel index along one axis of size n,
/// from the first's floor c0 in [−1, n − 1].
#[inline(always)]
fn indices(c0: v128, n: i32) -> (v128, v128) {
    let i0 = v128_bitselect(i32x4_splat(n - 1), i32x4_trunc_sat_f32x4(c0), f32x4_lt(c0, f32x4_splat(0.0)));
    let next = i32x4_add(i0, i32x4_splat(1));
    (i0, v128_andnot(next, i32x4_eq(next, i32x4_splat(n))))
}

/// One texel row of four bilinear samples: each lane's first and second
/// texel side by side in 8 bytes (RGB, RGB, two bytes more), lanes 0 and 1
/// in the first vector, 2 and 3 in the second.
#[derive(Clone, Copy)]
struct Row(v128, v128);

/// The two texel rows of each lane: (x0, r0) and (x1, r0), then (x0, r1)
/// and (x1, r1), where r0 and r1 are the rows' first texels.
#[inline(always)]
fn fetch(sampler: &Sampler, x0: v128, x1: v128, r0: v128, r1: v128) -> [Row; 2] {
    // every offset at most the last texel's, whatever the coordinates were
    // (the taps give only such indices; this makes the loads sound
    // regardless: the padding covers 8 bytes from the last texel)
    let at = |r: v128, x: v128| {
        let i = i32x4_add(r, x);
        u32x4_min(i32x4_add(i32x4_add(i, i), i), sampler.end)
    };
    let base = sampler.tex.texels.as_ptr() as *const u8;
    let next = i32x4_add(x0, i32x4_splat(1));
    // (a bitmask: V8 compiles all_true to six instructions)
    if i32x4_bitmask(i32x4_eq(x1, next)) == 0xf {
        // the usual case: no lane at the last column, so each lane's two
        // texels of a row are one 8-byte load
        [pairs(base, at(r0, x0)), pairs(base, at(r1, x0))]
    } else {
        // a lane at the last column wraps to the first
        [joined(base, at(r0, x0), at(r0, x1)), joined(base, at(r1, x0), at(r1, x1))]
    }
}

/// The 8 bytes at each lane's byte offset.
#[inline(always)]
fn pairs(base: *const u8, at: v128) -> Row {
    // SAFETY: each offset is at most 3·(texels − 1) (fetch), and the
    // texture's padding (three texels after the last) covers the 8 bytes.
    unsafe {
        let load = |lo: u32, hi: u32| {
            let v = v128_load64_zero(base.add(lo as usize) as *const u64);
            v128_load64_lane::<1>(v, base.add(hi as usize) as *const u64)
        };
        Row(
            load(u32x4_extract_lane::<0>(at), u32x4_extract_lane::<1>(at)),
            load(u32x4_extract_lane::<2>(at), u32x4_extract_lane::<3>(at)),
        )
    }
}

/// The texels at each lane's two byte offsets, side by side as
/// [`pairs`] gives them.
#[inline(always)]
fn joined(base: *const u8, first: v128, second: v128) -> Row {
    // SAFETY: as pairs: each 4-byte read lies inside the texels and padding.
    let texel = |at: u32| unsafe { u64::from(std::ptr::read_unaligned(base.add(at as usize) as *const u32)) };
    let pair = |a: u32, b: u32| (texel(a) & 0xff_ffff) | (texel(b) << 24);
    let (a, b) = (lanes(first), lanes(second));
    Row(u64x2(pair(a[0], b[0]), pair(a[1], b[1])), u64x2(pair(a[2], b[2]), pair(a[3], b[3])))
}

/// The four lanes as `u32`s (for the rare wrapped fetch).
#[inline(always)]
fn lanes(v: v128) -> [u32; 4] {
    [u32x4_extract_lane::<0>(v), u32x4_extract_lane::<1>(v), u32x4_extract_lane::<2>(v), u32x4_extract_lane::<3>(v)]
}

/// One row's blend of its texel pairs by the 16-bit weight pairs
/// (256 − k, k): red, green and blue in 256ths, as integers (t₀·(256 − k)
/// plus t₁·k), one dot product of each lane's two texels' channel side by
/// side as 16-bit values.
#[inline(always)]
fn row_fixed(row: Row, a: v128) -> [v128; 3] {
    // red of the four lanes' pairs, then green; then blue (twice)
    let rg = i8x16_shuffle::<0, 3, 8, 11, 16, 19, 24, 27, 1, 4, 9, 12, 17, 20, 25, 28>(row.0, row.1);
    let b = i8x16_shuffle::<2, 5, 10, 13, 18, 21, 26, 29, 2, 5, 10, 13, 18, 21, 26, 29>(row.0, row.1);
    [
        i32x4_dot_i16x8(u16x8_extend_low_u8x16(rg), a),
        i32x4_dot_i16x8(u16x8_extend_high_u8x16(rg), a),
        i32x4_dot_i16x8(u16x8_extend_low_u8x16(b), a),
    ]
}

/// The blend of two rows in 256ths (B and T) by b in 256ths, scaled to
/// [0, 1]. The float blend's every step is exact here: a row's
/// t₀ + (t₁ − t₀)·k/256 of bytes is B/256, the rows' blend
/// B/256 + (T − B)/256 · b/256 is (256·B + (T − B)·b)/65536 with a
/// numerator below 2²⁴; so the integer X = 256·B + (T − B)·b, times
/// (1/255)/65536 (the scalar code's 1/255, scaled by a power of two),
/// gives the scalar code's bits with its one rounding.
#[inline(always)]
fn rows_fixed(bottom: v128, top: v128, b: v128) -> v128 {
    let x = i32x4_add(i32x4_shl(bottom, 8), i32x4_mul(i32x4_sub(top, bottom), b));
    f32x4_mul(f32x4_convert_i32x4(x), f32x4_splat(1.0 / 255.0 / 65536.0))
}

/// A row's channels as floats in 0 ..= 255: (first texels', second
/// texels') for red, green and blue.
#[inline(always)]
fn row_channels(row: Row) -> [(v128, v128); 3] {
    // the first texels' red, the second's red, the first's green, the
    // second's green; then blue, first and second
    let rg = i8x16_shuffle::<0, 8, 16, 24, 3, 11, 19, 27, 1, 9, 17, 25, 4, 12, 20, 28>(row.0, row.1);
    let b = i8x16_shuffle::<2, 10, 18, 26, 5, 13, 21, 29, 2, 10, 18, 26, 5, 13, 21, 29>(row.0, row.1);
    let float = |bytes: v128, high: bool| {
        let wide = if high { u16x8_extend_high_u8x16(bytes) } else { u16x8_extend_low_u8x16(bytes) };
        (f32x4_convert_u32x4(u32x4_extend_low_u16x8(wide)), f32x4_convert_u32x4(u32x4_extend_high_u16x8(wide)))
    };
    [float(rg, false), float(rg, true), float(b, false)]
}

/// a + (b − a)·t, as the scalar sampler's lerp.
#[inline(always)]
fn lerp(a: v128, b: v128, t: v128) -> v128 {
    f32x4_add(a, f32x4_mul(f32x4_sub(b, a), t))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::options::Filter;

    /// Four lanes give the scalar sampler's bits, for power-of-two sizes
    /// (the integer blend) and others (the float one), at coordinates
    /// anywhere: wrapped, negative, at the last column and row, huge, NaN.
    #[test]
    fn four_lane_bilinear_gives_the_scalar_bits() {
        for (w, h) in [(64, 64), (8, 2), (1, 1), (5, 3), (7, 16), (1, 9)] {
            let rgba: Vec<u8> = (0..w * h * 4).map(|i| (i * 37 % 251) as u8).collect();
            let tex = Texture::from_rgba8_top_down(w, h, &rgba).expect("texture");
            let mut coords: Vec<f32> = (0..4000).map(|i| (i as f32 * 0.618_034).fract() * 6.0 - 3.0).collect();
            coords.extend([f32::NAN, f32::INFINITY, -1e9, 3e7, 1.0, 0.0, -0.0, 0.999_999_9, -1.0 / 64.0, 63.5 / 64.0]);
            for st in coords.chunks(8) {
                let mut s = [0.5f32; 4];
                let mut t = [0.5f32; 4];
                for (i, c) in st.iter().enumerate() {
                    if i < 4 {
                        s[i] = *c;
                    } else {
                        t[i - 4] = *c;
                    }
                }
                t.rotate_left(1);
                let c = bilinear(&Sampler::new(&tex), f32x4(s[0], s[1], s[2], s[3]), f32x4(t[0], t[1], t[2], t[3]));
                for i in 0..4 {
                    let want = tex.sample(glam::Vec2::new(s[i], t[i]), Filter::Bilinear);
                    let got = [c[0], c[1], c[2]].map(|v| {
                        let lanes = [
                            f32x4_extract_lane::<0>(v),
                            f32x4_extract_lane::<1>(v),
                            f32x4_extract_lane::<2>(v),
                            f32x4_extract_lane::<3>(v),
                        ];
                        lanes[i]
                    });
                    assert_eq!(
                        got.map(f32::to_bits),
                        [want.x, want.y, want.z].map(f32::to_bits),
                        "{w}x{h} at ({}, {})",
                        s[i],
                        t[i]
                    );
                }
            }
        }
    }
}
