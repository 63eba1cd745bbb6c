#![allow(clippy::needless_range_loop)] // lane loops
//! Rasterizer: triangle setup, binning into screen tiles, and the coverage
//! and depth of every pixel.
//!
//! **Setup.** After the divide by w, window coordinates are
//! `x_w = (x/w + 1)·W/2` and `y_w = (1 − y/w)·H/2` (image row 0 at the top),
//! snapped to 1/256 pixel, and window depth is `z_w = (z/w + 1)/2` (GL's
//! glDepthRange(0, 1)). Each edge i, opposite vertex i, gets an edge function
//!
//! ```text
//! E_i(X, Y) = a_i·X + b_i·Y + c_i      (exact, in 64-bit fixed point)
//! ```
//!
//! positive inside. A pixel (x, y) is covered when all three are positive at
//! its centre (x + 0.5, y + 0.5), or zero on an edge the fill rule gives the
//! triangle, so a pixel on an edge shared by two triangles is drawn once.
//!
//! **Interpolation.** `λ_i = E_i / (E_0 + E_1 + E_2)` are the screen-space
//! barycentric coordinates. Depth is interpolated linearly in screen space,
//! as GL does; every varying perspective-correctly:
//!
//! ```text
//! a = Σ λ_i a_i / w_i  ÷  Σ λ_i / w_i
//! ```
//!
//! Both are kept as vertex 0's value plus λ_1 and λ_2 times the differences
//! to vertices 1 and 2, so a pixel costs two multiply-adds per value. A
//! normal that is the same at all three vertices (a flat face: a cube's,
//! an STL file's, flat shading) is that normal at every pixel, as the
//! formula gives it in exact arithmetic: it is kept as it is, not
//! interpolated ([`FLAT_NORMAL`]).
//!
//! **Tiles.** Set-up triangles are binned to the 64×64 tiles their bounding
//! boxes touch, in draw order, so that tiles can be rasterized
//! independently (in parallel) with their buffers in cache. Within a tile,
//! pixels are tested eight of a row at a time: a small triangle's edge
//! functions fit 32-bit lanes inside its bounding box; a large triangle is
//! first walked in 8×8 blocks, skipped when wholly outside an edge and taken
//! without edge tests when wholly inside.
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

use super::clip::ClipPlanes;
use super::vertex::{ClipVertex, Varyings};
use crate::lanes::{F, F8, I8, LANES, M8};

/// Sub-pixel precision: window coordinates are snapped to 1/256 pixel, as
/// Mesa's llvmpipe does.
pub const SUBPIXEL_BITS: u32 = 8;
pub const ONE: i64 = 1 << SUBPIXEL_BITS;
pub const HALF: i64 = ONE / 2;

/// Edge of a screen tile, in pixels.
pub const TILE: usize = 64;
/// Edge of a block within a tile, in pixels.
const BLOCK: i32 = 8;

/// Largest vertex extent, in fixed point, of a triangle rasterized with
/// 32-bit edge functions: |a|, |b| ≤ 2¹⁴ and, inside the bounding box,
/// |E| ≤ (|a| + |b|) · 2¹⁴ < 2³⁰.
const SMALL_EXTENT: i64 = 64 * ONE;

/// Largest |window coordinate| the fixed-point format takes, in pixels; the
/// clipper's guard band keeps every vertex within it.
pub const MAX_COORD: f32 = 32768.0;

/// The values interpolated perspective-correctly, each divided by w:
/// 1/w itself, then `v_normal`, `v_view` and `v_texCoord`.
const ATTRS: usize = 9;

/// What coverage and depth need of a set-up triangle: read for every pixel
/// of its bounding box, so kept small (80 bytes) and apart from the rest.
/// (16-byte aligned for the streaming stores of [`Chunk::push`].)
#[derive(Clone, Copy, Debug)]
#[repr(align(16))]
pub struct Coverage {
    /// Pixels `x0..=x1`, `y0..=y1`, already clamped to the viewport (at
    /// most 16384 on a side, so 16 bits each: the struct stays 80 bytes).
    bbox: [u16; 4],
    /// Edge function coefficients at fixed-point sample positions; `c` holds
    /// the fill-rule bias. |a|, |b| < 2²⁵ (the guard band sees to it).
    pub a: [i32; 3],
    pub b: [i32; 3],
    pub c: [i64; 3],
    /// 1 / (E_0 + E_1 + E_2), the same at every point.
    pub inv_area: f32,
    /// Window depth at vertex 0, and its differences to vertices 1 and 2.
    pub z: [f32; 3],
    /// The vertices lie within a 64×64-pixel box: every edge function
    /// inside the bounding box then fits 32 bits, and eight pixels are tested
    /// at once.
    pub small: bool,
    /// The triangle faces away from the eye: it is rasterized after its
    /// tile's front faces (see [`rasterize_tile`]).
    pub back: bool,
}

/// What shading needs: read once per pixel the triangle wins.
#[derive(Clone, Copy, Debug)]
#[repr(align(16))]
pub struct Interpolants {
    /// 1/w and the varyings over w at vertex 0, and their differences to
    /// vertices 1 and 2.
    pub attrs: [[f32; ATTRS]; 3],
    /// Which draw call (object) the triangle came from, with the
    /// [`BACK_FACING`] and [`FLAT_NORMAL`] bits.
    pub object: u32,
}

impl Coverage {
    /// Pixels `x0..=x1`, `y0..=y1` the triangle may cover, within the
    /// viewport.
    #[inline(always)]
    pub fn bbox(&self) -> [i32; 4] {
        self.bbox.map(i32::from)
    }

    /// The edge functions at the centre of pixel (x, y).
    #[inline]
    pub fn edges_at(&self, x: i32, y: i32) -> [i64; 3] {
        let (sx, sy) = (x as i64 * ONE + HALF, y as i64 * ONE + HALF);
        [0, 1, 2].map(|i| self.a[i] as i64 * sx + self.b[i] as i64 * sy + self.c[i])
    }

    /// How λ_1 and λ_2 change from one pixel to the next: [[dλ_1/dx,
    /// dλ_1/dy], [dλ_2/dx, dλ_2/dy]].
    pub fn barycentric_steps(&self) -> [[f32; 2]; 2] {
        let step = |i: usize| {
            [(self.a[i] as i64 * ONE) as f32 * self.inv_area, (self.b[i] as i64 * ONE) as f32 * self.inv_area]
        };
        [step(1), step(2)]
    }

    /// λ_1 and λ_2 from the edge functions (λ_0 = 1 − λ_1 − λ_2).
    #[inline]
    pub fn barycentrics(&self, e: [i64; 3]) -> [f32; 2] {
        [e[1] as f32 * self.inv_area, e[2] as f32 * self.inv_area]
    }

    /// Window depth at (λ_1, λ_2): linear in screen space.
    #[inline]
    pub fn depth(&self, l: [f32; 2]) -> f32 {
        self.z[0] + l[0] * self.z[1] + l[1] * self.z[2]
    }
}

impl Interpolants {
    /// The draw call the triangle came from.
    #[inline(always)]
    pub fn draw_call(&self) -> u32 {
        self.object & !(BACK_FACING | FLAT_NORMAL)
    }

    /// Whether the normal is the same at the three vertices, and so held
    /// in `attrs` as it is (not over w), with no differences.
    #[inline(always)]
    pub fn flat_normal(&self) -> bool {
        self.object & FLAT_NORMAL != 0
    }

    /// The perspective-correct varyings at (λ_1, λ_2).
    #[inline]
    pub fn interpolate(&self, l: [f32; 2]) -> Varyings {
        let a = self.at(l);
        let w = 1.0 / a[0];
        let normal = glam::Vec3::new(a[1], a[2], a[3]);
        Varyings {
            normal: if self.flat_normal() { normal } else { normal * w },
            view: glam::Vec3::new(a[4], a[5], a[6]) * w,
            uv: glam::Vec2::new(a[7], a[8]) * w,
        }
    }

    /// 1/w and the varyings over w at (λ_1, λ_2), linear in screen space.
    #[inline]
    pub fn at(&self, l: [f32; 2]) -> [f32; ATTRS] {
        let [base, d1, d2] = &self.attrs;
        std::array::from_fn(|k| base[k] + l[0] * d1[k] + l[1] * d2[k])
    }
}

// the sizes the memory estimate (crate::limits) and the cache lines assume
const _: () = assert!(std::mem::size_of::<Coverage>() == 80 && std::mem::size_of::<Interpolants>() == 112);

/// One triangle's setup: its coverage and its interpolants.
#[derive(Clone, Copy, Debug)]
pub struct Triangle {
    pub coverage: Coverage,
    pub interpolants: Interpolants,
}

/// A vertex in window coordinates, after the perspective divide.
#[derive(Clone, Copy, Debug, Default)]
pub struct WindowVertex {
    x: i64,
    y: i64,
    z: f32,
    /// 1/w and the varyings over w.
    attrs: [f32; ATTRS],
}

/// A vertex after the vertex stage, ready for setup: which clip planes it is
/// outside of and, when it is inside all, its window coordinates, so that
/// the perspective divide happens once per vertex, not once per triangle.
#[derive(Clone, Copy, Debug, Default)]
pub struct ProjectedVertex {
    pub outcode: u32,
    pub window: WindowVertex,
}

/// The per-vertex part of setup, for every vertex, in parallel.
pub fn project_vertices(
    verts: &[ClipVertex],
    planes: &ClipPlanes,
    width: u32,
    height: u32,
    out: &mut Vec<ProjectedVertex>,
) {
    super::vertex::fill_parallel(out, verts.len(), |k| {
        let v = &verts[k];
        let outcode = planes.outcode(v.position);
        // window coordinates only where they exist (inside every plane)
        let window = if outcode == 0 { to_window(v, width, height) } else { WindowVertex::default() };
        ProjectedVertex { outcode, window }
    });
}

/// Which faces a draw call culls (glCullFace); none by default, as the
/// scene format says.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Cull {
    #[default]
    None,
    Back,
    Front,
}

/// What setup needs to know of a triangle's draw call.
#[derive(Clone, Copy, Debug, Default)]
pub struct Draw {
    /// Which object (draw call) it belongs to.
    pub object: u32,
    pub cull: Cull,
    /// Multisampling: keep triangles that cover a sample anywhere in a
    /// pixel, not only its centre.
    pub multisample: bool,
}

/// Set in a fragment's object id when its triangle faces away from the
/// viewer (for two-sided lighting).
pub const BACK_FACING: u32 = 1 << 31;

/// Set in a triangle's object id when its normal is the same at its three
/// vertices (set up with `flat`: flat shading's face normal, or a mesh's
/// normals equal bit for bit): the interpolants then hold that normal, not
/// the normal over w, and shading need not interpolate or normalise it per
/// pixel. (Draw calls are far fewer than 2³⁰.)
pub const FLAT_NORMAL: u32 = 1 << 30;

/// Setup of a triangle whose three vertices are inside every clip plane.
/// `flat`: the normal, where it is the same at the three vertices (or
/// flat shading gives the face one normal): see [`FLAT_NORMAL`].
#[inline]
pub fn setup_projected(
    v: [&ProjectedVertex; 3],
    flat: Option<glam::Vec3>,
    draw: Draw,
    width: u32,
    height: u32,
    out: &mut Chunk,
) {
    set_up([v[0].window, v[1].window, v[2].window], flat, draw, width, height, out);
}

/// [`setup_triangle`], or [`setup_flat`] with a `flat` normal, appended to
/// `out`.
#[inline(always)]
fn set_up(v: [WindowVertex; 3], flat: Option<glam::Vec3>, draw: Draw, width: u32, height: u32, out: &mut Chunk) {
    let t = match flat {
        None => setup_triangle(v, draw, width, height),
        Some(n) => setup_flat(v, n, draw, width, height),
    };
    if let Some(t) = t {
        out.flat |= flat.is_some();
        out.push(t);
    }
}

/// The viewport transform of one clip-space vertex.
#[inline]
fn to_window(v: &ClipVertex, width: u32, height: u32) -> WindowVertex {
    let inv_w = 1.0 / v.position.w;
    let (xn, yn, zn) = (v.position.x * inv_w, v.position.y * inv_w, v.position.z * inv_w);
    let xw = (xn + 1.0) * (width as f32 * 0.5);
    let yw = (1.0 - yn) * (height as f32 * 0.5);
    // Round to nearest, ties to even, as llvmpipe does; in f64 by adding
    // and subtracting 1.5·2⁵² (no rounding instruction on baseline x86-64).
    let snap = |c: f32| {
        const MAGIC: f64 = 6_755_399_441_055_744.0;
        ((c.clamp(-MAX_COORD, MAX_COORD) as f64 * ONE as f64 + MAGIC) - MAGIC) as i64
    };
    let f = &v.varyings;
    WindowVertex {
        x: snap(xw),
        y: snap(yw),
        z: (zn * 0.5 + 0.5).clamp(0.0, 1.0),
        attrs: [1.0, f.normal.x, f.normal.y, f.normal.z, f.view.x, f.view.y, f.view.z, f.uv.x, f.uv.y]
            .map(|a| a * inv_w),
    }
}

/// Triangle setup for the polygon `poly` (a triangle, or what clipping left
/// of one) of draw call `object`: fans it into triangles and appends those
/// that have area and a pixel centre in their bounding box to `out`.
/// `flat`: the normal, where the triangle it was cut from has one normal.
pub fn setup_polygon(
    poly: &[ClipVertex],
    flat: Option<glam::Vec3>,
    draw: Draw,
    width: u32,
    height: u32,
    out: &mut Chunk,
) {
    if poly.len() < 3 {
        return;
    }
    let first = to_window(&poly[0], width, height);
    let mut prev = to_window(&poly[1], width, height);
    for v in &poly[2..] {
        let next = to_window(v, width, height);
        set_up([first, prev, next], flat, draw, width, height, out);
        prev = next;
    }
}

/// [`setup_triangle`] for a triangle whose normal is `n` at all three
/// vertices: `n` is kept as it is (not over w), with no differences, and
/// the triangle marked [`FLAT_NORMAL`].
fn setup_flat(mut v: [WindowVertex; 3], n: glam::Vec3, draw: Draw, width: u32, height: u32) -> Option<Triangle> {
    for w in &mut v {
        w.attrs[1..4].copy_from_slice(&n.to_array());
    }
    let mut t = setup_triangle(v, draw, width, height)?;
    let i = &mut t.interpolants;
    i.object |= FLAT_NORMAL;
    // exactly 0, even for infinities
    i.attrs[1][1..4].fill(0.0);
    i.attrs[2][1..4].fill(0.0);
    Some(t)
}

fn setup_triangle(mut v: [WindowVertex; 3], draw: Draw, width: u32, height: u32) -> Option<Triangle> {
    // Pixel x is a candidate when lo ≤ 256·x + 128 ≤ hi.
    let first_px = |lo: i64| (lo - HALF + ONE - 1).div_euclid(ONE);
    let last_px = |hi: i64| (hi - HALF).div_euclid(ONE);
    let (lo_x, hi_x) = (v[0].x.min(v[1].x).min(v[2].x), v[0].x.max(v[1].x).max(v[2].x));
    let (lo_y, hi_y) = (v[0].y.min(v[1].y).min(v[2].y), v[0].y.max(v[1].y).max(v[2].y));
    // samples lie within half a pixel of the centre
    let spread = if draw.multisample { HALF - 1 } else { 0 };
    let x0 = first_px(lo_x - spread).max(0);
    let x1 = last_px(hi_x + spread).min(width as i64 - 1);
    let y0 = first_px(lo_y - spread).max(0);
    let y1 = last_px(hi_y + spread).min(height as i64 - 1);
    if x0 > x1 || y0 > y1 {
        return None; // no pixel centre inside the bounding box
    }
    let small = hi_x - lo_x <= SMALL_EXTENT && hi_y - lo_y <= SMALL_EXTENT;
    // Twice the signed area, in window coordinates with y down: negative
    // for a triangle counter-clockwise in GL's y-up view, GL's front face.
    // Culled as asked; the rest made positive by swapping two vertices.
    let area2 = (v[1].x - v[0].x) * (v[2].y - v[0].y) - (v[2].x - v[0].x) * (v[1].y - v[0].y);
    if area2 == 0 {
        return None;
    }
    let back = area2 > 0;
    match draw.cull {
        Cull::Back if back => return None,
        Cull::Front if !back => return None,
        _ => {}
    }
    if area2 < 0 {
        v.swap(1, 2);
    }
    let object = draw.object | if back { BACK_FACING } else { 0 };
    let mut a = [0i64; 3];
    let mut b = [0i64; 3];
    let mut c = [0i64; 3];
    for i in 0..3 {
        // edge from P to Q, opposite vertex i: E = (Q − P) × (S − P)
        let (p, q) = (&v[(i + 1) % 3], &v[(i + 2) % 3]);
        a[i] = p.y - q.y;
        b[i] = q.x - p.x;
        c[i] = -(a[i] * p.x + b[i] * p.y);
        // Fill rule: coverage is tested as E ≥ 0 on edges that own the
        // samples lying on them, E > 0 (for integers, E − 1 ≥ 0) on the
        // others.
        if !owns_samples_on_it(a[i], b[i]) {
            c[i] -= 1;
        }
    }
    let diff = |k: usize| -> [f32; ATTRS] { std::array::from_fn(|j| v[k].attrs[j] - v[0].attrs[j]) };
    Some(Triangle {
        coverage: Coverage {
            bbox: [x0 as u16, y0 as u16, x1 as u16, y1 as u16],
            a: a.map(|a| a as i32),
            b: b.map(|b| b as i32),
            c,
            inv_area: (1.0 / area2.unsigned_abs() as f64) as f32,
            z: [v[0].z, v[1].z - v[0].z, v[2].z - v[0].z],
            small,
            back,
        },
        interpolants: Interpolants { attrs: [v[0].attrs, diff(1), diff(2)], object },
    })
}

/// The fill rule: whether a sample exactly on the edge with inward normal
/// (a, b) is inside.
///
/// GL's top-left rule, applied as Mesa's llvmpipe applies it to a
/// framebuffer object: "top" in the framebuffer's memory order, whose row 0
/// is GL's y = 0. In the image (row 0 at the top) that is the bottom, so the
/// owning edges are left edges (the triangle to their right, a > 0) and
/// bottom edges (horizontal with the triangle above, b < 0). Either way,
/// two triangles sharing an edge never both draw a pixel on it.
#[inline]
fn owns_samples_on_it(a: i64, b: i64) -> bool {
    a > 0 || (a == 0 && b < 0)
}

/// The triangles one setup task produced, coverage and interpolants in
/// separate arrays (the rasterizer reads only the first).
///
/// Aligned to 128 bytes: the chunks lie side by side in
/// [`Triangles::chunks`], and tasks on different threads push to
/// neighbouring ones, updating their lengths with every triangle; sharing a
/// cache line (or the pair the processor fetches together), the line went
/// back and forth between the cores, and two threads set up the
/// DamagedHelmet's 15k triangles in 1.5 ms where one took 0.86.
#[derive(Clone, Debug, Default)]
#[repr(align(128))]
pub struct Chunk {
    pub coverage: Vec<Coverage>,
    pub interpolants: Vec<Interpolants>,
    /// Whether some triangle has a [`FLAT_NORMAL`].
    pub flat: bool,
}

impl Chunk {
    /// Appends a set-up triangle. On x86-64 its 192 bytes go to memory
    /// with streaming stores, which do not first read the destination
    /// into the cache: a large mesh's setup writes megabytes that the
    /// cache could not keep anyway, and with the reads saved, two threads
    /// no longer share the memory bandwidth of one. [`Chunk::finish`] must
    /// follow before other threads read the chunk.
    #[inline]
    pub fn push(&mut self, t: Triangle) {
        #[cfg(target_arch = "x86_64")]
        {
            stream_push(&mut self.coverage, &t.coverage);
            stream_push(&mut self.interpolants, &t.interpolants);
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            self.coverage.push(t.coverage);
            self.interpolants.push(t.interpolants);
        }
    }

    /// Orders the streaming stores of [`Chunk::push`] before whatever the
    /// thread does next (handing the chunk to the rasterizer's threads).
    pub fn finish(&mut self) {
        // SAFETY: SSE2 is part of x86-64.
        #[cfg(target_arch = "x86_64")]
        unsafe {
            std::arch::x86_64::_mm_sfence()
        };
    }

    pub fn clear(&mut self) {
        self.coverage.clear();
        self.interpolants.clear();
        self.flat = false;
    }

    pub fn len(&self) -> usize {
        self.coverage.len()
    }

    pub fn is_empty(&self) -> bool {
        self.coverage.is_empty()
    }
}

/// `v.push(*t)` with streaming stores: `T` is 16-byte aligned and a
/// multiple of 16 bytes long (checked at compile time by the callers'
/// types).
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn stream_push<T: Copy>(v: &mut Vec<T>, t: &T) {
    use std::arch::x86_64::*;
    const { assert!(std::mem::align_of::<T>() >= 16 && std::mem::size_of::<T>().is_multiple_of(16)) };
    v.reserve(1);
    let n = v.len();
    // SAFETY: capacity for one more T; the destination is 16-byte aligned
    // (T's alignment) and T's bytes are read as whole 16-byte blocks; SSE2
    // is part of x86-64. Every byte of the new element is written before
    // the length counts it.
    unsafe {
        let dst = v.as_mut_ptr().add(n) as *mut __m128i;
        let src = t as *const T as *const __m128i;
        for i in 0..std::mem::size_of::<T>() / 16 {
            _mm_stream_si128(dst.add(i), _mm_loadu_si128(src.add(i)));
        }
        v.set_len(n + 1);
    }
}

/// Set-up triangles, in draw order, in chunks that were set up in parallel;
/// a triangle's id is its chunk (high 16 bits) and its place in the chunk.
#[derive(Clone, Debug, Default)]
pub struct Triangles {
    pub chunks: Vec<Chunk>,
}

impl Triangles {
    /// Most triangles one chunk may hold.
    pub const CHUNK_CAPACITY: usize = 1 << 16;

    #[inline]
    pub fn coverage(&self, id: u32) -> &Coverage {
        &self.chunks[(id >> 16) as usize].coverage[(id & 0xffff) as usize]
    }

    /// Whether some triangle has a [`FLAT_NORMAL`].
    #[inline]
    pub fn any_flat(&self) -> bool {
        self.chunks.iter().any(|c| c.flat)
    }

    #[inline]
    pub fn interpolants(&self, id: u32) -> &Interpolants {
        &self.chunks[(id >> 16) as usize].interpolants[(id & 0xffff) as usize]
    }

    pub fn len(&self) -> usize {
        self.chunks.iter().map(Chunk::len).sum()
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Every triangle's id and coverage, in draw order.
    pub fn iter(&self) -> impl Iterator<Item = (u32, &Coverage)> {
        self.chunks
            .iter()
            .enumerate()
            .flat_map(|(c, ch)| ch.coverage.iter().enumerate().map(move |(i, t)| (((c << 16) | i) as u32, t)))
    }
}

/// The triangles of each screen tile, in draw order, kept per setup chunk
/// (an id's high 16 bits) so that each chunk's triangles are binned by the
/// task that set them up, in parallel, and a tile reads the chunks' lists
/// one after another (chunk order is draw order).
#[derive(Clone, Debug, Default)]
pub struct Bins {
    pub tiles_x: usize,
    pub tiles_y: usize,
    chunks: Vec<ChunkBins>,
}

/// One setup chunk's bins (128-byte aligned, as [`Chunk`] is: chunks are
/// binned in parallel, side by side).
#[derive(Clone, Debug, Default)]
#[repr(align(128))]
struct ChunkBins {
    /// Per tile, the chunk's triangles touching it.
    tiles: Vec<Vec<u32>>,
    /// Triangles whose bounding box spans more than [`MAX_BINNED_TILES`]
    /// tiles, with that box in tiles: kept once here rather than in every
    /// tile's bin, so the bins' memory is at most `MAX_BINNED_TILES` entries
    /// per triangle whatever the triangles' sizes.
    large: Vec<(u32, [u16; 4])>,
}

/// The most tiles a triangle is binned into one by one; larger ones go on
/// the list every tile checks (there are few: each spans more than 16 tiles).
pub const MAX_BINNED_TILES: usize = 16;

impl ChunkBins {
    fn reset(&mut self, tiles: usize) {
        self.tiles.resize_with(tiles, Vec::new);
        self.tiles.truncate(tiles);
        self.tiles.iter_mut().for_each(Vec::clear);
        self.large.clear();
    }

    #[inline]
    fn insert(&mut self, id: u32, t: &Coverage, tiles_x: usize) {
        let [x0, y0, x1, y1] = t.bbox().map(|c| c as usize / TILE);
        if (x1 - x0 + 1) * (y1 - y0 + 1) > MAX_BINNED_TILES {
            self.large.push((id, [x0, y0, x1, y1].map(|c| c as u16)));
            return;
        }
        for ty in y0..=y1 {
            for tx in x0..=x1 {
                self.tiles[ty * tiles_x + tx].push(id);
            }
        }
    }

    /// The large triangles over tile (tx, ty), in draw order.
    fn large_over(&self, tx: u16, ty: u16) -> impl Iterator<Item = u32> + '_ {
        self.large
            .iter()
            .filter(move |(_, [x0, y0, x1, y1])| (*x0..=*x1).contains(&tx) && (*y0..=*y1).contains(&ty))
            .map(|&(id, _)| id)
    }
}

impl Bins {
    /// Empties the bins for a `width` × `height` frame, keeping their memory.
    pub fn reset(&mut self, width: u32, height: u32) {
        self.tiles_x = (width as usize).div_ceil(TILE);
        self.tiles_y = (height as usize).div_ceil(TILE);
        let tiles = self.tiles_x * self.tiles_y;
        self.chunks.iter_mut().for_each(|c| c.reset(tiles));
    }

    /// Adds triangle `id` to every tile its bounding box touches.
    #[inline]
    pub fn insert(&mut self, id: u32, t: &Coverage) {
        let c = (id >> 16) as usize;
        if self.chunks.len() <= c {
            let tiles = self.tiles_x * self.tiles_y;
            self.chunks.resize_with(c + 1, || {
                let mut b = ChunkBins::default();
                b.reset(tiles);
                b
            });
        }
        self.chunks[c].insert(id, t, self.tiles_x);
    }

    /// Adds every triangle of `triangles`: each chunk's by a task of its
    /// own, in parallel (the same bins as inserting them one by one).
    pub fn insert_all(&mut self, triangles: &Triangles) {
        use rayon::prelude::*;
        let (tiles, tiles_x) = (self.tiles_x * self.tiles_y, self.tiles_x);
        if self.chunks.len() < triangles.chunks.len() {
            self.chunks.resize_with(triangles.chunks.len(), Default::default);
        }
        self.chunks.par_iter_mut().zip(&triangles.chunks).enumerate().for_each(|(c, (bins, chunk))| {
            bins.reset(tiles);
            for (i, t) in chunk.coverage.iter().enumerate() {
                bins.insert(((c << 16) | i) as u32, t, tiles_x);
            }
        });
    }

    /// The triangles touching tile (`tx`, `ty`), in draw order: the chunks'
    /// bins one after another, each merged with its large triangles over the
    /// tile (`scratch` holds the result where there is more than one list).
    pub fn tile<'a>(&'a self, tx: usize, ty: usize, scratch: &'a mut Vec<u32>) -> &'a [u32] {
        let k = ty * self.tiles_x + tx;
        let (tx, ty) = (tx as u16, ty as u16);
        // usually one list holds them all: no copy
        let mut only: Option<&[u32]> = None;
        let mut several = false;
        for c in &self.chunks {
            let own = &c.tiles[k][..];
            if c.large_over(tx, ty).next().is_some() || (!own.is_empty() && only.is_some()) {
                several = true;
                break;
            }
            if !own.is_empty() {
                only = Some(own);
            }
        }
        if !several {
            return only.unwrap_or(&[]);
        }
        scratch.clear();
        for c in &self.chunks {
            // ids grow in draw order: merge the two sorted lists
            let mut own = c.tiles[k].iter().copied().peekable();
            for l in c.large_over(tx, ty) {
                while let Some(o) = own.next_if(|&o| o < l) {
                    scratch.push(o);
                }
                scratch.push(l);
            }
            scratch.extend(own);
        }
        scratch
    }

    /// Entries held, for the memory estimate's check.
    pub fn len(&self) -> usize {
        self.chunks.iter().map(|c| c.tiles.iter().map(Vec::len).sum::<usize>() + c.large.len()).sum()
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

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

/// Rasterizes the triangles `ids` (in draw order) over the tile whose
/// top-left pixel is (`ox`, `oy`), handing every covered pixel to `sink`.
///
/// The front faces go first, then the back faces: of a closed mesh, these
/// lie behind the front faces, and, with the front faces' depths stored,
/// most are found hidden a block at a time ([`FragmentSink::hidden`]) and
/// never rasterized. The sink's depth test then takes fragments in any
/// order ([`super::output::depth_test_in_any_order`]), so the pixels are
/// those of GL's draw order, ties included.
#[inline(always)]
pub fn rasterize_tile<S: FragmentSink>(triangles: &Triangles, ids: &[u32], ox: i32, oy: i32, sink: &mut S) {
    sink.begin_tile();
    let mut backs = false;
    for &id in ids {
        let back = triangles.coverage(id).back;
        backs |= back;
        if !back {
            rasterize_triangle(triangles, id, ox, oy, sink);
        }
    }
    if backs {
        for &id in ids {
            if triangles.coverage(id).back {
                rasterize_triangle(triangles, id, ox, oy, sink);
            }
        }
    }
}

/// One triangle of [`rasterize_tile`].
#[inline(always)]
fn rasterize_triangle<S: FragmentSink>(triangles: &Triangles, id: u32, ox: i32, oy: i32, sink: &mut S) {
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
fn small_triangle<S: FragmentSink>(t: &Coverage, id: u32, r: [i32; 4], ox: i32, oy: i32, sink: &mut S) {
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
                let depth = z[0] + l1 * z[1] + l2 * z[2];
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
fn large_triangle<S: FragmentSink>(t: &Coverage, id: u32, r: [i32; 4], ox: i32, oy: i32, sink: &mut S) {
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
    let z_fall = (zx * (BLOCK - 1) as f32).min(0.0) + (zy * (BLOCK - 1) as f32).min(0.0);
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
fn column_mask(bx: i32, lo: i32, hi: i32) -> M8 {
    // (x − lo) | (hi − x) is negative exactly outside: its sign, spread
    // over the lane and inverted
    crate::lanes::M(std::array::from_fn(|i| {
        let x = bx + i as i32;
        !((((x - lo) | (hi - x)) >> 31) as u32)
    }))
}

/// The part `b` of the block at column `bx` that lies inside the triangle
/// (its columns in `columns`): λ and depth in lanes, no edge tests.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn full_block<S: FragmentSink>(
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
        let depth = z[0] + l1 * z[1] + l2 * z[2];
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
fn partial_block<S: FragmentSink>(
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
            let depth = z[0] + l1 * z[1] + l2 * z[2];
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
fn span<S: FragmentSink>(t: &Coverage, id: u32, r: [i32; 4], ox: i32, oy: i32, sink: &mut S) {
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
    pub depth: [f32; TILE * TILE],
    pub triangle: [u32; TILE * TILE],
    pub lambda1: [f32; TILE * TILE],
    pub lambda2: [f32; TILE * TILE],
    pub object: [u32; TILE * TILE],
    pub varyings: [[f32; TILE * TILE]; VARYINGS],
    /// Clip-space w (the depth along the view axis): with the pixel's ray
    /// it gives the fragment's world position, for point and spot lights.
    /// Written only when `want_w` is set.
    pub w: [f32; TILE * TILE],
    pub want_w: bool,
    /// Every depth is 1.0 (no fragment): the fused pass leaves the buffer
    /// so, which saves clearing it. Whatever writes `depth` other than
    /// through the rasterizer must set it to false.
    pub depth_is_clear: bool,
}

/// Bytes of one tile's working buffers (one per thread).
pub const TILE_BUFFER_BYTES: usize = std::mem::size_of::<TileFragments>();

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
            f.object[k] = tri.object & !FLAT_NORMAL;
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
/// triangle and λ: [`interpolate_tile`], with AVX2 where the CPU has it.
pub fn interpolate(triangles: &Triangles, f: &mut TileFragments) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU has AVX2, checked just above.
        unsafe { avx2::interpolate_tile(triangles, f) };
        return;
    }
    interpolate_tile(triangles, f);
}

/// Rasterizes a whole tile: coverage and the depth test, then the varyings
/// of the fragments that won; with AVX2 where the CPU has it.
pub fn resolve_tile(triangles: &Triangles, ids: &[u32], ox: i32, oy: i32, out: &mut TileFragments) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU has AVX2, checked just above.
        unsafe {
            avx2::rasterize_tile(triangles, ids, ox, oy, out);
            avx2::interpolate_tile(triangles, out);
        }
        return;
    }
    rasterize_tile(triangles, ids, ox, oy, out);
    interpolate_tile(triangles, out);
}

/// Coverage and the depth test of a whole tile, without the varyings
/// (for the fused pass, which interpolates as it shades).
///
/// # Safety
/// The CPU must support AVX2.
#[cfg(target_arch = "x86_64")]
pub unsafe fn rasterize_tile_avx2(triangles: &Triangles, ids: &[u32], ox: i32, oy: i32, out: &mut TileFragments) {
    avx2::rasterize_tile(triangles, ids, ox, oy, out);
}

/// The same rasterizer, depth test and interpolation written with AVX2
/// intrinsics: the compiler's own vectorization of the lane loops above is
/// poor here (it chooses masked stores, which are slow on many CPUs). Same
/// operations in the same order, so the same bits; `tests/rasterizer.rs`
/// compares the two.
#[cfg(target_arch = "x86_64")]
pub mod avx2 {
    use std::arch::x86_64::*;

    use super::*;

    /// The depth test of eight pixels at a time; in draw order (plain
    /// GL_LESS) or not (`.2`: the back faces' pass).
    struct Sink<'a>(&'a mut TileFragments, &'a mut HiddenTest, bool);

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
    #[inline(always)]
    unsafe fn blend_store(p: *mut f32, value: __m256, keep: __m256) {
        let old = _mm256_load_ps(p);
        std::ptr::write_volatile(p as *mut __m256, _mm256_blendv_ps(old, value, keep));
    }

    /// GL_LESS on eight pixels from `k` (a multiple of 8), and the write of
    /// those that pass; `any_order`: as
    /// [`super::super::output::depth_test_in_any_order`], for fragments
    /// that may come before others drawn earlier.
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
        assert!(k.is_multiple_of(LANES) && k + LANES <= TILE * TILE);
        let depth = out.depth.as_mut_ptr().add(k);
        let stored = _mm256_load_ps(depth);
        let mut nearer = _mm256_cmp_ps::<_CMP_LT_OQ>(z, stored);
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

    /// [`super::interpolate_tile`], eight pixels at a time: for each group,
    /// once per distinct triangle among its fragments (mostly one or two),
    /// a = base + λ1·d1 + λ2·d2 in all lanes, kept where it applies, then
    /// each varying times w = 1/a₀, as `Interpolants::interpolate` does.
    #[target_feature(enable = "avx2")]
    pub(super) unsafe fn interpolate_tile(triangles: &Triangles, f: &mut TileFragments) {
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
            let mut object = _mm256_setzero_ps();
            // w, or 1 in the lanes of flat normals (kept as they are)
            let mut normal_w = _mm256_setzero_ps();
            while left != 0 {
                let id = f.triangle[k + left.trailing_zeros() as usize];
                let mine = _mm256_castsi256_ps(_mm256_cmpeq_epi32(ids, _mm256_set1_epi32(id as i32)));
                left &= !_mm256_movemask_ps(mine);
                let tri = triangles.interpolants(id);
                let [base, d1, d2] = &tri.attrs;
                for j in 0..9 {
                    let v = _mm256_add_ps(_mm256_set1_ps(base[j]), _mm256_mul_ps(l1, _mm256_set1_ps(d1[j])));
                    let v = _mm256_add_ps(v, _mm256_mul_ps(l2, _mm256_set1_ps(d2[j])));
                    a[j] = _mm256_blendv_ps(a[j], v, mine);
                }
                let id_bits = (tri.object & !FLAT_NORMAL) as i32;
                object = _mm256_blendv_ps(object, _mm256_castsi256_ps(_mm256_set1_epi32(id_bits)), mine);
                if tri.flat_normal() {
                    normal_w = _mm256_or_ps(normal_w, mine);
                }
            }
            let w = _mm256_div_ps(_mm256_set1_ps(1.0), a[0]);
            let normal_w = _mm256_blendv_ps(w, _mm256_set1_ps(1.0), normal_w);
            if f.want_w {
                _mm256_store_ps(f.w.as_mut_ptr().add(k), w);
            }
            _mm256_store_ps(f.object.as_mut_ptr().add(k) as *mut f32, object);
            for j in 0..VARYINGS {
                let w = if j < 3 { normal_w } else { w };
                _mm256_store_ps(f.varyings[j].as_mut_ptr().add(k), _mm256_mul_ps(a[j + 1], w));
            }
        }
    }

    /// Slack on a triangle's least depth for the rounding of the depth
    /// interpolated at its pixels (window depth lies in [0, 1]; the
    /// rounding is below 10⁻⁶).
    const DEPTH_SLACK: f32 = 1.0 / 65536.0;

    /// Triangles wholly behind what a tile holds, found before they are
    /// rasterized: per 8×8 block an upper bound of the depths stored
    /// there. Depths only ever fall, so a bound once true stays true; the
    /// blocks a triangle wrote are marked, and their bound is tightened
    /// (recomputed from the depths) when a later triangle asks.
    struct HiddenTest {
        bound: [f32; 64],
        stale: u64,
    }

    impl HiddenTest {
        fn new() -> HiddenTest {
            // every stored depth is at most 1.0, the clear value
            HiddenTest { bound: [1.0; 64], stale: 0 }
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

        #[inline(always)]
        fn written(&mut self, b: [i32; 4]) {
            self.stale |= Self::bits(b);
        }

        /// Every pixel of `t` in blocks `b` fails GL_LESS: its least depth
        /// is no nearer than any depth stored there. (Exact: a triangle is
        /// only left out when none of its fragments would pass.)
        #[inline(always)]
        unsafe fn behind(&mut self, out: &TileFragments, b: [i32; 4], t: &Coverage) -> bool {
            // the nearest vertex: z[1], z[2] are differences to vertex 0
            let least = t.z[0] + t.z[1].min(0.0).min(t.z[2]) - DEPTH_SLACK;
            for by in b[1]..=b[3] {
                for bx in b[0]..=b[2] {
                    if !self.block_behind(out, (by * 8 + bx) as usize, least) {
                        return false;
                    }
                }
            }
            true
        }

        /// Every depth stored in block `i` is at or nearer than `least`.
        #[inline(always)]
        unsafe fn block_behind(&mut self, out: &TileFragments, i: usize, least: f32) -> bool {
            if least >= self.bound[i] {
                return true;
            }
            if self.stale & (1 << i) != 0 {
                self.stale &= !(1 << i);
                let k = i / 8 * BLOCK as usize * TILE + i % 8 * BLOCK as usize;
                let mut m = _mm256_load_ps(out.depth.as_ptr().add(k));
                for row in 1..BLOCK as usize {
                    m = _mm256_max_ps(m, _mm256_load_ps(out.depth.as_ptr().add(k + row * TILE)));
                }
                let m = _mm_max_ps(_mm256_castps256_ps128(m), _mm256_extractf128_ps::<1>(m));
                let m = _mm_max_ps(m, _mm_movehl_ps(m, m));
                let m = _mm_max_ss(m, _mm_shuffle_ps::<1>(m, m));
                self.bound[i] = _mm_cvtss_f32(m);
            }
            least >= self.bound[i]
        }
    }

    /// How many triangles ahead the rasterizer asks for a triangle's data:
    /// far enough for memory to answer before it is needed.
    const PREFETCH_AHEAD: usize = 8;

    /// [`super::rasterize_tile`] on a CPU with AVX2.
    ///
    /// # Safety
    /// The CPU must support AVX2.
    #[target_feature(enable = "avx2")]
    pub unsafe fn rasterize_tile(triangles: &Triangles, ids: &[u32], ox: i32, oy: i32, out: &mut TileFragments) {
        out.begin_tile();
        let mut hidden = HiddenTest::new();
        // the front faces, then the back faces (see super::rasterize_tile),
        // whose ids the first pass lists (or, past BACKS of them, counts:
        // the second pass then looks through them all again)
        let mut backs = Backs { ids: [0; BACKS], count: 0 };
        rasterize_faces::<false, BACKS>(triangles, ids, ox, oy, out, &mut hidden, &mut backs);
        if backs.count > BACKS {
            rasterize_faces::<true, BACKS>(triangles, ids, ox, oy, out, &mut hidden, &mut backs);
        } else if backs.count > 0 {
            let listed = &backs.ids[..backs.count];
            rasterize_faces::<true, 0>(triangles, listed, ox, oy, out, &mut hidden, &mut Backs { ids: [], count: 0 });
        }
    }

    /// How many back faces of a tile [`rasterize_tile`] lists.
    const BACKS: usize = 1024;

    /// Back faces met in the front faces' pass.
    struct Backs<const N: usize> {
        ids: [u32; N],
        count: usize,
    }

    /// [`rasterize_tile`]'s front faces (`ANY_ORDER` false), listing the
    /// back faces among `ids` in `backs`, or its back faces.
    #[target_feature(enable = "avx2")]
    unsafe fn rasterize_faces<const ANY_ORDER: bool, const N: usize>(
        triangles: &Triangles,
        ids: &[u32],
        ox: i32,
        oy: i32,
        out: &mut TileFragments,
        hidden: &mut HiddenTest,
        backs: &mut Backs<N>,
    ) {
        let any_order = ANY_ORDER;
        let tile = [ox, oy, ox + TILE as i32 - 1, oy + TILE as i32 - 1];
        for (n, &id) in ids.iter().enumerate() {
            if let Some(&ahead) = ids.get(n + PREFETCH_AHEAD) {
                // a triangle's data is rarely in cache yet
                _mm_prefetch::<_MM_HINT_T0>(triangles.coverage(ahead) as *const Coverage as *const i8);
                // and what interpolation will read of it (two cache lines)
                let i = triangles.interpolants(ahead) as *const Interpolants as *const i8;
                _mm_prefetch::<_MM_HINT_T0>(i);
                _mm_prefetch::<_MM_HINT_T0>(i.add(64));
            }
            let t = triangles.coverage(id);
            if t.back != any_order {
                if !ANY_ORDER {
                    if let Some(slot) = backs.ids.get_mut(backs.count) {
                        *slot = id;
                    }
                    backs.count += 1;
                }
                continue;
            }
            let b = t.bbox();
            let r = [b[0].max(tile[0]), b[1].max(tile[1]), b[2].min(tile[2]), b[3].min(tile[3])];
            if r[0] > r[2] || r[1] > r[3] {
                continue;
            }
            let blocks = [(r[0] - ox) / BLOCK, (r[1] - oy) / BLOCK, (r[2] - ox) / BLOCK, (r[3] - oy) / BLOCK];
            if !t.small {
                large_triangle(t, id, r, ox, oy, &mut Sink(out, hidden, any_order));
                hidden.written(blocks);
                continue;
            }
            if hidden.behind(out, blocks, t) {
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
                // z0 + λ1·dz1 + λ2·dz2, in the scalar order
                let depth = _mm256_add_ps(_mm256_add_ps(z[0], _mm256_mul_ps(l1, z[1])), _mm256_mul_ps(l2, z[2]));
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
