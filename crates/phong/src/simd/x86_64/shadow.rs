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
//! a shadow's edge, is the map read (PCF's nine, or the one texel). The same shares as
//! [`crate::pipeline::shadow::LightMap::lit_lanes`], so the same bits (a
//! test holds the fused pass to the general path).

use std::arch::x86_64::*;

use super::{Avx2, F8};
use crate::lighting::{Light, ShadowMode};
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
    // across² blocks (checked below: across·SIDE ≥ size).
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
            let log = _mm256_set1_epi32(Blocks::SIDE.trailing_zeros() as i32);
            let b = _mm256_add_epi32(
                _mm256_mullo_epi32(_mm256_srlv_epi32(row, log), _mm256_set1_epi32(blocks.across as i32)),
                _mm256_srlv_epi32(col, log),
            );
            let least = _mm256_mask_i32gather_ps::<4>(zero, blocks.least.as_ptr(), b, inside);
            let greatest = _mm256_mask_i32gather_ps::<4>(zero, blocks.greatest.as_ptr(), b, inside);
            let pass = _mm256_and_ps(_mm256_cmp_ps::<_CMP_LE_OQ>(threshold, least), inside);
            let fail = _mm256_and_ps(_mm256_cmp_ps::<_CMP_GT_OQ>(threshold, greatest), inside);
            settled = _mm256_and_ps(pass, one);
            left = _mm256_andnot_ps(_mm256_or_ps(pass, fail), inside);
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
