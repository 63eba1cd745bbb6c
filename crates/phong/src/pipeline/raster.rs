#![allow(clippy::needless_range_loop)] // lane loops
//! Rasterizer: the coverage and depth of every pixel of a tile.
//!
//! Within a tile, pixels are tested eight of a row at a time: a small
//! triangle's edge functions ([`super::setup`]) fit 32-bit lanes inside
//! its bounding box; a large triangle is first walked in 8×8 blocks,
//! skipped when wholly outside an edge and taken without edge tests when
//! wholly inside.
//!
//! **Depth first.** The first pass over a tile keeps, per pixel, only the
//! depth, triangle and λ of the nearest fragment ([`TileFragments`]); the
//! second interpolates the varyings of those that won, once per pixel.
//! The SIMD rasterizer also keeps, per 8×8 block, a bound on the depths
//! stored there, and leaves out a small triangle (or a large one's block)
//! whose nearest point lies at or behind it: none of its fragments could
//! pass GL_LESS, so the result is the same (the back faces of a closed
//! mesh drawn after its front faces, and whatever else is hidden). A
//! tile's front faces go first and its back faces after them, wherever
//! they come in the mesh, with a depth test that gives draw order's
//! result in any order: the least (depth, triangle id) wins.

use super::bins::{BackFace, TileFaces};
use super::setup::*;
use crate::simd::portable::{F, F8, I8, LANES, M8};
use crate::simd::{Isa, Real};

/// Where the rasterizer delivers covered pixels.
pub trait FragmentSink {
    /// One covered pixel: `k` its index in the tile (row-major, `TILE`
    /// wide), `id` the triangle, `z` its window depth, `l` = (λ_1, λ_2).
    fn fragment(&mut self, k: usize, id: u32, z: f32, l: [f32; 2]);

    /// Called once before a tile's triangles are rasterized into the sink.
    #[inline(always)]
    fn begin_tile(&mut self) {}

    /// Whether the tile's 8×8 block (`bx`, `by`) (in blocks from the
    /// tile's corner) already holds only depths at or nearer than `least`,
    /// so that a triangle no nearer there need not be rasterized in it.
    #[inline(always)]
    fn hidden(&mut self, _bx: i32, _by: i32, _least: f32) -> bool {
        false
    }

    /// Eight horizontally adjacent pixels from `k`, those in `mask` covered.
    #[inline(always)]
    fn fragments(&mut self, k: usize, mask: M8, id: u32, z: F8, l1: F8, l2: F8) {
        for i in 0..LANES {
            if mask.on(i) {
                self.fragment(k + i, id, z.0[i], [l1.0[i], l2.0[i]]);
            }
        }
    }
}

/// Rasterizes the triangles `ids` over the tile whose top-left pixel is
/// (`ox`, `oy`), handing every covered pixel to `sink`.
///
/// The front faces go first, then the back faces (binned apart: see
/// [`super::bins`]), each in draw order: of a closed mesh, the back faces
/// lie behind the front faces, and, with the front faces' depths stored,
/// most are found hidden a block at a time ([`FragmentSink::hidden`]) and
/// never rasterized. The sink's depth test then takes fragments in any
/// order ([`super::output::depth_test_in_any_order`]), so the pixels are
/// those of GL's draw order, ties included.
#[inline(always)]
pub fn rasterize_tile<S: FragmentSink>(triangles: &Triangles, ids: TileFaces, ox: i32, oy: i32, sink: &mut S) {
    sink.begin_tile();
    for id in ids.front.iter().copied().chain(ids.back_ids()) {
        rasterize_triangle(triangles, id, ox, oy, sink);
    }
}

/// One triangle of [`rasterize_tile`].
#[inline(always)]
pub(crate) fn rasterize_triangle<S: FragmentSink>(triangles: &Triangles, id: u32, ox: i32, oy: i32, sink: &mut S) {
    let tile = [ox, oy, ox + TILE as i32 - 1, oy + TILE as i32 - 1];
    let t = triangles.coverage(id);
    let b = t.bbox();
    let r = [b[0].max(tile[0]), b[1].max(tile[1]), b[2].min(tile[2]), b[3].min(tile[3])];
    if r[0] > r[2] || r[1] > r[3] {
        return;
    }
    if t.small {
        small_triangle(t, id, r, ox, oy, sink);
    } else {
        large_triangle(t, id, r, ox, oy, sink);
    }
}

/// A small triangle, eight pixels of a row at a time in 32-bit lanes, over
/// the column groups of the tile that its box `r` touches.
#[inline(always)]
pub(crate) fn small_triangle<S: FragmentSink>(t: &Coverage, id: u32, r: [i32; 4], ox: i32, oy: i32, sink: &mut S) {
    let gx0 = ox + (r[0] - ox) / LANES as i32 * LANES as i32;
    // edge values at the first group's first pixel, and their steps
    let e = t.edges_at(gx0, r[1]);
    let sx = t.a.map(|a| a * ONE as i32);
    let sy = t.b.map(|b| b * ONE as i32);
    let mut row: [I8; 3] = std::array::from_fn(|k| I8::splat(e[k] as i32).plus(I8::ramp(sx[k])));
    let group_step: [I8; 3] = std::array::from_fn(|k| I8::splat(sx[k] * LANES as i32));
    let row_step: [I8; 3] = std::array::from_fn(|k| I8::splat(sy[k]));
    let inv_area = F8::splat(t.inv_area);
    let z = t.z.map(F8::splat);
    let groups = (r[2] - gx0) as usize / LANES + 1;
    for y in r[1]..=r[3] {
        let mut g = row;
        let k0 = (y - oy) as usize * TILE + (gx0 - ox) as usize;
        for gi in 0..groups {
            let mask = g[0].bits_or(g[1]).bits_or(g[2]).non_negative();
            if mask.any() {
                let (l1, l2) = (g[1].to_f32() * inv_area, g[2].to_f32() * inv_area);
                let depth = plane_at(z[0], z[1], z[2], l1, l2);
                sink.fragments(k0 + gi * LANES, mask, id, depth, l1, l2);
            }
            for k in 0..3 {
                g[k] = g[k].plus(group_step[k]);
            }
        }
        for k in 0..3 {
            row[k] = row[k].plus(row_step[k]);
        }
    }
}

/// A large triangle, in 8×8 blocks aligned to the tile: blocks wholly
/// outside an edge are skipped, blocks wholly inside take no edge test, and
/// the blocks an edge crosses are tested eight pixels at a time (pixel by
/// pixel in 64 bits where the edge functions are too large for 32-bit
/// lanes). Blocks are cut to the triangle's box by a column mask.
#[inline(always)]
pub(crate) fn large_triangle<S: FragmentSink>(t: &Coverage, id: u32, r: [i32; 4], ox: i32, oy: i32, sink: &mut S) {
    let bx0 = ox + (r[0] - ox) / BLOCK * BLOCK;
    let by0 = oy + (r[1] - oy) / BLOCK * BLOCK;
    // edges then fit 32-bit lanes over any block they cross
    // (each edge alone: only the edges crossing a block are tested there)
    let small_coefficients = (0..3).all(|k| t.a[k].unsigned_abs() + t.b[k].unsigned_abs() < 1 << 19);
    // how far each edge function rises and falls over a block from its
    // top-left pixel: whole blocks are tested at their corners by adding
    // these, and a block cut by the box is tested as the whole block (a
    // conservative answer; the lanes then test its pixels)
    let reach = |k: usize, f: fn(i64, i64) -> i64| {
        f(t.a[k] as i64 * (BLOCK as i64 - 1) * ONE, 0) + f(t.b[k] as i64 * (BLOCK as i64 - 1) * ONE, 0)
    };
    let rise: [i64; 3] = std::array::from_fn(|k| reach(k, i64::max));
    let fall: [i64; 3] = std::array::from_fn(|k| reach(k, i64::min));
    let step: [i64; 3] = std::array::from_fn(|k| t.a[k] as i64 * BLOCK as i64 * ONE);
    // the whole rectangle outside one edge (a long thin triangle's box
    // covers many tiles it misses): nothing to do
    let e = t.edges_at(r[0], r[1]);
    let (w, h) = ((r[2] - r[0]) as i64 * ONE, (r[3] - r[1]) as i64 * ONE);
    if (0..3).any(|k| e[k] + (t.a[k] as i64 * w).max(0) + (t.b[k] as i64 * h).max(0) < 0) {
        return;
    }
    // the least depth over a block, from its top-left pixel's: the plane's
    // fall over the block (z = z0 + λ1·dz1 + λ2·dz2, λ_i = E_i / area)
    let [[l1x, l1y], [l2x, l2y]] = t.barycentric_steps();
    let (zx, zy) = (t.z[1] * l1x + t.z[2] * l2x, t.z[1] * l1y + t.z[2] * l2y);
    // (Real::min, a compare: f32::min is a library call on wasm32)
    let z_fall = Real::min(zx * (BLOCK - 1) as f32, 0.0) + Real::min(zy * (BLOCK - 1) as f32, 0.0);
    let mut by = by0;
    while by <= r[3] {
        let mut e = t.edges_at(bx0, by);
        let mut bx = bx0;
        let mut met = false;
        while bx <= r[2] {
            let outside = (0..3).any(|k| e[k] + rise[k] < 0);
            if outside && met {
                // a triangle is convex: past its last block in this row
                break;
            }
            if !outside {
                met = true;
            }
            if !outside && !sink.hidden((bx - ox) / BLOCK, (by - oy) / BLOCK, t.depth(t.barycentrics(e)) + z_fall) {
                let inside = (0..3).all(|k| e[k] + fall[k] >= 0);
                let b = [bx.max(r[0]), by.max(r[1]), (bx + BLOCK - 1).min(r[2]), (by + BLOCK - 1).min(r[3])];
                // (through memory, opaque to the optimiser: knowing each lane
                // all ones or zeros, LLVM otherwise narrows the block's masks
                // to 16-bit booleans and widens them back in every row)
                let columns = std::hint::black_box(column_mask(bx, b[0], b[2]));
                if inside {
                    full_block(t, id, bx, b, columns, ox, oy, sink);
                } else if small_coefficients {
                    partial_block(t, id, bx, b, columns, ox, oy, sink);
                } else {
                    span(t, id, b, ox, oy, sink);
                }
            }
            for k in 0..3 {
                e[k] += step[k];
            }
            bx += BLOCK;
        }
        by += BLOCK;
    }
}

/// The lanes of the eight columns from `bx` that lie in `lo..=hi`.
#[inline(always)]
pub(crate) fn column_mask(bx: i32, lo: i32, hi: i32) -> M8 {
    // (x − lo) | (hi − x) is negative exactly outside: its sign, spread
    // over the lane and inverted
    crate::simd::portable::M(std::array::from_fn(|i| {
        let x = bx + i as i32;
        !((((x - lo) | (hi - x)) >> 31) as u32)
    }))
}

/// The part `b` of the block at column `bx` that lies inside the triangle
/// (its columns in `columns`): λ and depth in lanes, no edge tests.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(crate) fn full_block<S: FragmentSink>(
    t: &Coverage,
    id: u32,
    bx: i32,
    b: [i32; 4],
    columns: M8,
    ox: i32,
    oy: i32,
    sink: &mut S,
) {
    // λ along the row: exact at its first pixel, then a float ramp (the
    // edge values of a large triangle overflow 32-bit lanes)
    let ramp = F([0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0]);
    let step1 = F8::splat((t.a[1] as i64 * ONE) as f32 * t.inv_area);
    let step2 = F8::splat((t.a[2] as i64 * ONE) as f32 * t.inv_area);
    // (the triangle's values in locals: the sink's stores could otherwise
    // be taken to change them, and they would be read again every row)
    let (z, inv_area, down) = (t.z.map(F8::splat), t.inv_area, t.b.map(|b| b as i64 * ONE));
    // the edge values at the block's first column, row by row (exact)
    let mut e = t.edges_at(bx, b[1]);
    for y in b[1]..=b[3] {
        let l1 = F8::splat(e[1] as f32 * inv_area) + ramp * step1;
        let l2 = F8::splat(e[2] as f32 * inv_area) + ramp * step2;
        let depth = plane_at(z[0], z[1], z[2], l1, l2);
        let k = (y - oy) as usize * TILE + (bx - ox) as usize;
        sink.fragments(k, columns, id, depth, l1, l2);
        for (e, d) in e.iter_mut().zip(down) {
            *e += d;
        }
    }
}

/// The part `b` of the block at column `bx` (its columns in `columns`)
/// that an edge crosses: eight pixels of a row at a time. Only the edges
/// that cross the block are tested, and those are small there (below
/// (|a| + |b|)·8·256 < 2³¹ where each edge's |a| + |b| < 2¹⁹, which the
/// caller checks: any triangle within the screen), so they fit 32-bit
/// lanes like a small triangle's.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(crate) fn partial_block<S: FragmentSink>(
    t: &Coverage,
    id: u32,
    bx: i32,
    b: [i32; 4],
    columns: M8,
    ox: i32,
    oy: i32,
    sink: &mut S,
) {
    let mut ey = t.edges_at(bx, b[1]);
    let (dy, dx) = ((b[3] - b[1]) as i64 * ONE, (LANES as i64 - 1) * ONE);
    // edges positive over the whole block are left out of the test
    let mut row = [I8::splat(0); 3];
    let mut row_step = [I8::splat(0); 3];
    for k in 0..3 {
        let (sx, sy) = (t.a[k] as i64 * dx, t.b[k] as i64 * dy);
        if ey[k] + sx.min(0) + sy.min(0) < 0 {
            row[k] = I8::splat(ey[k] as i32).plus(I8::ramp(t.a[k] * ONE as i32));
            row_step[k] = I8::splat(t.b[k] * ONE as i32);
        }
    }
    let ramp = F([0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0]);
    let step1 = F8::splat((t.a[1] as i64 * ONE) as f32 * t.inv_area);
    let step2 = F8::splat((t.a[2] as i64 * ONE) as f32 * t.inv_area);
    // (in locals, as in full_block)
    let (z, inv_area, down) = (t.z.map(F8::splat), t.inv_area, t.b.map(|b| b as i64 * ONE));
    for y in b[1]..=b[3] {
        let mask = row[0].bits_or(row[1]).bits_or(row[2]).non_negative().and(columns);
        if mask.any() {
            let l1 = F8::splat(ey[1] as f32 * inv_area) + ramp * step1;
            let l2 = F8::splat(ey[2] as f32 * inv_area) + ramp * step2;
            let depth = plane_at(z[0], z[1], z[2], l1, l2);
            sink.fragments((y - oy) as usize * TILE + (bx - ox) as usize, mask, id, depth, l1, l2);
        }
        for k in 0..3 {
            row[k] = row[k].plus(row_step[k]);
            ey[k] += down[k];
        }
    }
}

/// The pixels of rectangle `r` (inclusive) that `t` covers, one at a time.
#[inline(always)]
pub(crate) fn span<S: FragmentSink>(t: &Coverage, id: u32, r: [i32; 4], ox: i32, oy: i32, sink: &mut S) {
    let step = t.a.map(|a| a as i64 * ONE);
    let mut row = t.edges_at(r[0], r[1]);
    for y in r[1]..=r[3] {
        let mut e = row;
        let line = (y - oy) as usize * TILE;
        for x in r[0]..=r[2] {
            if (e[0] | e[1] | e[2]) >= 0 {
                let l = t.barycentrics(e);
                sink.fragment(line + (x - ox) as usize, id, t.depth(l), l);
            }
            e[0] += step[0];
            e[1] += step[1];
            e[2] += step[2];
        }
        for (r, b) in row.iter_mut().zip(t.b) {
            *r += b as i64 * ONE;
        }
    }
}

/// The fragments of one tile that pass the depth test: for each pixel the
/// nearest, with its depth (below 1.0 exactly where a fragment was kept, as
/// GL_LESS against the cleared 1.0 implies), its triangle and barycentrics
/// (λ_1, λ_2), and, once [`interpolate_tile`] has run, its draw call and
/// its varyings interpolated perspective-correctly (`v_normal`, `v_view`,
/// `v_texCoord`), one array per component so that the fragment stage reads
/// eight pixels at a time.
///
/// Each array is 16 KiB, so with the struct 32-byte aligned every group of
/// eight pixels starting at a multiple of 8 is an aligned 32-byte vector.
#[repr(C, align(32))]
pub struct TileFragments {
    /// Window depth of the nearest fragment, 1.0 where there is none.
    pub depth: [f32; TILE * TILE],
    /// Its triangle's id (chunk << 16 | index).
    pub triangle: [u32; TILE * TILE],
    /// Its barycentric λ_1.
    pub lambda1: [f32; TILE * TILE],
    /// Its barycentric λ_2.
    pub lambda2: [f32; TILE * TILE],
    /// Its draw call, with [`super::setup::BACK_FACING`] where its triangle faces away.
    pub draw: [u32; TILE * TILE],
    /// Its varyings, one array per component: normal (3), view (3), texture coordinate (2).
    pub varyings: [[f32; TILE * TILE]; VARYINGS],
    /// Clip-space w (the depth along the view axis): with the pixel's ray
    /// it gives the fragment's world position, for point and spot lights.
    /// Written only when `want_w` is set.
    pub w: [f32; TILE * TILE],
    /// Whether `w` is written.
    pub want_w: bool,
    /// Whether only `depth` is kept (a shadow map's pass): the AVX2
    /// rasterizer then writes neither `triangle` nor λ, and takes a tie's
    /// equal depth as it is.
    pub depth_only: bool,
    /// Every depth is 1.0 (no fragment): the fused pass leaves the buffer
    /// so, which saves clearing it. Whatever writes `depth` other than
    /// through the rasterizer must set it to false.
    pub depth_is_clear: bool,
}

/// Bytes of one tile's working buffers (one per thread).
pub const TILE_BUFFER_BYTES: usize = std::mem::size_of::<TileFragments>();

/// Slack on a triangle's least depth for the rounding of the depth
/// interpolated at its pixels (window depth lies in [0, 1]; the
/// rounding is below 10⁻⁶).
pub(crate) const DEPTH_SLACK: f32 = 1.0 / 65536.0;

/// The greatest depth stored in one 8×8 block of a tile, in a SIMD
/// rasterizer's own instructions (what [`HiddenTest`] asks of it).
pub(crate) trait BlockMax {
    /// The greatest of the 64 depths of the block whose top-left pixel is
    /// tile index `k`.
    ///
    /// # Safety
    /// The CPU must have the instructions the implementation uses; `k` is
    /// a block's top-left pixel.
    unsafe fn block_max(depth: &[f32; TILE * TILE], k: usize) -> f32;
}

/// An entry of a tile's list as a SIMD rasterizer's pass takes it: a front
/// face's id, or a [`BackFace`], whose hidden test is made from the entry
/// itself, before the triangle's own data is read.
pub(crate) trait Listed: Copy {
    /// Whether the entries are back faces: their pass comes after the
    /// front faces', its depth test taking fragments in any order.
    const BACK: bool;
    /// The triangle's id.
    fn id(self) -> u32;
    /// Its box and least depth, where the entry holds them.
    fn hidden_key(self) -> Option<([i32; 4], f32)>;
}

impl Listed for u32 {
    const BACK: bool = false;
    #[inline(always)]
    fn id(self) -> u32 {
        self
    }
    #[inline(always)]
    fn hidden_key(self) -> Option<([i32; 4], f32)> {
        None
    }
}

impl Listed for BackFace {
    const BACK: bool = true;
    #[inline(always)]
    fn id(self) -> u32 {
        self.id
    }
    #[inline(always)]
    fn hidden_key(self) -> Option<([i32; 4], f32)> {
        Some((self.bbox(), self.least))
    }
}

/// The back faces of a tile that their entries did not find hidden,
/// found up to `N` ahead of the one being drawn, so that each one's data
/// is asked for as it is found and has arrived by the time it is drawn
/// (the SIMD rasterizers' back-face pass; most back faces are hidden, so
/// their data is not asked for blindly). Testing a face before the faces
/// ahead of it are drawn can only find fewer hidden (depths only fall):
/// the same faces or a few more are drawn, and the same fragments pass.
#[cfg(any(target_arch = "x86_64", target_arch = "wasm32"))]
pub(crate) struct Ahead<const N: usize> {
    ids: [u32; N],
    /// Where the oldest id is, and how many there are.
    first: usize,
    len: usize,
}

#[cfg(any(target_arch = "x86_64", target_arch = "wasm32"))]
impl<const N: usize> Ahead<N> {
    pub(crate) fn new() -> Ahead<N> {
        Ahead { ids: [0; N], first: 0, len: 0 }
    }

    /// Whether `N` faces wait.
    #[inline(always)]
    pub(crate) fn is_full(&self) -> bool {
        self.len == N
    }

    /// Whether none waits.
    #[inline(always)]
    #[cfg_attr(not(target_arch = "wasm32"), allow(dead_code))]
    pub(crate) fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// A face found not hidden.
    #[inline(always)]
    pub(crate) fn push(&mut self, id: u32) {
        self.ids[(self.first + self.len) % N] = id;
        self.len += 1;
    }

    /// The faces waiting, the first found first (for the page's plain
    /// loads, which are best made side by side: natively a prefetch is made
    /// as each face is found).
    #[inline(always)]
    #[cfg_attr(not(target_arch = "wasm32"), allow(dead_code))]
    pub(crate) fn waiting(&self) -> impl Iterator<Item = u32> + '_ {
        (0..self.len).map(|k| self.ids[(self.first + k) % N])
    }

    /// The face found first of those waiting.
    #[inline(always)]
    pub(crate) fn pop(&mut self) -> Option<u32> {
        (self.len > 0).then(|| {
            let id = self.ids[self.first];
            self.first = (self.first + 1) % N;
            self.len -= 1;
            id
        })
    }
}

/// Triangles wholly behind what a tile holds, found before they are
/// rasterized (the SIMD rasterizers' [`FragmentSink::hidden`]): per 8×8
/// block an upper bound of the depths stored there. Depths only ever
/// fall, so a bound once true stays true; the blocks a triangle wrote are
/// marked, and their bound is tightened (recomputed from the depths, by
/// `M`) when a later triangle asks.
pub(crate) struct HiddenTest<M> {
    bound: [f32; 64],
    stale: u64,
    max: std::marker::PhantomData<M>,
}

impl<M: BlockMax> HiddenTest<M> {
    pub(crate) fn new() -> HiddenTest<M> {
        // every stored depth is at most 1.0, the clear value
        HiddenTest { bound: [1.0; 64], stale: 0, max: std::marker::PhantomData }
    }

    /// The bits of the blocks `b` (x0, y0, x1, y1, inclusive).
    #[inline(always)]
    fn bits(b: [i32; 4]) -> u64 {
        let row = ((1u64 << (b[2] + 1)) - 1) & !((1u64 << b[0]) - 1);
        let mut bits = 0;
        for by in b[1]..=b[3] {
            bits |= row << (by * 8);
        }
        bits
    }

    /// The blocks `b` were written to.
    #[inline(always)]
    pub(crate) fn written(&mut self, b: [i32; 4]) {
        self.stale |= Self::bits(b);
    }

    /// Every pixel in blocks `b` of a triangle whose nearest vertex lies at
    /// depth `least_depth` ([`Coverage::least_depth`]) fails GL_LESS: none
    /// is nearer than any depth stored there. (Exact: a triangle is only
    /// left out when none of its fragments would pass.)
    ///
    /// # Safety
    /// As [`BlockMax::block_max`]'s; `b` within the tile's blocks (0..8).
    #[inline(always)]
    pub(crate) unsafe fn behind(&mut self, out: &TileFragments, b: [i32; 4], least_depth: f32) -> bool {
        let least = least_depth - DEPTH_SLACK;
        for by in b[1]..=b[3] {
            for bx in b[0]..=b[2] {
                // SAFETY: this function's preconditions; the block is the tile's
                if !unsafe { self.block_behind(out, (by * 8 + bx) as usize, least) } {
                    return false;
                }
            }
        }
        true
    }

    /// Every depth stored in block `i` is at or nearer than `least`.
    ///
    /// # Safety
    /// As [`BlockMax::block_max`]'s; `i` an 8×8 block of the tile (< 64).
    #[inline(always)]
    pub(crate) unsafe fn block_behind(&mut self, out: &TileFragments, i: usize, least: f32) -> bool {
        if least >= self.bound[i] {
            return true;
        }
        if self.stale & (1 << i) != 0 {
            self.stale &= !(1 << i);
            let k = i / 8 * BLOCK as usize * TILE + i % 8 * BLOCK as usize;
            // SAFETY: this function's preconditions; k is block i's top-left pixel
            self.bound[i] = unsafe { M::block_max(&out.depth, k) };
        }
        least >= self.bound[i]
    }
}

/// Components of the varyings: normal 3, view 3, texture coordinates 2.
pub const VARYINGS: usize = 8;

impl TileFragments {
    /// Made in place on the heap: built on the stack first (as
    /// `Box::new` may), its 224 KiB would make every function it is
    /// inlined into probe that much stack on each call.
    pub fn new() -> Box<TileFragments> {
        // SAFETY: every field is an array of f32 or u32 or a bool, for
        // which all-zero bytes are a valid value.
        let mut f = unsafe { Box::<TileFragments>::new_zeroed().assume_init() };
        f.depth.fill(1.0);
        f.depth_is_clear = true;
        f
    }

    /// Clears to depth 1.0 (glClearDepth's default), which is "no
    /// fragment": the other arrays are only read where the depth is below.
    pub fn clear(&mut self) {
        if !self.depth_is_clear {
            self.depth.fill(1.0);
            self.depth_is_clear = true;
        }
    }
}

/// The depth test, as the sink of the rasterizer: keeps, per pixel, the
/// nearest fragment (GL_LESS: of equally near ones, the first drawn).
///
/// The fragment shader writes no depth, so, as GL allows, depth is tested
/// before shading ("early z"), and each pixel is interpolated and shaded
/// once, for the fragment that won: the image is the one shading every
/// fragment would give.
impl FragmentSink for TileFragments {
    /// The depth buffer is about to be written: no longer known clear.
    #[inline(always)]
    fn begin_tile(&mut self) {
        self.depth_is_clear = false;
    }

    #[inline(always)]
    fn fragment(&mut self, k: usize, id: u32, z: f32, l: [f32; 2]) {
        if super::output::depth_test_in_any_order(z, id, self.depth[k], self.triangle[k]) {
            self.depth[k] = z;
            self.triangle[k] = id;
            self.lambda1[k] = l[0];
            self.lambda2[k] = l[1];
        }
    }
}

/// Interpolation of the winning fragments' varyings, pixel by pixel
/// (the portable version of `avx2::interpolate_tile`).
pub fn interpolate_tile(triangles: &Triangles, f: &mut TileFragments) {
    for k in 0..TILE * TILE {
        if f.depth[k] < 1.0 {
            let tri = triangles.interpolants(f.triangle[k]);
            f.draw[k] = fragment_draw(tri.draw);
            let v = tri.interpolate([f.lambda1[k], f.lambda2[k]]);
            if f.want_w {
                f.w[k] = 1.0 / tri.at([f.lambda1[k], f.lambda2[k]])[0];
            }
            let values = [v.normal.x, v.normal.y, v.normal.z, v.view.x, v.view.y, v.view.z, v.uv.x, v.uv.y];
            for (array, value) in f.varyings.iter_mut().zip(values) {
                array[k] = value;
            }
        }
    }
}

/// The varyings of every fragment a tile holds (depth below 1), from its
/// triangle and λ: [`interpolate_tile`], with AVX2 where `isa` has it.
pub fn interpolate(isa: Isa, triangles: &Triangles, f: &mut TileFragments) {
    #[cfg(target_arch = "x86_64")]
    if let Some(avx2) = isa.avx2() {
        crate::simd::x86_64::raster::interpolate_tile(avx2, triangles, f);
        return;
    }
    #[cfg(all(target_arch = "wasm32", target_feature = "simd128"))]
    if let Some(simd128) = isa.simd128() {
        crate::simd::wasm32::raster::interpolate_tile(simd128, triangles, f);
        return;
    }
    let _ = isa;
    interpolate_tile(triangles, f);
}

/// Coverage and the depth test of a whole tile: [`rasterize_tile`], with
/// AVX2 where `isa` has it.
pub fn rasterize(isa: Isa, triangles: &Triangles, ids: TileFaces, ox: i32, oy: i32, out: &mut TileFragments) {
    #[cfg(target_arch = "x86_64")]
    if let Some(avx2) = isa.avx2() {
        crate::simd::x86_64::raster::rasterize_tile(avx2, triangles, ids, ox, oy, out);
        return;
    }
    #[cfg(all(target_arch = "wasm32", target_feature = "simd128"))]
    if let Some(simd128) = isa.simd128() {
        crate::simd::wasm32::raster::rasterize_tile(simd128, triangles, ids, ox, oy, out);
        return;
    }
    let _ = isa;
    rasterize_tile(triangles, ids, ox, oy, out);
}

/// A sink that first runs the alpha test ([`super::fragment::AlphaTest`]):
/// the fragments it discards never reach `inner`'s depth test.
pub struct AlphaTested<'a, S> {
    /// Where kept fragments go.
    pub inner: &'a mut S,
    /// The draw calls' masks.
    pub test: super::fragment::AlphaTest<'a>,
    /// The set-up triangles (their texture coordinates).
    pub triangles: &'a Triangles,
}

impl<S: FragmentSink> FragmentSink for AlphaTested<'_, S> {
    #[inline(always)]
    fn begin_tile(&mut self) {
        self.inner.begin_tile();
    }

    #[inline(always)]
    fn hidden(&mut self, bx: i32, by: i32, least: f32) -> bool {
        self.inner.hidden(bx, by, least)
    }

    #[inline(always)]
    fn fragment(&mut self, k: usize, id: u32, z: f32, l: [f32; 2]) {
        if self.test.keeps(self.triangles, id, l) {
            self.inner.fragment(k, id, z, l);
        }
    }
}

/// [`rasterize`], the fragments of masked draw calls alpha-tested first
/// (in the portable rasterizer: frames with masks only).
pub fn rasterize_tested(
    isa: Isa,
    triangles: &Triangles,
    ids: TileFaces,
    (ox, oy): (i32, i32),
    test: Option<super::fragment::AlphaTest>,
    out: &mut TileFragments,
) {
    match test {
        Some(test) => rasterize_tile(triangles, ids, ox, oy, &mut AlphaTested { inner: out, test, triangles }),
        None => rasterize(isa, triangles, ids, ox, oy, out),
    }
}

/// Rasterizes a whole tile: coverage and the depth test, then the varyings
/// of the fragments that won.
pub fn resolve_tile(isa: Isa, triangles: &Triangles, ids: TileFaces, ox: i32, oy: i32, out: &mut TileFragments) {
    rasterize(isa, triangles, ids, ox, oy, out);
    interpolate(isa, triangles, out);
}
