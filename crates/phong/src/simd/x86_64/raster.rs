//! The rasterizer, depth test and interpolation of [`crate::pipeline::raster`]
//! written with AVX2 intrinsics: the compiler's own vectorization of the
//! lane loops is poor here (it chooses masked stores, which are slow on
//! many CPUs). Same operations in the same order, so the same bits;
//! `tests/rasterizer.rs` compares the two.
use std::arch::x86_64::*;

use super::Avx2;

use crate::pipeline::bins::TileFaces;
use crate::pipeline::raster::*;
use crate::pipeline::setup::*;
use crate::simd::portable::{F8, LANES, M8};

/// The depth test of eight pixels at a time; in draw order (plain
/// GL_LESS) or not (`.2`: the back faces' pass).
struct Sink<'a>(&'a mut TileFragments, &'a mut HiddenTest<Avx2Max>, bool);

impl FragmentSink for Sink<'_> {
    #[inline(always)]
    fn fragment(&mut self, k: usize, id: u32, z: f32, l: [f32; 2]) {
        self.0.fragment(k, id, z, l);
    }

    #[inline(always)]
    fn hidden(&mut self, bx: i32, by: i32, least: f32) -> bool {
        // SAFETY: only built inside `rasterize_tile`, which runs with AVX2.
        unsafe { self.1.block_behind(self.0, (by * 8 + bx) as usize, least - DEPTH_SLACK) }
    }

    #[inline(always)]
    fn fragments(&mut self, k: usize, mask: M8, id: u32, z: F8, l1: F8, l2: F8) {
        // SAFETY: only built inside `resolve_tile`, which runs with AVX2.
        unsafe {
            let cover = _mm256_loadu_ps(mask.0.as_ptr() as *const f32);
            store8(
                self.0,
                k,
                cover,
                _mm256_set1_epi32(id as i32),
                _mm256_loadu_ps(z.0.as_ptr()),
                _mm256_loadu_ps(l1.0.as_ptr()),
                _mm256_loadu_ps(l2.0.as_ptr()),
                self.2,
            );
        }
    }
}

/// A whole-vector store that the compiler keeps as one: it would
/// otherwise turn load-blend-store into a masked store, several times
/// slower on AMD processors.
///
/// # Safety
/// The CPU must support AVX2; `p` valid for reading and writing eight floats.
#[inline(always)]
unsafe fn blend_store(p: *mut f32, value: __m256, keep: __m256) {
    // SAFETY: AVX2 is this function's precondition; `p` is valid for eight floats (precondition).
    unsafe {
        let old = _mm256_load_ps(p);
        std::ptr::write_volatile(p as *mut __m256, _mm256_blendv_ps(old, value, keep));
    }
}

/// GL_LESS on eight pixels from `k` (a multiple of 8), and the write of
/// those that pass; `any_order`: as
/// [`super::super::output::depth_test_in_any_order`], for fragments
/// that may come before others drawn earlier.
///
/// # Safety
/// The CPU must support AVX2; `k` a multiple of 8 with `k + 8 ≤ TILE²`.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
unsafe fn store8(
    out: &mut TileFragments,
    k: usize,
    cover: __m256,
    id: __m256i,
    z: __m256,
    l1: __m256,
    l2: __m256,
    any_order: bool,
) {
    // SAFETY: AVX2 is this function's precondition; k is a multiple of 8 and k + 8 ≤ TILE²: every access is to eight lanes of the tile's 32-byte aligned arrays at k.
    unsafe {
        assert!(k.is_multiple_of(LANES) && k + LANES <= TILE * TILE);
        let depth = out.depth.as_mut_ptr().add(k);
        let stored = _mm256_load_ps(depth);
        let mut nearer = _mm256_cmp_ps::<_CMP_LT_OQ>(z, stored);
        if out.depth_only {
            // (of equally near fragments, whichever wins leaves this depth)
            std::ptr::write_volatile(depth as *mut __m256, _mm256_blendv_ps(stored, z, _mm256_and_ps(cover, nearer)));
            return;
        }
        if any_order {
            // as near and drawn earlier (ids compared unsigned: both with
            // the sign bit flipped)
            let flip = _mm256_set1_epi32(i32::MIN);
            let stored_id = _mm256_load_si256(out.triangle.as_ptr().add(k) as *const __m256i);
            let earlier = _mm256_cmpgt_epi32(_mm256_xor_si256(stored_id, flip), _mm256_xor_si256(id, flip));
            let tie = _mm256_cmp_ps::<_CMP_EQ_OQ>(z, stored);
            nearer = _mm256_or_ps(nearer, _mm256_and_ps(tie, _mm256_castsi256_ps(earlier)));
        }
        let pass = _mm256_and_ps(cover, nearer);
        // (no early exit when nothing passes: that branch is unpredictable
        // and costs more than the four blends; but for the back faces,
        // which mostly lie behind the front faces, it is predictable)
        if any_order && _mm256_testz_ps(pass, pass) != 0 {
            return;
        }
        std::ptr::write_volatile(depth as *mut __m256, _mm256_blendv_ps(stored, z, pass));
        blend_store(out.triangle.as_mut_ptr().add(k) as *mut f32, _mm256_castsi256_ps(id), pass);
        blend_store(out.lambda1.as_mut_ptr().add(k), l1, pass);
        blend_store(out.lambda2.as_mut_ptr().add(k), l2, pass);
    }
}

/// [`crate::pipeline::raster::interpolate_tile`] with AVX2.
#[inline]
pub fn interpolate_tile(avx2: Avx2, triangles: &Triangles, f: &mut TileFragments) {
    // SAFETY: the token proves the CPU has AVX2.
    unsafe { interpolate_tile_avx2(avx2, triangles, f) }
}

/// [`crate::pipeline::raster::interpolate_tile`], eight pixels at a time: for each group,
/// once per distinct triangle among its fragments (mostly one or two),
/// a = base + λ1·d1 + λ2·d2 in all lanes, kept where it applies, then
/// each varying times w = 1/a₀, as `Interpolants::interpolate` does.
///
/// # Safety
/// The CPU must support AVX2.
#[target_feature(enable = "avx2")]
unsafe fn interpolate_tile_avx2(t: Avx2, triangles: &Triangles, f: &mut TileFragments) {
    // SAFETY: AVX2 is this function's precondition; every load and store is of eight lanes at k, a multiple of 8 below TILE², in the tile's 32-byte aligned arrays.
    unsafe {
        for k in (0..TILE * TILE).step_by(LANES) {
            let depth = _mm256_load_ps(f.depth.as_ptr().add(k));
            let mut left = _mm256_movemask_ps(_mm256_cmp_ps::<_CMP_LT_OQ>(depth, _mm256_set1_ps(1.0)));
            if left == 0 {
                continue;
            }
            let ids = _mm256_load_si256(f.triangle.as_ptr().add(k) as *const __m256i);
            let l1 = _mm256_load_ps(f.lambda1.as_ptr().add(k));
            let l2 = _mm256_load_ps(f.lambda2.as_ptr().add(k));
            let mut a = [_mm256_set1_ps(1.0); 9];
            let mut draw = _mm256_setzero_ps();
            // w, or 1 in the lanes of flat normals (kept as they are)
            let mut normal_w = _mm256_setzero_ps();
            while left != 0 {
                let id = f.triangle[k + left.trailing_zeros() as usize];
                let mine = _mm256_castsi256_ps(_mm256_cmpeq_epi32(ids, _mm256_set1_epi32(id as i32)));
                left &= !_mm256_movemask_ps(mine);
                let tri = triangles.interpolants(id);
                let [base, d1, d2] = &tri.attrs;
                for j in 0..9 {
                    let (a0, d1, d2) = (_mm256_set1_ps(base[j]), _mm256_set1_ps(d1[j]), _mm256_set1_ps(d2[j]));
                    let v = plane_at(t.f8(a0), t.f8(d1), t.f8(d2), t.f8(l1), t.f8(l2)).0;
                    a[j] = _mm256_blendv_ps(a[j], v, mine);
                }
                let id_bits = fragment_draw(tri.draw) as i32;
                draw = _mm256_blendv_ps(draw, _mm256_castsi256_ps(_mm256_set1_epi32(id_bits)), mine);
                if tri.flat_normal() {
                    normal_w = _mm256_or_ps(normal_w, mine);
                }
            }
            let w = _mm256_div_ps(_mm256_set1_ps(1.0), a[0]);
            let normal_w = _mm256_blendv_ps(w, _mm256_set1_ps(1.0), normal_w);
            if f.want_w {
                _mm256_store_ps(f.w.as_mut_ptr().add(k), w);
            }
            _mm256_store_ps(f.draw.as_mut_ptr().add(k) as *mut f32, draw);
            for j in 0..VARYINGS {
                let w = if j < 3 { normal_w } else { w };
                _mm256_store_ps(f.varyings[j].as_mut_ptr().add(k), _mm256_mul_ps(a[j + 1], w));
            }
        }
    }
}

/// The block maximum of [`HiddenTest`] in AVX2.
struct Avx2Max;

impl BlockMax for Avx2Max {
    #[inline(always)]
    unsafe fn block_max(depth: &[f32; TILE * TILE], k: usize) -> f32 {
        // SAFETY: AVX2 is this function's precondition; the block's rows
        // of eight depths from k lie in `depth`, 32-byte aligned.
        unsafe {
            let mut m = _mm256_load_ps(depth.as_ptr().add(k));
            for row in 1..BLOCK as usize {
                m = _mm256_max_ps(m, _mm256_load_ps(depth.as_ptr().add(k + row * TILE)));
            }
            let m = _mm_max_ps(_mm256_castps256_ps128(m), _mm256_extractf128_ps::<1>(m));
            let m = _mm_max_ps(m, _mm_movehl_ps(m, m));
            let m = _mm_max_ss(m, _mm_shuffle_ps::<1>(m, m));
            _mm_cvtss_f32(m)
        }
    }
}

/// How many triangles ahead the rasterizer asks for a triangle's data:
/// far enough for memory to answer before it is needed (for the back
/// faces, how many of those not found hidden are found ahead).
const PREFETCH_AHEAD: usize = 8;

/// [`crate::pipeline::raster::rasterize_tile`] on a CPU with AVX2.
///
#[inline]
pub fn rasterize_tile(avx2: Avx2, triangles: &Triangles, ids: TileFaces, ox: i32, oy: i32, out: &mut TileFragments) {
    // SAFETY: the token proves the CPU has AVX2.
    unsafe { rasterize_tile_avx2(avx2, triangles, ids, ox, oy, out) }
}

/// # Safety
/// The CPU must support AVX2.
#[target_feature(enable = "avx2")]
unsafe fn rasterize_tile_avx2(
    avx2: Avx2,
    triangles: &Triangles,
    ids: TileFaces,
    ox: i32,
    oy: i32,
    out: &mut TileFragments,
) {
    // SAFETY: AVX2 is this function's precondition (rasterize_faces's too).
    unsafe {
        out.begin_tile();
        let mut hidden = HiddenTest::new();
        // the front faces, then the back faces (see super::rasterize_tile)
        rasterize_faces(avx2, triangles, ids.front, ox, oy, out, &mut hidden);
        if !ids.back.is_empty() {
            rasterize_faces(avx2, triangles, ids.back, ox, oy, out, &mut hidden);
        }
    }
}

/// [`crate::pipeline::raster::rasterize_tile`]'s front faces, or its back
/// faces (each found hidden, where it is, before its data is read; those
/// that are not, found ahead and their data asked for: [`Ahead`]).
///
/// # Safety
/// The CPU must support AVX2.
#[target_feature(enable = "avx2")]
unsafe fn rasterize_faces<F: Listed>(
    avx2: Avx2,
    triangles: &Triangles,
    faces: &[F],
    ox: i32,
    oy: i32,
    out: &mut TileFragments,
    hidden: &mut HiddenTest<Avx2Max>,
) {
    // SAFETY: AVX2 is this function's precondition; every access is through store8 and block_behind at indices within the tile (rows and blocks clipped to it).
    unsafe {
        let any_order = F::BACK;
        let tile = [ox, oy, ox + TILE as i32 - 1, oy + TILE as i32 - 1];
        let clip = |b: [i32; 4]| [b[0].max(tile[0]), b[1].max(tile[1]), b[2].min(tile[2]), b[3].min(tile[3])];
        let blocks_of =
            |r: [i32; 4]| [(r[0] - ox) / BLOCK, (r[1] - oy) / BLOCK, (r[2] - ox) / BLOCK, (r[3] - oy) / BLOCK];
        let prefetch = |id: u32| {
            for line in triangles.lines(id) {
                _mm_prefetch::<_MM_HINT_T0>(line as *const i8);
            }
        };
        let (mut next, mut ahead) = (0, Ahead::<PREFETCH_AHEAD>::new());
        loop {
            let id = if F::BACK {
                // back faces: most are hidden, found so from the list;
                // those that are not, found ahead and their data asked for
                while !ahead.is_full() && next < faces.len() {
                    let face = faces[next];
                    next += 1;
                    if let Some((b, least)) = face.hidden_key() {
                        let r = clip(b);
                        if r[0] > r[2] || r[1] > r[3] || hidden.behind(out, blocks_of(r), least) {
                            continue;
                        }
                    }
                    prefetch(face.id());
                    ahead.push(face.id());
                }
                match ahead.pop() {
                    Some(id) => id,
                    None => break,
                }
            } else {
                let Some(&face) = faces.get(next) else { break };
                // a triangle's data is rarely in cache yet (and what
                // interpolation will read of it)
                if let Some(&later) = faces.get(next + PREFETCH_AHEAD) {
                    prefetch(later.id());
                }
                next += 1;
                face.id()
            };
            let t = triangles.coverage(id);
            let r = clip(t.bbox());
            if r[0] > r[2] || r[1] > r[3] {
                continue;
            }
            let blocks = blocks_of(r);
            if !t.small {
                large_triangle(t, id, r, ox, oy, &mut Sink(out, hidden, any_order));
                hidden.written(blocks);
                continue;
            }
            if !F::BACK && hidden.behind(out, blocks, t.least_depth()) {
                continue;
            }
            hidden.written(blocks);
            let gx0 = ox + (r[0] - ox) / LANES as i32 * LANES as i32;
            let e = t.edges_at(gx0, r[1]);
            let ramp = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
            let lanes = |k: usize| {
                let sx = t.a[k] * ONE as i32;
                _mm256_add_epi32(_mm256_set1_epi32(e[k] as i32), _mm256_mullo_epi32(ramp, _mm256_set1_epi32(sx)))
            };
            let (mut row0, mut row1, mut row2) = (lanes(0), lanes(1), lanes(2));
            let gs = t.a.map(|a| _mm256_set1_epi32(a * ONE as i32 * LANES as i32));
            let rs = t.b.map(|b| _mm256_set1_epi32(b * ONE as i32));
            let inv_area = _mm256_set1_ps(t.inv_area);
            let z = t.z.map(|z| _mm256_set1_ps(z));
            let idv = _mm256_set1_epi32(id as i32);
            let zero = _mm256_setzero_si256();
            let all = _mm256_cmpeq_epi32(zero, zero);
            let groups = (r[2] - gx0) as usize / LANES + 1;
            let group = |g0: __m256i, g1: __m256i, g2: __m256i, k: usize, out: &mut TileFragments| {
                let negative = _mm256_cmpgt_epi32(zero, _mm256_or_si256(_mm256_or_si256(g0, g1), g2));
                let cover = _mm256_castsi256_ps(_mm256_xor_si256(negative, all));
                let l1 = _mm256_mul_ps(_mm256_cvtepi32_ps(g1), inv_area);
                let l2 = _mm256_mul_ps(_mm256_cvtepi32_ps(g2), inv_area);
                let depth = plane_at(avx2.f8(z[0]), avx2.f8(z[1]), avx2.f8(z[2]), avx2.f8(l1), avx2.f8(l2)).0;
                store8(out, k, cover, idv, depth, l1, l2, any_order);
            };
            let k0 = (r[1] - oy) as usize * TILE + (gx0 - ox) as usize;
            if groups == 1 {
                // one group wide (most small triangles): down the column,
                // without a loop across it
                for y in 0..(r[3] - r[1] + 1) as usize {
                    group(row0, row1, row2, k0 + y * TILE, out);
                    row0 = _mm256_add_epi32(row0, rs[0]);
                    row1 = _mm256_add_epi32(row1, rs[1]);
                    row2 = _mm256_add_epi32(row2, rs[2]);
                }
                continue;
            }
            for y in 0..(r[3] - r[1] + 1) as usize {
                let (mut g0, mut g1, mut g2) = (row0, row1, row2);
                for gi in 0..groups {
                    // (a wider triangle's row misses some of its groups:
                    // those with no pixel inside are left out)
                    let outside = _mm256_or_si256(_mm256_or_si256(g0, g1), g2);
                    if _mm256_movemask_ps(_mm256_castsi256_ps(outside)) != 0xff {
                        group(g0, g1, g2, k0 + y * TILE + gi * LANES, out);
                    }
                    g0 = _mm256_add_epi32(g0, gs[0]);
                    g1 = _mm256_add_epi32(g1, gs[1]);
                    g2 = _mm256_add_epi32(g2, gs[2]);
                }
                row0 = _mm256_add_epi32(row0, rs[0]);
                row1 = _mm256_add_epi32(row1, rs[1]);
                row2 = _mm256_add_epi32(row2, rs[2]);
            }
        }
    }
}
