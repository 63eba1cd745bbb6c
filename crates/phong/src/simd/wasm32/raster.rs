//! The rasterizer, depth test and interpolation of [`crate::pipeline::raster`]
//! in SIMD128, as [`crate::simd::x86_64`]'s `raster` does them in AVX2:
//! eight pixels of a row at a time (two 4-lane halves; a small triangle's
//! four at a time over the fours its box touches), the depth test as
//! whole-vector selects and stores (the portable sink tests pixel by
//! pixel: WebAssembly has no masked store for the compiler to use), the
//! front faces in draw order, then the back faces, of which most are
//! found hidden a block at a time. The same operations in the same order,
//! so the same bits (`tests/rasterizer.rs` compares them with the
//! portable code).

use core::arch::wasm32::*;

use super::Simd128;

use crate::pipeline::bins::TileFaces;
use crate::pipeline::raster::*;
use crate::pipeline::setup::*;
use crate::simd::portable::{F8, M8};

/// The depth test of eight pixels at a time; how it writes (`.2`: in draw
/// order, plain GL_LESS, or not: the back faces' pass), found once per
/// triangle.
struct Sink<'a>(&'a mut TileFragments, &'a mut HiddenTest<Simd128Max>, Store);

impl FragmentSink for Sink<'_> {
    #[inline(always)]
    fn fragment(&mut self, k: usize, id: u32, z: f32, l: [f32; 2]) {
        self.0.fragment(k, id, z, l);
    }

    #[inline(always)]
    fn hidden(&mut self, bx: i32, by: i32, least: f32) -> bool {
        // SAFETY: SIMD128 is compiled in; the block is the tile's.
        unsafe { self.1.block_behind(self.0, (by * 8 + bx) as usize, least - DEPTH_SLACK) }
    }

    #[inline(always)]
    fn fragments(&mut self, k: usize, mask: M8, id: u32, z: F8, l1: F8, l2: F8) {
        let cover = mask.0.as_ptr() as *const f32;
        let id = u32x4_splat(id);
        for h in [0, 4] {
            // SAFETY: each array holds eight lanes; h + 4 ≤ 8.
            let (c, z, l1, l2) = unsafe {
                (
                    v128_load(cover.add(h) as *const v128),
                    v128_load(z.0.as_ptr().add(h) as *const v128),
                    v128_load(l1.0.as_ptr().add(h) as *const v128),
                    v128_load(l2.0.as_ptr().add(h) as *const v128),
                )
            };
            store4(self.0, k + h, c, id, z, l1, l2, self.2);
        }
    }
}

/// How [`store4`] writes: the tile's `depth_only`, read once per
/// triangle (the stores through the tile's pointers could be to it, as
/// far as the compiler knows, so it was read again at every four), and
/// whether fragments may come before others drawn earlier.
#[derive(Clone, Copy)]
struct Store {
    depth_only: bool,
    any_order: bool,
}

/// GL_LESS on four pixels from `k` (a multiple of 4), and the write of
/// those that pass; `how.any_order`: as
/// [`crate::pipeline::output::depth_test_in_any_order`], for fragments
/// that may come before others drawn earlier.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn store4(out: &mut TileFragments, k: usize, cover: v128, id: v128, z: v128, l1: v128, l2: v128, how: Store) {
    assert!(k.is_multiple_of(4) && k + 4 <= TILE * TILE);
    // SAFETY: k + 4 ≤ TILE² (checked above): four lanes of each tile array.
    unsafe {
        let depth = out.depth.as_mut_ptr().add(k) as *mut v128;
        let stored = v128_load(depth);
        let mut nearer = f32x4_lt(z, stored);
        if how.depth_only {
            // (of equally near fragments, whichever wins leaves this depth)
            v128_store(depth, v128_bitselect(z, stored, v128_and(cover, nearer)));
            return;
        }
        let triangle = out.triangle.as_mut_ptr().add(k) as *mut v128;
        let stored_id = v128_load(triangle);
        if how.any_order {
            // as near and drawn earlier
            let earlier = u32x4_gt(stored_id, id);
            nearer = v128_or(nearer, v128_and(f32x4_eq(z, stored), earlier));
        }
        let pass = v128_and(cover, nearer);
        // (a bitmask: V8 compiles any_true to four instructions)
        if i32x4_bitmask(pass) == 0 {
            return;
        }
        v128_store(depth, v128_bitselect(z, stored, pass));
        v128_store(triangle, v128_bitselect(id, stored_id, pass));
        let lambda1 = out.lambda1.as_mut_ptr().add(k) as *mut v128;
        v128_store(lambda1, v128_bitselect(l1, v128_load(lambda1), pass));
        let lambda2 = out.lambda2.as_mut_ptr().add(k) as *mut v128;
        v128_store(lambda2, v128_bitselect(l2, v128_load(lambda2), pass));
    }
}

/// a₀ + λ₁·d₁ + λ₂·d₂ in four lanes: [`plane_at`]'s operations.
#[inline(always)]
fn plane4(a0: v128, d1: v128, d2: v128, l1: v128, l2: v128) -> v128 {
    f32x4_add(f32x4_add(a0, f32x4_mul(l1, d1)), f32x4_mul(l2, d2))
}

/// [`crate::pipeline::raster::interpolate_tile`] in SIMD128.
pub fn interpolate_tile(_: Simd128, triangles: &Triangles, f: &mut TileFragments) {
    for k in (0..TILE * TILE).step_by(4) {
        // SAFETY: k is a multiple of 4 below TILE²: four lanes of each tile array.
        unsafe {
            let depth = v128_load(f.depth.as_ptr().add(k) as *const v128);
            let mut left = i32x4_bitmask(f32x4_lt(depth, f32x4_splat(1.0))) as u32;
            if left == 0 {
                continue;
            }
            let ids = v128_load(f.triangle.as_ptr().add(k) as *const v128);
            let l1 = v128_load(f.lambda1.as_ptr().add(k) as *const v128);
            let l2 = v128_load(f.lambda2.as_ptr().add(k) as *const v128);
            let mut a = [f32x4_splat(1.0); 9];
            let mut draw = u32x4_splat(0);
            // w, or 1 in the lanes of flat normals (kept as they are)
            let mut normal_w = u32x4_splat(0);
            while left != 0 {
                let id = f.triangle[k + left.trailing_zeros() as usize];
                let mine = i32x4_eq(ids, u32x4_splat(id));
                left &= !(i32x4_bitmask(mine) as u32);
                let tri = triangles.interpolants(id);
                let [base, d1, d2] = &tri.attrs;
                for j in 0..9 {
                    let v = plane4(f32x4_splat(base[j]), f32x4_splat(d1[j]), f32x4_splat(d2[j]), l1, l2);
                    a[j] = v128_bitselect(v, a[j], mine);
                }
                draw = v128_bitselect(u32x4_splat(fragment_draw(tri.draw)), draw, mine);
                if tri.flat_normal() {
                    normal_w = v128_or(normal_w, mine);
                }
            }
            let w = f32x4_div(f32x4_splat(1.0), a[0]);
            let normal_w = v128_bitselect(f32x4_splat(1.0), w, normal_w);
            if f.want_w {
                v128_store(f.w.as_mut_ptr().add(k) as *mut v128, w);
            }
            v128_store(f.draw.as_mut_ptr().add(k) as *mut v128, draw);
            for j in 0..VARYINGS {
                let w = if j < 3 { normal_w } else { w };
                v128_store(f.varyings[j].as_mut_ptr().add(k) as *mut v128, f32x4_mul(a[j + 1], w));
            }
        }
    }
}

/// The block maximum of [`HiddenTest`] in SIMD128.
struct Simd128Max;

impl BlockMax for Simd128Max {
    #[inline(always)]
    unsafe fn block_max(depth: &[f32; TILE * TILE], k: usize) -> f32 {
        let rows = &depth[k..k + (BLOCK as usize - 1) * TILE + 8];
        let mut m = f32x4_splat(0.0);
        for row in 0..BLOCK as usize {
            // SAFETY: rows holds the block's eight rows of eight depths.
            unsafe {
                let p = rows.as_ptr().add(row * TILE);
                m = f32x4_pmax(m, v128_load(p as *const v128));
                m = f32x4_pmax(m, v128_load(p.add(4) as *const v128));
            }
        }
        let lanes = [f32x4_extract_lane::<0>(m), f32x4_extract_lane::<1>(m), f32x4_extract_lane::<2>(m)];
        // (a compare: f32::max is a library call on wasm32)
        lanes.into_iter().fold(f32x4_extract_lane::<3>(m), |a, b| if a > b { a } else { b })
    }
}

/// [`crate::pipeline::raster::rasterize_tile`] in SIMD128.
pub fn rasterize_tile(_: Simd128, triangles: &Triangles, ids: TileFaces, ox: i32, oy: i32, out: &mut TileFragments) {
    out.begin_tile();
    let mut hidden = HiddenTest::new();
    // the front faces, then the back faces (see the portable rasterize_tile)
    rasterize_faces(triangles, ids.front, ox, oy, out, &mut hidden);
    if !ids.back.is_empty() {
        rasterize_faces(triangles, ids.back, ox, oy, out, &mut hidden);
    }
}

/// How many triangles the rasterizer reads ahead at once, and how far
/// ahead: every eighth front face, the next eight's data; of the back
/// faces not found hidden from their entries, eight found together.
const READ_AHEAD: usize = 8;

/// Reads a byte of each cache line of triangle `id`'s coverage and
/// interpolants ([`Triangles::lines`]), so that they are on their way into
/// the cache before the rasterizer and the fused pass need them.
/// WebAssembly has no prefetch instruction, and a plain load holds up the
/// processor's retirement until it is answered: loads issued one by one
/// wait one by one, the lines of eight triangles asked for together are
/// awaited once.
#[inline(always)]
fn read_ahead(triangles: &Triangles, id: u32) {
    for line in triangles.lines(id) {
        // SAFETY: each address is within a live record (Triangles::lines);
        // volatile, so that the loads stay.
        unsafe { std::ptr::read_volatile(line) };
    }
}

/// The front faces, or the back faces (each found hidden, where it is,
/// from its entry, before its data is read: only those that are not are
/// read ahead, [`Ahead`]).
fn rasterize_faces<F: Listed>(
    triangles: &Triangles,
    faces: &[F],
    ox: i32,
    oy: i32,
    out: &mut TileFragments,
    hidden: &mut HiddenTest<Simd128Max>,
) {
    let tile = [ox, oy, ox + TILE as i32 - 1, oy + TILE as i32 - 1];
    let clip = |b: [i32; 4]| [b[0].max(tile[0]), b[1].max(tile[1]), b[2].min(tile[2]), b[3].min(tile[3])];
    let blocks_of = |r: [i32; 4]| [(r[0] - ox) / BLOCK, (r[1] - oy) / BLOCK, (r[2] - ox) / BLOCK, (r[3] - oy) / BLOCK];
    let (mut next, mut ahead) = (0, Ahead::<READ_AHEAD>::new());
    loop {
        let id = if F::BACK {
            // back faces: most are hidden, found so from the list; when
            // none waits, the next few that are not, then their data read
            // together (loads side by side, awaited once)
            if ahead.is_empty() {
                while !ahead.is_full() && next < faces.len() {
                    let face = faces[next];
                    next += 1;
                    if let Some((b, least)) = face.hidden_key() {
                        let r = clip(b);
                        // SAFETY: SIMD128 is compiled in; the blocks are the tile's.
                        if r[0] > r[2] || r[1] > r[3] || unsafe { hidden.behind(out, blocks_of(r), least) } {
                            continue;
                        }
                    }
                    ahead.push(face.id());
                }
                for id in ahead.waiting() {
                    read_ahead(triangles, id);
                }
            }
            match ahead.pop() {
                Some(id) => id,
                None => break,
            }
        } else {
            let Some(&face) = faces.get(next) else { break };
            if next.is_multiple_of(READ_AHEAD) {
                for &later in faces.get(next + READ_AHEAD..).unwrap_or(&[]).iter().take(READ_AHEAD) {
                    read_ahead(triangles, later.id());
                }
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
            let how = Store { depth_only: out.depth_only, any_order: F::BACK };
            large_triangle(t, id, r, ox, oy, &mut Sink(out, hidden, how));
            hidden.written(blocks);
            continue;
        }
        // SAFETY: SIMD128 is compiled in; blocks are the tile's.
        if !F::BACK && unsafe { hidden.behind(out, blocks, t.least_depth()) } {
            continue;
        }
        hidden.written(blocks);
        small_triangle(t, id, r, ox, oy, out, F::BACK);
    }
}

/// A small triangle (edge functions in 32 bits), four pixels of a row at
/// a time over the fours its box `r` touches: the halves of the portable
/// `small_triangle`'s groups of eight, in the same order, less those
/// outside the box (which cover nothing), so a triangle a few pixels wide
/// costs one or two fours a row rather than two to four.
#[inline(always)]
fn small_triangle(t: &Coverage, id: u32, r: [i32; 4], ox: i32, oy: i32, out: &mut TileFragments, any_order: bool) {
    let gx0 = ox + (r[0] - ox) / 4 * 4;
    let e = t.edges_at(gx0, r[1]);
    // each edge's values at the first four pixels of the row; each next
    // four are `four_step` on (the same bits as the eight-lane groups'
    // two halves, with three vectors kept rather than six)
    let ramp = i32x4(0, 1, 2, 3);
    let mut row =
        [0, 1, 2].map(|k| i32x4_add(i32x4_splat(e[k] as i32), i32x4_mul(ramp, i32x4_splat(t.a[k] * ONE as i32))));
    let four_step = t.a.map(|a| i32x4_splat(a * ONE as i32 * 4));
    let row_step = t.b.map(|b| i32x4_splat(b * ONE as i32));
    let inv_area = f32x4_splat(t.inv_area);
    let z = t.z.map(|z| f32x4_splat(z));
    let idv = u32x4_splat(id);
    // the fours the box touches
    let fours = (r[2] - gx0) as usize / 4 + 1;
    let zero = i32x4_splat(0);
    let how = Store { depth_only: out.depth_only, any_order };
    for y in 0..(r[3] - r[1] + 1) as usize {
        let mut g = row;
        let k0 = (r[1] - oy) as usize * TILE + y * TILE + (gx0 - ox) as usize;
        for h in 0..fours {
            let outside = i32x4_lt(v128_or(v128_or(g[0], g[1]), g[2]), zero);
            // (four pixels with none inside are left out)
            // (a bitmask: V8 compiles all_true to six instructions)
            if i32x4_bitmask(outside) != 0xf {
                let l1 = f32x4_mul(f32x4_convert_i32x4(g[1]), inv_area);
                let l2 = f32x4_mul(f32x4_convert_i32x4(g[2]), inv_area);
                let depth = plane4(z[0], z[1], z[2], l1, l2);
                store4(out, k0 + 4 * h, v128_not(outside), idv, depth, l1, l2, how);
            }
            for k in 0..3 {
                g[k] = i32x4_add(g[k], four_step[k]);
            }
        }
        for k in 0..3 {
            row[k] = i32x4_add(row[k], row_step[k]);
        }
    }
}
