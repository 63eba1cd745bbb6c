//! The shadow test of eight fragments at once, for the fused pass:
//! [`crate::pipeline::shadow::prepare_at`] in AVX2 lanes (d, the bias and
//! the texel), then the map's depths along the light's axis read (the
//! hard test's one texel gathered, PCF's nine as three rows of three
//! texels lane by lane; with the map's empty border, no bounds checks):
//!
//! ```text
//! lit = 1 if d − bias ≤ d_s, else 0      (pcf: the mean over the 3×3 texels; 1 outside the map)
//! ```
//!
//! The range of depths over each point's block of texels ([`Blocks`], a
//! small array that stays in cache, where the map itself does not) is read
//! first: where d − bias is at most the least, every sample passes (1);
//! beyond the greatest, none does (0). Only where some lane is left, near
//! a shadow's edge, is the next bound read: the point's texel's
//! ([`Blocks::texels`], a byte each, a block's in one cache line), at most
//! which all nine samples pass; it settles most of a caster's lit side.
//! Only lanes still left read the map (PCF's nine, or the one texel). The same shares as
//! [`crate::pipeline::shadow::LightMap::lit_lanes`], so the same bits (a
//! test holds the fused pass to the general path).

use std::arch::x86_64::*;

use super::{Avx2, F8};
use crate::lighting::{Light, ShadowMode};
use crate::pipeline::shadow::blocks::BlockRows;
use crate::pipeline::shadow::{bias_at, depth_at, project, Blocks, LightMap};
use crate::simd::{Simd, V3};

/// The share of directional `light` that reaches each of eight points `p`
/// (unit normals `n`) by `map` (of one face), for the lanes on in `lanes`
/// (1 elsewhere); `bias`, where a flat triangle's was found once
/// ([`flat_bias`]).
#[inline(always)]
pub fn lit(t: Avx2, map: &LightMap, light: &Light, p: V3<F8>, n: V3<F8>, lanes: __m256, bias: Option<F8>) -> __m256 {
    let Some(face) = map.faces.first() else {
        return t.splat(1.0).0;
    };
    let depth = depth_at(t, face, p);
    let bias = match bias {
        Some(b) if face.orthographic => b,
        _ => bias_at(t, map, face, n, V3::splat(t, light.direction), depth),
    };
    let at = project(t, map, face, p, depth, bias);
    let stride = map.size as i32 + 2;
    // SAFETY: the token proves AVX2; each gather reads only lanes inside
    // the map (u, v in 0..size), at texel (v + 1)·stride + u + 1 and its
    // eight neighbours, all within the (size + 2)² border-padded depths
    // (checked below), and block (v / SIDE)·across + u / SIDE, within the
    // across² blocks (checked below: across·SIDE ≥ size), and the four
    // bytes from that block's texel (v % SIDE)·SIDE + u % SIDE, within
    // the texels and their 3 bytes more (checked below).
    unsafe {
        let one = _mm256_set1_ps(1.0);
        if face.linear.len() != (stride * stride) as usize {
            // (no depths: as if nothing was drawn)
            return one;
        }
        let (zero, size) = (_mm256_setzero_ps(), _mm256_set1_ps(map.size as f32));
        let inside = _mm256_and_ps(
            _mm256_and_ps(lanes, _mm256_cmp_ps::<_CMP_GT_OQ>(at.w.0, zero)),
            _mm256_and_ps(
                _mm256_and_ps(_mm256_cmp_ps::<_CMP_GE_OQ>(at.u.0, zero), _mm256_cmp_ps::<_CMP_GE_OQ>(at.v.0, zero)),
                _mm256_and_ps(_mm256_cmp_ps::<_CMP_LT_OQ>(at.u.0, size), _mm256_cmp_ps::<_CMP_LT_OQ>(at.v.0, size)),
            ),
        );
        if _mm256_movemask_ps(inside) == 0 {
            return one;
        }
        // (truncation, as `as usize` of values in 0..size)
        let (col, row) = (_mm256_cvttps_epi32(at.u.0), _mm256_cvttps_epi32(at.v.0));
        let k = _mm256_add_epi32(
            _mm256_mullo_epi32(_mm256_add_epi32(row, _mm256_set1_epi32(1)), _mm256_set1_epi32(stride)),
            _mm256_add_epi32(col, _mm256_set1_epi32(1)),
        );
        let threshold = _mm256_sub_ps(at.depth.0, at.bias.0);
        let base = face.linear.as_ptr();
        let blocks = &face.blocks;
        // what the block's range settles: all samples pass, or none
        let mut settled = _mm256_setzero_ps();
        let mut left = inside;
        if blocks.least.len() == blocks.across * blocks.across && blocks.across * Blocks::SIDE >= map.size as usize {
            // (a block's side and a texel's place in it as shifts: SIDE is a
            // power of two)
            const LOG_SIDE: i32 = Blocks::SIDE.trailing_zeros() as i32;
            let b = _mm256_add_epi32(
                _mm256_mullo_epi32(_mm256_srli_epi32::<LOG_SIDE>(row), _mm256_set1_epi32(blocks.across as i32)),
                _mm256_srli_epi32::<LOG_SIDE>(col),
            );
            // (each read only where the ones before it left some lane: the
            // lit ground needs the least alone, a caster's lit side the texel)
            let least = _mm256_mask_i32gather_ps::<4>(zero, blocks.least.as_ptr(), b, inside);
            let pass = _mm256_and_ps(_mm256_cmp_ps::<_CMP_LE_OQ>(threshold, least), inside);
            settled = _mm256_and_ps(pass, one);
            left = _mm256_andnot_ps(pass, inside);
            // then the texel's own bound: at most it, all nine pass
            if _mm256_movemask_ps(left) != 0 && blocks.texels.len() == blocks.least.len() * Blocks::TEXELS + 3 {
                // (Blocks::texel_index)
                let in_block = |i: __m256i| _mm256_and_si256(i, _mm256_set1_epi32(Blocks::SIDE as i32 - 1));
                let t = _mm256_add_epi32(
                    _mm256_slli_epi32::<{ 2 * LOG_SIDE }>(b),
                    _mm256_add_epi32(_mm256_slli_epi32::<LOG_SIDE>(in_block(row)), in_block(col)),
                );
                let texels = blocks.texels.as_ptr() as *const i32;
                let q = _mm256_mask_i32gather_epi32::<1>(_mm256_setzero_si256(), texels, t, _mm256_castps_si256(left));
                let q = _mm256_cvtepi32_ps(_mm256_and_si256(q, _mm256_set1_epi32(0xff)));
                // (Blocks::bound's operations)
                let bound = _mm256_add_ps(least, _mm256_mul_ps(q, _mm256_set1_ps(blocks.step)));
                let pass = _mm256_and_ps(_mm256_cmp_ps::<_CMP_LE_OQ>(threshold, bound), left);
                settled = _mm256_or_ps(settled, _mm256_and_ps(pass, one));
                left = _mm256_andnot_ps(pass, left);
            }
            // and beyond the block's greatest, none passes (settled stays 0)
            if _mm256_movemask_ps(left) != 0 {
                let greatest = _mm256_mask_i32gather_ps::<4>(zero, blocks.greatest.as_ptr(), b, left);
                let fail = _mm256_and_ps(_mm256_cmp_ps::<_CMP_GT_OQ>(threshold, greatest), left);
                left = _mm256_andnot_ps(fail, left);
            }
        }
        let share = if _mm256_movemask_ps(left) == 0 {
            settled
        } else if map.mode == ShadowMode::Pcf {
            // the count of samples passed, over 9
            let count = pcf_count(base, k, stride, threshold, left);
            let share = _mm256_div_ps(_mm256_cvtepi32_ps(count), _mm256_set1_ps(9.0));
            _mm256_blendv_ps(settled, share, left)
        } else {
            let share = _mm256_and_ps(_mm256_castsi256_ps(passes(base, k, 0, threshold, left)), one);
            _mm256_blendv_ps(settled, share, left)
        };
        _mm256_blendv_ps(one, share, inside)
    }
}

/// How many of the nine texels around texel `k` (rows `stride` apart)
/// hold a depth at least `threshold`, for the lanes in `left` (0
/// elsewhere): lane by lane, each row's three texels in one masked load
/// (the texels beyond the three not read), where nine gathers over all
/// lanes cost more on processors whose gathers are slow.
///
/// # Safety
/// The CPU must support AVX2; `base` must hold the texels `k − stride − 1
/// ..= k + stride + 1` of the lanes in `left`.
#[inline(always)]
unsafe fn pcf_count(base: *const f32, k: __m256i, stride: i32, threshold: __m256, left: __m256) -> __m256i {
    // SAFETY: AVX2 and the texels are this function's preconditions; the
    // masked loads read three texels each, those preconditions name.
    unsafe {
        let (mut at, mut th, mut count) = ([0i32; 8], [0f32; 8], [0i32; 8]);
        _mm256_storeu_si256(at.as_mut_ptr() as *mut __m256i, k);
        _mm256_storeu_ps(th.as_mut_ptr(), threshold);
        let three = _mm_setr_epi32(-1, -1, -1, 0);
        let mut lanes = _mm256_movemask_ps(left) as u32;
        while lanes != 0 {
            let i = lanes.trailing_zeros() as usize;
            lanes &= lanes - 1;
            let t = _mm_set1_ps(th[i]);
            let centre = base.offset(at[i] as isize - 1);
            let (up, down) = (centre.offset(-(stride as isize)), centre.offset(stride as isize));
            let above = _mm_movemask_ps(_mm_cmp_ps::<_CMP_LE_OQ>(t, _mm_maskload_ps(up, three))) & 7;
            let middle = _mm_movemask_ps(_mm_cmp_ps::<_CMP_LE_OQ>(t, _mm_maskload_ps(centre, three))) & 7;
            let below = _mm_movemask_ps(_mm_cmp_ps::<_CMP_LE_OQ>(t, _mm_maskload_ps(down, three))) & 7;
            count[i] = (above | middle << 3 | below << 6).count_ones() as i32;
        }
        _mm256_loadu_si256(count.as_ptr() as *const __m256i)
    }
}

/// Where `threshold ≤` the depth at texel `k + offset` (all bits set), for
/// the lanes in `inside` (clear elsewhere: nothing read).
///
/// # Safety
/// The CPU must support AVX2; `base` must hold the texels `k + offset` of
/// the lanes in `inside`.
#[inline(always)]
unsafe fn passes(base: *const f32, k: __m256i, offset: i32, threshold: __m256, inside: __m256) -> __m256i {
    // SAFETY: AVX2 and the texels are this function's preconditions.
    unsafe {
        let zero = _mm256_setzero_ps();
        let d = _mm256_mask_i32gather_ps::<4>(zero, base, _mm256_add_epi32(k, _mm256_set1_epi32(offset)), inside);
        _mm256_castps_si256(_mm256_and_ps(_mm256_cmp_ps::<_CMP_LE_OQ>(threshold, d), inside))
    }
}

/// The bias of directional `light`'s `map` on a flat triangle of unit
/// normal `n`: [`bias_at`] once, where it depends on n alone (an
/// orthographic face).
#[inline(always)]
pub fn flat_bias(t: Avx2, map: &LightMap, light: &Light, n: V3<F8>) -> Option<F8> {
    let face = map.faces.first().filter(|f| f.orthographic)?;
    Some(bias_at(t, map, face, n, V3::splat(t, light.direction), t.splat(0.0)))
}

/// [`BlockRows::fill`] in AVX2: its plain loops, eight texels wide, and
/// the texels' bounds a block's row at a time ([`texel_row`]).
#[allow(clippy::too_many_arguments)]
pub(crate) fn fill_block_row(
    avx2: Avx2,
    rows: &BlockRows,
    by: usize,
    blocks: std::ops::Range<usize>,
    lo: &mut [f32],
    hi: &mut [f32],
    texels: &mut [u8],
    scratch: &mut [Vec<f32>; 3],
) {
    // SAFETY: the token proves the CPU has AVX2.
    unsafe { fill_block_row_avx2(avx2, rows, by, blocks, lo, hi, texels, scratch) }
}

#[target_feature(enable = "avx2")]
#[allow(clippy::too_many_arguments)]
fn fill_block_row_avx2(
    avx2: Avx2,
    rows: &BlockRows,
    by: usize,
    blocks: std::ops::Range<usize>,
    lo: &mut [f32],
    hi: &mut [f32],
    texels: &mut [u8],
    scratch: &mut [Vec<f32>; 3],
) {
    rows.fill(by, blocks, (lo, hi), texels, scratch, |rows, least3, lo, texels, j| {
        texel_row(avx2, rows, least3, lo, texels, j)
    });
}

/// [`BlockRows::texel_row`], a block's eight texels at a time: the same
/// operations as [`Blocks::quantize`] lane by lane, so the same bytes; a
/// last block narrower than eight by the plain loop.
#[inline(always)]
fn texel_row(_: Avx2, rows: &BlockRows, least3: &[f32], lo: &[f32], texels: &mut [u8], j: usize) {
    let (step, inv_step) = (rows.step, rows.inv_step);
    assert!(j < Blocks::SIDE);
    // the whole blocks of eight texels (the bounds checked once, here)
    let whole = (least3.len() / Blocks::SIDE).min(lo.len()).min(texels.len() / Blocks::TEXELS);
    let mut bx = 0;
    // SAFETY: the token proves AVX2; the loads read least3[8·bx .. 8·bx + 8]
    // (checked) and lo[bx] (checked), the store texels[64·bx + 8·j ..][..8],
    // within the block's 64 bytes (checked: j < 8).
    unsafe {
        let (zero, top) = (_mm256_setzero_ps(), _mm256_set1_ps(254.0));
        let (steps, inv) = (_mm256_set1_ps(step), _mm256_set1_ps(inv_step));
        while bx < whole {
            let m = _mm256_loadu_ps(least3.as_ptr().add(bx * Blocks::SIDE));
            let least = _mm256_set1_ps(lo[bx]);
            // (Blocks::quantize: the estimate, clamped, NaN to 0)
            let e = _mm256_mul_ps(_mm256_sub_ps(m, least), inv);
            let positive = _mm256_cmp_ps::<_CMP_GT_OQ>(e, zero);
            let e = _mm256_and_ps(_mm256_blendv_ps(top, e, _mm256_cmp_ps::<_CMP_LT_OQ>(e, top)), positive);
            let mut q = _mm256_cvttps_epi32(e);
            let above = |q: __m256i| {
                let bound = _mm256_add_ps(least, _mm256_mul_ps(_mm256_cvtepi32_ps(q), steps));
                _mm256_castps_si256(_mm256_cmp_ps::<_CMP_GT_OQ>(bound, m))
            };
            for _ in 0..2 {
                let down = _mm256_and_si256(_mm256_cmpgt_epi32(q, _mm256_setzero_si256()), above(q));
                q = _mm256_add_epi32(q, down);
            }
            q = _mm256_andnot_si256(above(q), q);
            // (eight 32-bit values in 0..=254 to bytes: 0 1 2 3 of each half)
            let bytes = _mm256_packus_epi16(_mm256_packus_epi32(q, q), _mm256_setzero_si256());
            let out = texels.as_mut_ptr().add(bx * Blocks::TEXELS + j * Blocks::SIDE);
            (out as *mut i32).write_unaligned(_mm_cvtsi128_si32(_mm256_castsi256_si128(bytes)));
            (out.add(4) as *mut i32).write_unaligned(_mm_cvtsi128_si32(_mm256_extracti128_si256::<1>(bytes)));
            bx += 1;
        }
    }
    let (least3, lo) = (&least3[bx * Blocks::SIDE..], &lo[bx.min(lo.len())..]);
    let rest = (bx * Blocks::TEXELS).min(texels.len());
    rows.texel_row(least3, lo, &mut texels[rest..], j);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::simd::Isa;

    /// The AVX2 block rows give the plain loops' ranges and texels, byte
    /// for byte: on depths with steps, plateaus, empty (infinite) patches
    /// and sizes that are not multiples of a block.
    #[test]
    fn block_rows_in_avx2_are_the_plain_ones() {
        let Some(avx2) = Isa::detect().avx2() else { return };
        let mut seed = 12345u32;
        let mut next = || {
            seed = seed.wrapping_mul(1664525).wrapping_add(1013904223);
            (seed >> 8) as f32 / (1u32 << 24) as f32
        };
        for size in [5usize, 37, 64, 301] {
            let stride = size + 2;
            let mut linear = vec![f32::INFINITY; stride * stride];
            for y in 0..size {
                for x in 0..size {
                    let d = match (x / 7 + y / 5) % 4 {
                        0 => f32::INFINITY,
                        1 => 3.0 + 0.01 * x as f32,
                        2 => 2.0 + next() * 0.05,
                        _ => 1.0 + next() * 4.0,
                    };
                    linear[(y + 1) * stride + x + 1] = d;
                }
            }
            for step in [4.0 / 16384.0, 1e-9, 0.0, 0.5] {
                let rows = BlockRows::new(&linear, size, step);
                let across = size.div_ceil(Blocks::SIDE);
                for by in 0..across {
                    let mut plain = (vec![0.0; across], vec![0.0; across], vec![0u8; across * Blocks::TEXELS]);
                    let mut fast = plain.clone();
                    let mut scratch = [vec![0.0; stride], vec![0.0; stride], vec![0.0; stride]];
                    let all = 0..across;
                    rows.fill(
                        by,
                        all.clone(),
                        (&mut plain.0, &mut plain.1),
                        &mut plain.2,
                        &mut scratch,
                        BlockRows::texel_row,
                    );
                    // (in two runs, as a depth pass may fill them: the same)
                    let half = across / 2;
                    for run in [0..half, half..across] {
                        fill_block_row(avx2, &rows, by, run, &mut fast.0, &mut fast.1, &mut fast.2, &mut scratch);
                    }
                    assert_eq!(plain, fast, "size {size}, step {step}, block row {by}");
                    assert!(plain.2.iter().any(|&q| q > 0) || step == 0.0 || size < 8, "size {size}, step {step}");
                }
            }
        }
    }
}
