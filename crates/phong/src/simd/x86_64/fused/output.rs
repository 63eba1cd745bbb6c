//! The fused pass's output merge: each group's colours to 8-bit RGB
//! ([`crate::colour::to_unorm8`]'s bytes), written into the row buffers a
//! pair of rows is shaded into, and the rows streamed to the framebuffer;
//! the clear colour where no triangle is.

use std::arch::x86_64::*;

use crate::pipeline::fragment::TileTarget;
use crate::pipeline::output::TileRows;
use crate::pipeline::setup::TILE;

/// [`crate::colour::to_unorm8`] of each channel, packed per lane
/// as r | g << 8 | b << 16.
///
/// # Safety
/// The CPU must support AVX2.
#[inline(always)]
pub(super) unsafe fn pack_rgb8(c: [__m256; 3]) -> __m256i {
    // SAFETY: AVX2 is this function's precondition; these intrinsics touch no memory.
    unsafe {
        let order = _mm256_setr_epi8(
            0, 4, 8, -1, 1, 5, 9, -1, 2, 6, 10, -1, 3, 7, 11, -1, 0, 4, 8, -1, 1, 5, 9, -1, 2, 6, 10, -1, 3, 7, 11, -1,
        );
        _mm256_shuffle_epi8(unorm8_bytes(c), order)
    }
}

/// [`crate::colour::to_unorm8`] of each channel, as bytes: each
/// half's four lanes' red, then green, then blue (and blue again).
///
/// The clamp to 1 is the packs' saturation: c·255/256 + 32768 is
/// 32768 + k/256 for the scalar code's k where c ≤ 1 (its bits
/// 0x4700_0000 + k), larger for any larger c (or infinity), so k saturated
/// to 255 is the scalar code's byte; max(c, 0) first takes NaN to 0.
///
/// # Safety
/// The CPU must support AVX2.
#[inline(always)]
unsafe fn unorm8_bytes(c: [__m256; 3]) -> __m256i {
    // SAFETY: AVX2 is this function's precondition; these intrinsics touch no memory.
    unsafe {
        let unorm = |v: __m256| {
            let v = _mm256_max_ps(v, _mm256_setzero_ps());
            let t = _mm256_add_ps(_mm256_mul_ps(v, _mm256_set1_ps(255.0 / 256.0)), _mm256_set1_ps(32768.0));
            _mm256_sub_epi32(_mm256_castps_si256(t), _mm256_set1_epi32(0x4700_0000))
        };
        // (signed saturation to 16 bits first: values of 2¹⁵ and more stay
        // positive for the unsigned saturation to bytes)
        let rg = _mm256_packs_epi32(unorm(c[0]), unorm(c[1]));
        let b = unorm(c[2]);
        _mm256_packus_epi16(rg, _mm256_packs_epi32(b, b))
    }
}

/// [`write`] of [`pack_rgb8`]`(c)`, with one byte shuffle instead of two.
///
/// # Safety
/// The CPU must support AVX2; `out` as [`store`]'s.
#[inline(always)]
pub(super) unsafe fn write_rgb8<const QUAD: bool>(c: [__m256; 3], out: (*mut u8, *mut u8)) {
    // SAFETY: AVX2 is this function's precondition; `out` is valid for the writes (precondition).
    unsafe {
        let squeeze = _mm256_setr_epi8(
            0, 4, 8, 1, 5, 9, 2, 6, 10, 3, 7, 11, -1, -1, -1, -1, 0, 4, 8, 1, 5, 9, 2, 6, 10, 3, 7, 11, -1, -1, -1, -1,
        );
        store::<QUAD>(_mm256_shuffle_epi8(unorm8_bytes(c), squeeze), out);
    }
}

/// The output merge of a group's eight packed pixels: with `QUAD`, the
/// four of its row to `out.0` and the four below to `out.1`, 12 bytes
/// each; else all eight, 24 bytes, to `out.0`.
///
/// # Safety
/// The CPU must support AVX2; `out` as [`store`]'s.
#[inline(always)]
pub(super) unsafe fn write<const QUAD: bool>(rgb: __m256i, out: (*mut u8, *mut u8)) {
    // SAFETY: AVX2 is this function's precondition; `out` is valid for the writes (precondition).
    unsafe {
        // each half's four pixels to its first twelve bytes
        let squeeze = _mm256_setr_epi8(
            0, 1, 2, 4, 5, 6, 8, 9, 10, 12, 13, 14, -1, -1, -1, -1, 0, 1, 2, 4, 5, 6, 8, 9, 10, 12, 13, 14, -1, -1, -1,
            -1,
        );
        store::<QUAD>(_mm256_shuffle_epi8(rgb, squeeze), out);
    }
}

/// Each half's first twelve bytes: with `QUAD`, the low half's to `out.0`
/// and the high half's to `out.1`, one 16-byte store each (the 4 bytes
/// after them are overwritten later or lie past the row); else both side
/// by side to `out.0`, 24 bytes in one 32-byte store (the 8 after them
/// likewise).
///
/// # Safety
/// The CPU must support AVX2; `out.0` valid for 32 bytes of writes, or
/// with `QUAD` `out.0` and `out.1` for 16.
#[inline(always)]
unsafe fn store<const QUAD: bool>(halves: __m256i, out: (*mut u8, *mut u8)) {
    // SAFETY: AVX2 is this function's precondition; `out` is valid for the writes (precondition).
    unsafe {
        if QUAD {
            _mm_storeu_si128(out.0 as *mut __m128i, _mm256_castsi256_si128(halves));
            _mm_storeu_si128(out.1 as *mut __m128i, _mm256_extracti128_si256::<1>(halves));
        } else {
            let packed = _mm256_permutevar8x32_epi32(halves, _mm256_setr_epi32(0, 1, 2, 4, 5, 6, 3, 7));
            _mm256_storeu_si256(out.0 as *mut __m256i, packed);
        }
    }
}

/// `rgb` where `covered` has a fragment, the clear colour elsewhere.
///
/// # Safety
/// The CPU must support AVX2.
#[inline(always)]
pub(super) unsafe fn with_background(rgb: __m256i, background: __m256i, covered: u32) -> __m256i {
    // SAFETY: AVX2 is this function's precondition; these intrinsics touch no memory.
    unsafe {
        let bit = _mm256_setr_epi32(1, 2, 4, 8, 16, 32, 64, 128);
        let hit = _mm256_cmpeq_epi32(_mm256_and_si256(_mm256_set1_epi32(covered as i32), bit), bit);
        _mm256_blendv_epi8(background, rgb, hit)
    }
}

/// Writes `clear` to every pixel of a tile no triangle touches: with
/// streaming stores, which do not read the framebuffer's memory into the
/// cache first (nothing will read it before the frame is done).
pub fn clear_tile(target: TileTarget, clear: [u8; 3], rows: &mut TileRows) {
    // the rows' pattern, and 16 bytes more for a store that starts late
    let mut pattern = [0u8; TILE * 3 + 16];
    for (i, byte) in pattern.iter_mut().enumerate() {
        *byte = clear[i % 3];
    }
    for y in 0..target.tile_h {
        stream_row(rows.row(y), &pattern);
    }
    // SAFETY: SSE2. The streamed stores are ordered before whatever the
    // thread does next (the frame's end, for the reader).
    unsafe { _mm_sfence() };
}

/// `row` = `bytes[..row.len()]` (`bytes` 16 longer), the 16-byte-aligned
/// part with streaming stores.
#[inline(always)]
pub(super) fn stream_row(row: &mut [u8], bytes: &[u8; TILE * 3 + 16]) {
    let n = row.len();
    let p = row.as_mut_ptr();
    // bytes before the first 16-byte boundary, the aligned middle, the rest
    let head = p.align_offset(16).min(n);
    let middle = (n - head) / 16 * 16;
    row[..head].copy_from_slice(&bytes[..head]);
    for o in (head..head + middle).step_by(16) {
        // SAFETY: p + o is 16-byte aligned and o + 16 ≤ n ≤ bytes.len();
        // SSE2 is part of x86-64.
        unsafe { _mm_stream_si128(p.add(o) as *mut __m128i, _mm_loadu_si128(bytes[o..].as_ptr() as *const __m128i)) };
    }
    row[head + middle..].copy_from_slice(&bytes[head + middle..n]);
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The packed bytes are `to_unorm8`'s for any float, the clamp to 1
    /// being the packs' saturation: NaN of either sign, infinities, values
    /// just above 1 and far above, negatives, subnormals.
    #[test]
    fn packed_bytes_are_the_scalar_conversion() {
        if crate::simd::Isa::detect().avx2().is_none() {
            eprintln!("skip: no AVX2 on this CPU: nothing to compare the scalar conversion with");
            return;
        }
        let mut values = vec![
            f32::NAN,
            -f32::NAN,
            f32::INFINITY,
            f32::NEG_INFINITY,
            1.0,
            1.0 + f32::EPSILON,
            1.002,
            1.01,
            2.0,
            255.0,
            65536.0,
            1e30,
            f32::MAX,
            0.0,
            -0.0,
            -1.0,
            -1e30,
            f32::MIN_POSITIVE / 2.0,
            0.5 / 255.0,
            1.5 / 255.0,
            254.5 / 255.0,
        ];
        values.extend((0..=2000).map(|i| i as f32 / 1700.0));
        for chunk in values.chunks(8) {
            let mut lanes = [0.25f32; 8];
            lanes[..chunk.len()].copy_from_slice(chunk);
            let mut rotated = lanes;
            rotated.rotate_left(3);
            let mut reversed = lanes;
            reversed.reverse();
            // SAFETY: AVX2 is present (checked above).
            let packed: [u32; 8] = unsafe { packed(lanes, rotated, reversed) };
            for i in 0..8 {
                let expected = [lanes[i], rotated[i], reversed[i]].map(crate::colour::to_unorm8);
                assert_eq!(packed[i].to_le_bytes(), [expected[0], expected[1], expected[2], 0], "{:?}", lanes[i]);
            }
        }
    }

    /// # Safety
    /// The CPU must support AVX2.
    #[target_feature(enable = "avx2")]
    unsafe fn packed(r: [f32; 8], g: [f32; 8], b: [f32; 8]) -> [u32; 8] {
        // SAFETY: AVX2 is this function's precondition (checked by the test); the loads and the store are of local arrays of eight lanes.
        unsafe {
            let c = [r, g, b].map(|c| _mm256_loadu_ps(c.as_ptr()));
            let mut out = [0u32; 8];
            _mm256_storeu_si256(out.as_mut_ptr() as *mut __m256i, pack_rgb8(c));
            out
        }
    }
}
