//! Bilinear sampling of eight texture coordinates at once with AVX2: the
//! four texels of each lane are gathered, and the address arithmetic and
//! the blends run in 8-wide vectors. Same operations as
//! [`Texture::sample`], so the same bits (tested below); for a power-of-two
//! texture the blend's rows in integers, which give those bits exactly.
use std::arch::x86_64::*;

use super::Avx2;
use crate::simd::portable::{F, F8, V, V8};
use crate::texture::Texture;

/// [`super::wrap_unit`] in lanes.
///
/// # Safety
/// The CPU must support AVX2.
#[inline(always)]
unsafe fn wrap_unit(x: __m256) -> __m256 {
    // SAFETY: AVX2 is this function's precondition; these intrinsics touch no memory.
    unsafe {
        let magic = _mm256_set1_ps(12_582_912.0);
        let r = _mm256_sub_ps(_mm256_add_ps(x, magic), magic); // round
        let floor = _mm256_sub_ps(r, _mm256_and_ps(_mm256_cmp_ps::<_CMP_GT_OQ>(r, x), _mm256_set1_ps(1.0)));
        let f = _mm256_sub_ps(x, floor);
        let abs = _mm256_andnot_ps(_mm256_set1_ps(-0.0), x);
        // in range (NaN fails) and below 1
        let ok = _mm256_and_ps(
            _mm256_cmp_ps::<_CMP_LT_OQ>(abs, _mm256_set1_ps(4_194_304.0)),
            _mm256_cmp_ps::<_CMP_LT_OQ>(f, _mm256_set1_ps(1.0)),
        );
        _mm256_and_ps(f, ok)
    }
}

/// math::floor for values in [−1, 2²²), as in the scalar sampler.
///
/// # Safety
/// The CPU must support AVX2.
#[inline(always)]
unsafe fn floor(x: __m256) -> __m256 {
    // SAFETY: AVX2 is this function's precondition; these intrinsics touch no memory.
    unsafe {
        let magic = _mm256_set1_ps(12_582_912.0);
        let r = _mm256_sub_ps(_mm256_add_ps(x, magic), magic);
        _mm256_sub_ps(r, _mm256_and_ps(_mm256_cmp_ps::<_CMP_GT_OQ>(r, x), _mm256_set1_ps(1.0)))
    }
}

/// [`super::fixed_taps`] in lanes, for a power-of-two size n: the
/// first and second texel index along one axis and the second's weight
/// in 256ths (cvtps2dq rounds to even, and gives i32::MIN out of range).
///
/// # Safety
/// The CPU must support AVX2.
#[inline(always)]
unsafe fn fixed_taps(s: __m256, n: i32) -> (__m256i, __m256i, __m256i) {
    // SAFETY: AVX2 is this function's precondition; these intrinsics touch no memory.
    unsafe {
        let mask = _mm256_set1_epi32(n - 1);
        let fixed = _mm256_cvtps_epi32(_mm256_mul_ps(s, _mm256_set1_ps((n * 256) as f32)));
        let u = _mm256_sub_epi32(fixed, _mm256_set1_epi32(128));
        let i0 = _mm256_and_si256(_mm256_srai_epi32::<8>(u), mask);
        let i1 = _mm256_and_si256(_mm256_add_epi32(i0, _mm256_set1_epi32(1)), mask);
        (i0, i1, _mm256_and_si256(u, _mm256_set1_epi32(255)))
    }
}

/// The wrapped first and second texel index along one axis.
///
/// # Safety
/// The CPU must support AVX2.
#[inline(always)]
unsafe fn indices(c0: __m256, n: i32) -> (__m256i, __m256i) {
    // SAFETY: AVX2 is this function's precondition; these intrinsics touch no memory.
    unsafe {
        let last = _mm256_set1_epi32(n - 1);
        let neg = _mm256_castps_si256(_mm256_cmp_ps::<_CMP_LT_OQ>(c0, _mm256_setzero_ps()));
        let i0 = _mm256_blendv_epi8(_mm256_cvttps_epi32(c0), last, neg);
        let next = _mm256_add_epi32(i0, _mm256_set1_epi32(1));
        let wrap = _mm256_cmpeq_epi32(next, _mm256_set1_epi32(n));
        (i0, _mm256_andnot_si256(wrap, next))
    }
}

/// Red, green and blue of gathered texels, as floats in 0 ..= 255.
///
/// # Safety
/// The CPU must support AVX2.
#[inline(always)]
unsafe fn channels(t: __m256i) -> [__m256; 3] {
    // SAFETY: AVX2 is this function's precondition; these intrinsics touch no memory.
    unsafe {
        let byte = _mm256_set1_epi32(0xff);
        [
            _mm256_cvtepi32_ps(_mm256_and_si256(t, byte)),
            _mm256_cvtepi32_ps(_mm256_and_si256(_mm256_srli_epi32::<8>(t), byte)),
            _mm256_cvtepi32_ps(_mm256_and_si256(_mm256_srli_epi32::<16>(t), byte)),
        ]
    }
}

/// The texels at row + x, gathered: four bytes from each, its RGB and
/// the next texel's red.
///
/// # Safety
/// The CPU must support AVX2; every lane's `(row + x)·3 + 4` bytes within the buffer at `base`.
#[inline(always)]
unsafe fn gather(base: *const u8, row: __m256i, x: __m256i) -> __m256i {
    // SAFETY: AVX2 is this function's precondition; each lane reads 4 bytes at base + 3(row + x), inside the texels (precondition: the padding covers the 4th byte).
    unsafe { _mm256_i32gather_epi32::<1>(base as *const i32, byte_offsets(_mm256_add_epi32(row, x))) }
}

/// Texel indices as byte offsets (3 bytes a texel).
///
/// # Safety
/// The CPU must support AVX2.
#[inline(always)]
unsafe fn byte_offsets(index: __m256i) -> __m256i {
    // SAFETY: AVX2 is this function's precondition; these intrinsics touch no memory.
    unsafe { _mm256_add_epi32(_mm256_add_epi32(index, index), index) }
}

/// Each lane's texel offset in bytes, for the scalar loads of
/// [`pairs`], from its texel index.
///
/// # Safety
/// The CPU must support AVX2.
#[inline(always)]
unsafe fn lanes_of(index: __m256i) -> [u32; 8] {
    // SAFETY: AVX2 is this function's precondition; the store is to a local array of eight lanes.
    unsafe {
        let mut at = [0u32; 8];
        _mm256_storeu_si256(at.as_mut_ptr() as *mut __m256i, byte_offsets(index));
        at
    }
}

/// The texels at `base + at[i]` and the one after, for each lane i, as
/// [`Row`] vectors: one 8-byte load per lane. Every `at[i] + 1` must
/// lie in the image.
///
/// # Safety
/// The CPU must support AVX2; every `at[i] + 8` bytes within the buffer at `base`.
#[inline(always)]
unsafe fn pairs(base: *const u8, at: &[u32; 8]) -> Row {
    // SAFETY: AVX2 is this function's precondition; each 8-byte load lies in the buffer (precondition; the texture's padding covers the bytes after the last texel).
    unsafe {
        let q = |i: usize| base.add(at[i] as usize) as *const __m128i;
        Row(_mm256_set_m128i(two(q(4), q(5)), two(q(0), q(1))), _mm256_set_m128i(two(q(6), q(7)), two(q(2), q(3))))
    }
}

/// One texel row of eight bilinear samples: each lane's texel and the
/// next one side by side in 8 bytes (RGB, RGB, two bytes more), lanes
/// 0 1 | 4 5 in the first vector, 2 3 | 6 7 in the second, as the
/// 8-byte loads give them.
#[derive(Clone, Copy)]
struct Row(__m256i, __m256i);

impl Row {
    /// The row from vectors of first and second texels (four bytes
    /// each, RGB first): each lane's two side by side, the second moved
    /// down a byte, against the first's RGB.
    ///
    /// # Safety
    /// The CPU must support AVX2.
    #[inline(always)]
    unsafe fn of(t0: __m256i, t1: __m256i) -> Row {
        // SAFETY: AVX2 is this function's precondition; these intrinsics touch no memory.
        unsafe {
            #[rustfmt::skip]
        let close = _mm256_setr_epi8(
            0, 1, 2, 4, 5, 6, -1, -1, 8, 9, 10, 12, 13, 14, -1, -1,
            0, 1, 2, 4, 5, 6, -1, -1, 8, 9, 10, 12, 13, 14, -1, -1,
        );
            let (a, b) = (_mm256_unpacklo_epi32(t0, t1), _mm256_unpackhi_epi32(t0, t1));
            Row(_mm256_shuffle_epi8(a, close), _mm256_shuffle_epi8(b, close))
        }
    }

    /// The first and the second texels, lane by lane (four bytes each,
    /// RGB first).
    ///
    /// # Safety
    /// The CPU must support AVX2.
    #[inline(always)]
    unsafe fn texels(self) -> (__m256i, __m256i) {
        // SAFETY: AVX2 is this function's precondition; these intrinsics touch no memory.
        unsafe {
            let second = Row(_mm256_srli_epi64::<24>(self.0), _mm256_srli_epi64::<24>(self.1));
            (self.low_halves(), second.low_halves())
        }
    }

    /// The first four bytes of each lane's eight.
    ///
    /// # Safety
    /// The CPU must support AVX2.
    #[inline(always)]
    unsafe fn low_halves(self) -> __m256i {
        // SAFETY: AVX2 is this function's precondition; these intrinsics touch no memory.
        unsafe {
            let (a, b) = (_mm256_castsi256_ps(self.0), _mm256_castsi256_ps(self.1));
            _mm256_castps_si256(_mm256_shuffle_ps::<0b10_00_10_00>(a, b))
        }
    }
}

/// Eight bytes from each of `p` and `q`, side by side.
///
/// # Safety
/// The CPU must support AVX2; `p` and `q` valid for reading 8 bytes.
#[inline(always)]
unsafe fn two(p: *const __m128i, q: *const __m128i) -> __m128i {
    // SAFETY: AVX2 is this function's precondition; p and q are valid for 8 bytes (precondition).
    unsafe { _mm_unpacklo_epi64(_mm_loadl_epi64(p), _mm_loadl_epi64(q)) }
}

/// # Safety
/// The CPU must support AVX2.
#[inline(always)]
unsafe fn lerp(a: __m256, b: __m256, t: __m256) -> __m256 {
    // SAFETY: AVX2 is this function's precondition; these intrinsics touch no memory.
    unsafe { _mm256_add_ps(a, _mm256_mul_ps(_mm256_sub_ps(b, a), t)) }
}

/// Eight bilinear samples at (s, t).
///
#[inline(always)]
pub fn sample_bilinear(_: Avx2, tex: &Texture, s: F8, t: F8) -> V8 {
    // SAFETY: the token proves the CPU has AVX2.
    unsafe { sample_bilinear_avx2(tex, s, t) }
}

/// # Safety
/// The CPU must support AVX2.
#[inline]
#[target_feature(enable = "avx2")]
unsafe fn sample_bilinear_avx2(tex: &Texture, s: F8, t: F8) -> V8 {
    // SAFETY: AVX2 is this function's precondition; bilinear reads only texels of `tex` (fetch's precondition holds for its taps).
    unsafe {
        let c = bilinear(tex, _mm256_loadu_ps(s.0.as_ptr()), _mm256_loadu_ps(t.0.as_ptr()));
        let mut out = [[0.0f32; 8]; 3];
        for (o, c) in out.iter_mut().zip(c) {
            _mm256_storeu_ps(o.as_mut_ptr(), c);
        }
        V { x: F(out[0]), y: F(out[1]), z: F(out[2]) }
    }
}

/// [`sample_bilinear`] in registers: red, green and blue of the eight
/// samples at (s, t).
///
/// # Safety
/// The CPU must support AVX2 (the caller is compiled for it).
#[inline(always)]
pub unsafe fn bilinear(tex: &Texture, s: __m256, t: __m256) -> [__m256; 3] {
    // SAFETY: AVX2 is this function's precondition; as sample_bilinear_avx2.
    unsafe {
        let taps = taps(tex, s, t);
        mix(fetch(tex, &taps), &taps)
    }
}

/// [`bilinear`] for two groups of eight, each step done for both before
/// the next: two independent chains of dependent operations side by
/// side, which the processor overlaps (the same bits).
///
/// # Safety
/// The CPU must support AVX2 (the caller is compiled for it).
#[inline(always)]
pub unsafe fn bilinear_pair(tex: &Texture, st: [(__m256, __m256); 2]) -> [[__m256; 3]; 2] {
    // SAFETY: AVX2 is this function's precondition; as sample_bilinear_avx2.
    unsafe {
        let taps = [taps(tex, st[0].0, st[0].1), taps(tex, st[1].0, st[1].1)];
        let rows = [fetch(tex, &taps[0]), fetch(tex, &taps[1])];
        [mix(rows[0], &taps[0]), mix(rows[1], &taps[1])]
    }
}

/// Where eight bilinear samples read: each lane's first and second
/// column and row, the rows' first texels, and the weights of the
/// second column and row.
struct Taps {
    x0: __m256i,
    x1: __m256i,
    y0: __m256i,
    r0: __m256i,
    r1: __m256i,
    weights: Weights,
}

enum Weights {
    /// A power-of-two texture's, in 256ths: the columns' as 16-bit
    /// pairs (256 − a, a) for pmaddwd, the rows' as floats a/256.
    Fixed {
        a: __m256i,
        b: __m256,
    },
    Float {
        a: __m256,
        b: __m256,
    },
}

/// # Safety
/// The CPU must support AVX2.
#[inline(always)]
unsafe fn taps(tex: &Texture, s: __m256, t: __m256) -> Taps {
    // SAFETY: AVX2 is this function's precondition; these intrinsics touch no memory.
    unsafe {
        let (w, h) = (tex.width as i32, tex.height as i32);
        if (w as u32).is_power_of_two() && (h as u32).is_power_of_two() {
            let (x0, x1, a) = fixed_taps(s, w);
            let (y0, y1, b) = fixed_taps(t, h);
            let shift = _mm_cvtsi32_si128(w.trailing_zeros() as i32);
            let (r0, r1) = (_mm256_sll_epi32(y0, shift), _mm256_sll_epi32(y1, shift));
            let a = _mm256_or_si256(_mm256_sub_epi32(_mm256_set1_epi32(256), a), _mm256_slli_epi32::<16>(a));
            let b = _mm256_mul_ps(_mm256_cvtepi32_ps(b), _mm256_set1_ps(1.0 / 256.0));
            Taps { x0, x1, y0, r0, r1, weights: Weights::Fixed { a, b } }
        } else {
            let s = wrap_unit(s);
            let t = wrap_unit(t);
            let u = _mm256_sub_ps(_mm256_mul_ps(s, _mm256_set1_ps(w as f32)), _mm256_set1_ps(0.5));
            let v = _mm256_sub_ps(_mm256_mul_ps(t, _mm256_set1_ps(h as f32)), _mm256_set1_ps(0.5));
            let (u0, v0) = (floor(u), floor(v));
            let (a, b) = (_mm256_sub_ps(u, u0), _mm256_sub_ps(v, v0));
            let (x0, x1) = indices(u0, w);
            let (y0, y1) = indices(v0, h);
            let wv = _mm256_set1_epi32(w);
            let (r0, r1) = (_mm256_mullo_epi32(y0, wv), _mm256_mullo_epi32(y1, wv));
            Taps { x0, x1, y0, r0, r1, weights: Weights::Float { a, b } }
        }
    }
}

/// The two texel rows of each lane: (x0, y0) and (x1, y0), then (x0, y1)
/// and (x1, y1).
///
/// # Safety
/// The CPU must support AVX2.
#[inline(always)]
unsafe fn fetch(tex: &Texture, p: &Taps) -> [Row; 2] {
    // SAFETY: AVX2 is this function's precondition; the texel indices of `p` lie in the texture (taps wraps them), and its padding covers the 8-byte loads' last bytes.
    unsafe {
        let (w, h) = (tex.width as i32, tex.height as i32);
        let base = tex.texels.as_ptr() as *const u8;
        let last_column = _mm256_movemask_ps(_mm256_castsi256_ps(_mm256_cmpeq_epi32(p.x0, _mm256_set1_epi32(w - 1))));
        let last_row = _mm256_movemask_ps(_mm256_castsi256_ps(_mm256_cmpeq_epi32(p.y0, _mm256_set1_epi32(h - 1))));
        if last_column | last_row == 0 {
            // the usual case: x1 = x0 + 1 and y1 = y0 + 1 in every lane, so
            // each row's two texels are one 8-byte load (AVX2's gather is
            // slow on many CPUs: 8 plain loads beat it), the second row's
            // a row further on from the same index
            let at = lanes_of(_mm256_add_epi32(p.r0, p.x0));
            let next_row = tex.texels.as_ptr().add(w as usize) as *const u8;
            [pairs(base, &at), pairs(next_row, &at)]
        } else if last_column == 0 {
            // a lane at the last row wraps to the first
            [pairs(base, &lanes_of(_mm256_add_epi32(p.r0, p.x0))), pairs(base, &lanes_of(_mm256_add_epi32(p.r1, p.x0)))]
        } else {
            // a lane at the last column wraps to the first
            [
                Row::of(gather(base, p.r0, p.x0), gather(base, p.r0, p.x1)),
                Row::of(gather(base, p.r1, p.x0), gather(base, p.r1, p.x1)),
            ]
        }
    }
}

/// The blend of [`fetch`]'s texels by the taps' weights.
///
/// # Safety
/// The CPU must support AVX2.
#[inline(always)]
unsafe fn mix(rows: [Row; 2], p: &Taps) -> [__m256; 3] {
    // SAFETY: AVX2 is this function's precondition; these intrinsics touch no memory.
    unsafe {
        match p.weights {
            Weights::Fixed { a, b } => mix_fixed(rows, a, b),
            Weights::Float { a, b } => {
                let ((t00, t10), (t01, t11)) = (rows[0].texels(), rows[1].texels());
                let [t00, t10, t01, t11] = [channels(t00), channels(t10), channels(t01), channels(t11)];
                // (plain functions, not closures: a closure is not compiled for
                // AVX2 and would be called, its vectors passed through memory)
                [
                    blend(t00[0], t10[0], t01[0], t11[0], a, b),
                    blend(t00[1], t10[1], t01[1], t11[1], a, b),
                    blend(t00[2], t10[2], t01[2], t11[2], a, b),
                ]
            }
        }
    }
}

/// [`mix`] with weights in 256ths, in integers where the float blend is
/// exact anyway: a row's blend t₀ + (t₁ − t₀)·k/256 of bytes is
/// (t₀(256 − k) + t₁k)/256 exactly, one pmaddwd of the two texels'
/// channels side by side as 16-bit pairs; the blend of the two rows
/// (multiples of 1/256 below 256, with a weight in 256ths: below 2²⁴
/// 65536ths) is exact in floats too. So the bits are those of the float
/// blend, with one instruction where it took nine.
///
/// # Safety
/// The CPU must support AVX2.
#[inline(always)]
unsafe fn mix_fixed(rows: [Row; 2], a: __m256i, b: __m256) -> [__m256; 3] {
    // SAFETY: AVX2 is this function's precondition; these intrinsics touch no memory.
    unsafe {
        let bottom = row_fixed(rows[0], a);
        let top = row_fixed(rows[1], a);
        [rows_fixed(bottom[0], top[0], b), rows_fixed(bottom[1], top[1], b), rows_fixed(bottom[2], top[2], b)]
    }
}

/// The blend of two rows in 256ths by b, scaled to [0, 1] (the rows are
/// 256 times the float blend's: the scale makes up for it).
///
/// # Safety
/// The CPU must support AVX2.
#[inline(always)]
unsafe fn rows_fixed(bottom: __m256i, top: __m256i, b: __m256) -> __m256 {
    // SAFETY: AVX2 is this function's precondition; these intrinsics touch no memory.
    unsafe {
        let blended = lerp(_mm256_cvtepi32_ps(bottom), _mm256_cvtepi32_ps(top), b);
        _mm256_mul_ps(blended, _mm256_set1_ps(1.0 / 255.0 / 256.0))
    }
}

/// One row's blend of its texel pairs by 16-bit weight pairs
/// (256 − k, k): red, green and blue in 256ths, as integers. Byte
/// shuffles put each lane's two texels' channel side by side as 16-bit
/// values, straight from the 8-byte loads.
///
/// # Safety
/// The CPU must support AVX2.
#[inline(always)]
unsafe fn row_fixed(row: Row, a: __m256i) -> [__m256i; 3] {
    // SAFETY: AVX2 is this function's precondition; these intrinsics touch no memory.
    unsafe {
        // per 16-byte half (two lanes' pairs): red of both lanes, then green;
        // blue of both (twice)
        #[rustfmt::skip]
    let rg = _mm256_setr_epi8(
        0, -1, 3, -1, 8, -1, 11, -1, 1, -1, 4, -1, 9, -1, 12, -1,
        0, -1, 3, -1, 8, -1, 11, -1, 1, -1, 4, -1, 9, -1, 12, -1,
    );
        #[rustfmt::skip]
    let bb = _mm256_setr_epi8(
        2, -1, 5, -1, 10, -1, 13, -1, 2, -1, 5, -1, 10, -1, 13, -1,
        2, -1, 5, -1, 10, -1, 13, -1, 2, -1, 5, -1, 10, -1, 13, -1,
    );
        let (rg0, rg1) = (_mm256_shuffle_epi8(row.0, rg), _mm256_shuffle_epi8(row.1, rg));
        let (b0, b1) = (_mm256_shuffle_epi8(row.0, bb), _mm256_shuffle_epi8(row.1, bb));
        // lanes 0 1 and 2 3 (4 5 and 6 7) together
        let r = _mm256_unpacklo_epi64(rg0, rg1);
        let g = _mm256_unpackhi_epi64(rg0, rg1);
        let b = _mm256_unpacklo_epi64(b0, b1);
        [_mm256_madd_epi16(r, a), _mm256_madd_epi16(g, a), _mm256_madd_epi16(b, a)]
    }
}

/// One channel of the bilinear blend, scaled to [0, 1].
///
/// # Safety
/// The CPU must support AVX2.
#[inline(always)]
unsafe fn blend(t00: __m256, t10: __m256, t01: __m256, t11: __m256, a: __m256, b: __m256) -> __m256 {
    // SAFETY: AVX2 is this function's precondition; these intrinsics touch no memory.
    unsafe {
        let bottom = lerp(t00, t10, a);
        let top = lerp(t01, t11, a);
        _mm256_mul_ps(lerp(bottom, top, b), _mm256_set1_ps(1.0 / 255.0))
    }
}
