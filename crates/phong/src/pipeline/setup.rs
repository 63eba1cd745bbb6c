//! Triangle setup: window coordinates, the edge functions and the fill
//! rule, and the planes every varying is interpolated on.
//!
//! After the divide by w, window coordinates are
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
//! `λ_i = E_i / (E_0 + E_1 + E_2)` are the screen-space barycentric
//! coordinates. Depth is interpolated linearly in screen space, as GL does;
//! every varying perspective-correctly:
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

use super::clip::ClipPlanes;
use super::vertex::{ClipVertex, Varyings};
use crate::options::Cull;
use crate::simd::Real;
/// Sub-pixel precision: window coordinates are snapped to 1/256 pixel, as
/// Mesa's llvmpipe does.
pub const SUBPIXEL_BITS: u32 = 8;
/// One pixel in fixed point.
pub const ONE: i64 = 1 << SUBPIXEL_BITS;
/// Half a pixel in fixed point: the pixel centre's offset.
pub const HALF: i64 = ONE / 2;

/// Edge of a screen tile, in pixels.
pub const TILE: usize = 64;
/// Edge of a block within a tile, in pixels.
pub(crate) const BLOCK: i32 = 8;

/// Largest vertex extent, in fixed point, of a triangle rasterized with
/// 32-bit edge functions: |a|, |b| ≤ 2¹⁴ and, inside the bounding box,
/// |E| ≤ (|a| + |b|) · 2¹⁴ < 2³⁰.
pub(crate) const SMALL_EXTENT: i64 = 64 * ONE;

/// Largest |window coordinate| the fixed-point format takes, in pixels; the
/// clipper's guard band keeps every vertex within it.
pub const MAX_COORD: f32 = 32768.0;

/// The values interpolated perspective-correctly, each divided by w:
/// 1/w itself, then `v_normal`, `v_view` and `v_texCoord`.
pub(crate) const ATTRS: usize = 9;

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
    /// The coefficients of Y (see `a`).
    pub b: [i32; 3],
    /// The constant terms, the fill rule's bias included (see `a`).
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
    /// tile's front faces (see [`super::raster::rasterize_tile`]).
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
    pub draw: u32,
}

impl Coverage {
    /// Pixels `x0..=x1`, `y0..=y1` the triangle may cover, within the
    /// viewport.
    #[inline(always)]
    pub fn bbox(&self) -> [i32; 4] {
        self.bbox.map(i32::from)
    }

    /// The window depth of its nearest vertex (z[1], z[2] are differences
    /// to vertex 0): none of its fragments lies nearer but for rounding.
    #[inline(always)]
    pub fn least_depth(&self) -> f32 {
        // (Real::min, a compare: f32::min is a library call on wasm32)
        self.z[0] + Real::min(Real::min(self.z[1], 0.0), self.z[2])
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
        plane_at(self.z[0], self.z[1], self.z[2], l[0], l[1])
    }
}

impl Interpolants {
    /// The draw call the triangle came from.
    #[inline(always)]
    pub fn draw_call(&self) -> u32 {
        draw_call(self.draw)
    }

    /// Whether the normal is the same at the three vertices, and so held
    /// in `attrs` as it is (not over w), with no differences.
    #[inline(always)]
    pub fn flat_normal(&self) -> bool {
        self.draw & FLAT_NORMAL != 0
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
            // kept by the chunk, where there are any: Triangles::colour
            colour: glam::Vec3::ZERO,
        }
    }

    /// The perspective-correct texture coordinate alone at (λ_1, λ_2): the
    /// `uv` of [`Interpolants::interpolate`], bit for bit, for those that
    /// need no other varying (the alpha test, per fragment).
    #[inline]
    pub fn uv(&self, l: [f32; 2]) -> glam::Vec2 {
        let [base, d1, d2] = &self.attrs;
        let a = |k: usize| plane_at(base[k], d1[k], d2[k], l[0], l[1]);
        glam::Vec2::new(a(7), a(8)) * (1.0 / a(0))
    }

    /// 1/w and the varyings over w at (λ_1, λ_2), linear in screen space.
    #[inline]
    pub fn at(&self, l: [f32; 2]) -> [f32; ATTRS] {
        let [base, d1, d2] = &self.attrs;
        std::array::from_fn(|k| plane_at(base[k], d1[k], d2[k], l[0], l[1]))
    }
}

/// A value linear in screen space at (λ_1, λ_2): a = a₀ + λ_1·d_1 + λ_2·d_2,
/// with a₀ its value at vertex 0 and d_1, d_2 its differences to vertices
/// 1 and 2; in any number of lanes. Every interpolation runs this, scalar
/// and SIMD alike (the varyings over w, 1/w, depth is the same sum).
#[inline(always)]
pub fn plane_at<T: Real>(a0: T, d1: T, d2: T, l1: T, l2: T) -> T {
    a0 + l1 * d1 + l2 * d2
}

// the sizes the memory estimate (crate::limits) and the cache lines assume
const _: () = assert!(std::mem::size_of::<Coverage>() == 80 && std::mem::size_of::<Interpolants>() == 112);
const _: () = assert!(std::mem::size_of::<ProjectedVertex>() == 64);

/// A vertex in window coordinates, after the perspective divide.
#[derive(Clone, Copy, Debug, Default)]
pub struct WindowVertex {
    /// x and y in fixed point: at most 2²³ in size (the guard band's
    /// MAX_COORD · ONE), so 32 bits; setup's products take 64.
    x: i32,
    y: i32,
    z: f32,
    /// 1/w and the varyings over w.
    attrs: [f32; ATTRS],
    /// The vertex colour over w (beyond the chapter; kept apart from
    /// `attrs`, which every draw call interpolates).
    colour: [f32; 3],
}

/// A vertex after the vertex stage, ready for setup: which clip planes it is
/// outside of and, when it is inside all, its window coordinates, so that
/// the perspective divide happens once per vertex, not once per triangle.
/// One cache line: setup reads the vertices in the mesh's index order,
/// which on a large mesh is mostly a miss each.
#[derive(Clone, Copy, Debug, Default)]
#[repr(align(64))]
pub struct ProjectedVertex {
    /// Which clip planes the vertex is outside of, one bit each.
    pub outcode: u32,
    /// The vertex in window coordinates.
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

/// What setup needs to know of a triangle's draw call.
#[derive(Clone, Copy, Debug, Default)]
pub struct Draw {
    /// The draw call (the scene's object index).
    pub call: u32,
    /// Which faces are culled.
    pub cull: Cull,
    /// Multisampling: keep triangles that cover a sample anywhere in a
    /// pixel, not only its centre.
    pub multisample: bool,
    /// Keep each triangle's vertex colour planes ([`Chunk::colours`]).
    pub colours: bool,
    /// Keep only each triangle's coverage, no interpolants: a shadow
    /// map's depth pass, which reads no varying (unless an alpha test
    /// reads the texture coordinates).
    pub coverage_only: bool,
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

/// The draw call of a triangle's `draw` word (its flags masked off).
#[inline(always)]
pub fn draw_call(draw: u32) -> u32 {
    draw & !(BACK_FACING | FLAT_NORMAL)
}

/// Whether a `draw` word's triangle faces away from the viewer.
#[inline(always)]
pub fn is_back_facing(draw: u32) -> bool {
    draw & BACK_FACING != 0
}

/// What a fragment keeps of its triangle's `draw` word: the draw call and
/// its facing ([`FLAT_NORMAL`] is interpolation's own).
#[inline(always)]
pub fn fragment_draw(draw: u32) -> u32 {
    draw & !FLAT_NORMAL
}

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
    set_up([&v[0].window, &v[1].window, &v[2].window], flat, draw, width, height, out);
}

/// [`setup_triangle`]'s coverage, then (unless the draw keeps coverage
/// alone) the interpolants, made flat ([`make_flat`]) with a `flat`
/// normal, and the colour planes where the draw keeps them, appended to
/// `out`. (The vertices by reference, and each part built only where it
/// is kept and right where it is pushed: copied by value, the vertices'
/// 216 bytes and the triangle's 228 were a fifth of setup's time on a
/// large mesh.)
#[inline(always)]
fn set_up(v: [&WindowVertex; 3], flat: Option<glam::Vec3>, draw: Draw, width: u32, height: u32, out: &mut Chunk) {
    let Some((coverage, v, call)) = setup_triangle(v, draw, width, height) else {
        return;
    };
    if draw.coverage_only {
        out.push_coverage(&coverage);
        return;
    }
    let mut interpolants = interpolants_of(v, call);
    if let Some(n) = flat {
        make_flat(&mut interpolants, n);
    }
    out.flat |= flat.is_some();
    if draw.colours {
        out.colours.push(colour_planes(v));
    }
    out.push(&coverage, &interpolants);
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
        ((c.clamp(-MAX_COORD, MAX_COORD) as f64 * ONE as f64 + MAGIC) - MAGIC) as i32
    };
    let f = &v.varyings;
    WindowVertex {
        x: snap(xw),
        y: snap(yw),
        z: (zn * 0.5 + 0.5).clamp(0.0, 1.0),
        attrs: [1.0, f.normal.x, f.normal.y, f.normal.z, f.view.x, f.view.y, f.view.z, f.uv.x, f.uv.y]
            .map(|a| a * inv_w),
        colour: f.colour.to_array().map(|c| c * inv_w),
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
        set_up([&first, &prev, &next], flat, draw, width, height, out);
        prev = next;
    }
}

/// A set-up triangle's interpolants where its normal is `n` at all three
/// vertices: `n` is kept as it is (not over w), with no differences, and
/// the triangle marked [`FLAT_NORMAL`].
#[inline(always)]
fn make_flat(i: &mut Interpolants, n: glam::Vec3) {
    i.draw |= FLAT_NORMAL;
    i.attrs[0][1..4].copy_from_slice(&n.to_array());
    // exactly 0, even for infinities
    i.attrs[1][1..4].fill(0.0);
    i.attrs[2][1..4].fill(0.0);
}

/// A triangle's coverage, its vertices in the order the coverage takes
/// them (two swapped where it was wound the other way) and its `draw`
/// word; `None` where it has no area, no pixel centre in its box, or is
/// culled.
#[inline(always)]
fn setup_triangle(
    mut v: [&WindowVertex; 3],
    draw: Draw,
    width: u32,
    height: u32,
) -> Option<(Coverage, [&WindowVertex; 3], u32)> {
    // Pixel x is a candidate when lo ≤ 256·x + 128 ≤ hi.
    let first_px = |lo: i64| (lo - HALF + ONE - 1).div_euclid(ONE);
    let last_px = |hi: i64| (hi - HALF).div_euclid(ONE);
    let mut xy = v.map(|v| [v.x as i64, v.y as i64]);
    let (lo_x, hi_x) = (xy[0][0].min(xy[1][0]).min(xy[2][0]), xy[0][0].max(xy[1][0]).max(xy[2][0]));
    let (lo_y, hi_y) = (xy[0][1].min(xy[1][1]).min(xy[2][1]), xy[0][1].max(xy[1][1]).max(xy[2][1]));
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
    let area2 = (xy[1][0] - xy[0][0]) * (xy[2][1] - xy[0][1]) - (xy[2][0] - xy[0][0]) * (xy[1][1] - xy[0][1]);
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
        xy.swap(1, 2);
    }
    let draw = draw.call | if back { BACK_FACING } else { 0 };
    let mut a = [0i64; 3];
    let mut b = [0i64; 3];
    let mut c = [0i64; 3];
    for i in 0..3 {
        // edge from P to Q, opposite vertex i: E = (Q − P) × (S − P)
        let ([px, py], [qx, qy]) = (xy[(i + 1) % 3], xy[(i + 2) % 3]);
        a[i] = py - qy;
        b[i] = qx - px;
        c[i] = -(a[i] * px + b[i] * py);
        // Fill rule: coverage is tested as E ≥ 0 on edges that own the
        // samples lying on them, E > 0 (for integers, E − 1 ≥ 0) on the
        // others.
        if !owns_samples_on_it(a[i], b[i]) {
            c[i] -= 1;
        }
    }
    let coverage = Coverage {
        bbox: [x0 as u16, y0 as u16, x1 as u16, y1 as u16],
        a: a.map(|a| a as i32),
        b: b.map(|b| b as i32),
        c,
        // (|area2| < 2⁵⁰: as a signed integer, converted exactly, as the
        // unsigned conversion would, in one instruction rather than four)
        inv_area: (1.0 / area2.abs() as f64) as f32,
        z: [v[0].z, v[1].z - v[0].z, v[2].z - v[0].z],
        small,
        back,
    };
    Some((coverage, v, draw))
}

/// The planes of 1/w and the varyings over w of a triangle with vertices
/// `v` (in its coverage's order) and `draw` word `draw`.
#[inline(always)]
fn interpolants_of(v: [&WindowVertex; 3], draw: u32) -> Interpolants {
    Interpolants { attrs: planes([&v[0].attrs, &v[1].attrs, &v[2].attrs]), draw }
}

/// The vertex colour over w of a triangle with vertices `v`, as
/// [`interpolants_of`] keeps the varyings.
#[inline(always)]
fn colour_planes(v: [&WindowVertex; 3]) -> [[f32; 3]; 3] {
    planes([&v[0].colour, &v[1].colour, &v[2].colour])
}

/// Values at a triangle's three vertices as planes: vertex 0's, and the
/// differences to vertices 1 and 2.
#[inline(always)]
#[allow(clippy::needless_range_loop)]
fn planes<const K: usize>(v: [&[f32; K]; 3]) -> [[f32; K]; 3] {
    // (plain loops: `array::from_fn`'s closure here was compiled out of
    // line, a call per value)
    let mut planes = [*v[0]; 3];
    for k in 1..3 {
        for j in 0..K {
            planes[k][j] = v[k][j] - v[0][j];
        }
    }
    planes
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
    /// Each triangle's edges and depth plane.
    pub coverage: Vec<Coverage>,
    /// Each triangle's varyings' planes.
    pub interpolants: Vec<Interpolants>,
    /// Whether some triangle has a [`FLAT_NORMAL`].
    pub flat: bool,
    /// Each triangle's index in its mesh, kept only where asked for
    /// (`Renderer::geometry` with `sources`: for `phong explain`).
    pub sources: Vec<u32>,
    /// Each triangle's vertex colour planes ([`colour_planes`]), kept
    /// where its draw call has vertex colours (empty otherwise).
    pub colours: Vec<[[f32; 3]; 3]>,
}

impl Chunk {
    /// Appends a set-up triangle. On x86-64 its 192 bytes go to memory
    /// with streaming stores, which do not first read the destination
    /// into the cache: a large mesh's setup writes megabytes that the
    /// cache could not keep anyway, and with the reads saved, two threads
    /// no longer share the memory bandwidth of one. [`Chunk::finish`] must
    /// follow before other threads read the chunk.
    #[inline]
    pub fn push(&mut self, coverage: &Coverage, interpolants: &Interpolants) {
        #[cfg(target_arch = "x86_64")]
        {
            stream_push(&mut self.coverage, coverage);
            stream_push(&mut self.interpolants, interpolants);
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            self.coverage.push(*coverage);
            self.interpolants.push(*interpolants);
        }
    }

    /// Appends a set-up triangle's coverage alone (a chunk of
    /// [`Draw::coverage_only`] triangles: its interpolants stay empty).
    #[inline]
    pub fn push_coverage(&mut self, c: &Coverage) {
        #[cfg(target_arch = "x86_64")]
        stream_push(&mut self.coverage, c);
        #[cfg(not(target_arch = "x86_64"))]
        self.coverage.push(*c);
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

    /// Empties the chunk, keeping its memory.
    pub fn clear(&mut self) {
        self.coverage.clear();
        self.interpolants.clear();
        self.sources.clear();
        self.colours.clear();
        self.flat = false;
    }

    /// Triangles in the chunk.
    pub fn len(&self) -> usize {
        self.coverage.len()
    }

    /// Whether the chunk has no triangle.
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
    /// The chunks, in draw order.
    pub chunks: Vec<Chunk>,
}

impl Triangles {
    /// Most triangles one chunk may hold.
    pub const CHUNK_CAPACITY: usize = 1 << 16;

    /// The coverage of triangle `id`.
    #[inline]
    pub fn coverage(&self, id: u32) -> &Coverage {
        &self.chunks[(id >> 16) as usize].coverage[(id & 0xffff) as usize]
    }

    /// Whether some triangle has a [`FLAT_NORMAL`].
    #[inline]
    pub fn any_flat(&self) -> bool {
        self.chunks.iter().any(|c| c.flat)
    }

    /// The interpolants of triangle `id`.
    #[inline]
    pub fn interpolants(&self, id: u32) -> &Interpolants {
        &self.chunks[(id >> 16) as usize].interpolants[(id & 0xffff) as usize]
    }

    /// An address in each cache line of triangle `id`'s coverage (80
    /// bytes: always two 64-byte lines) and interpolants (112 bytes: two
    /// or three), for a rasterizer to ask for them a few triangles ahead:
    /// each record's first and last byte, and the interpolants' 65th.
    /// (A chunk of coverage alone: the coverage's lines again.)
    #[inline(always)]
    pub fn lines(&self, id: u32) -> [*const u8; 5] {
        let (chunk, k) = (&self.chunks[(id >> 16) as usize], (id & 0xffff) as usize);
        let c = &chunk.coverage[k] as *const Coverage as *const u8;
        let cn = size_of::<Coverage>();
        let Some(i) = chunk.interpolants.get(k) else {
            return [c, c.wrapping_add(cn - 1), c, c, c];
        };
        let (i, i_n) = (i as *const Interpolants as *const u8, size_of::<Interpolants>());
        [c, c.wrapping_add(cn - 1), i, i.wrapping_add(64), i.wrapping_add(i_n - 1)]
    }

    /// Triangles set up.
    pub fn len(&self) -> usize {
        self.chunks.iter().map(Chunk::len).sum()
    }

    /// The perspective-correct vertex colour of triangle `id` at
    /// (λ_1, λ_2), as [`Interpolants::interpolate`] finds the varyings;
    /// `None` where its draw call has no vertex colours.
    #[inline]
    pub fn colour(&self, id: u32, l: [f32; 2]) -> Option<glam::Vec3> {
        let chunk = &self.chunks[(id >> 16) as usize];
        let [base, d1, d2] = chunk.colours.get((id & 0xffff) as usize)?;
        let i = &chunk.interpolants[(id & 0xffff) as usize];
        let w = 1.0 / plane_at(i.attrs[0][0], i.attrs[1][0], i.attrs[2][0], l[0], l[1]);
        let c: [f32; 3] = std::array::from_fn(|k| plane_at(base[k], d1[k], d2[k], l[0], l[1]) * w);
        Some(glam::Vec3::from(c))
    }

    /// Whether no triangle was set up.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The index in its mesh of triangle `id`, where the setup kept it
    /// ([`Chunk::sources`]).
    #[inline]
    pub fn source(&self, id: u32) -> Option<u32> {
        self.chunks[(id >> 16) as usize].sources.get((id & 0xffff) as usize).copied()
    }

    /// Every triangle's id and coverage, in draw order.
    pub fn iter(&self) -> impl Iterator<Item = (u32, &Coverage)> {
        self.chunks
            .iter()
            .enumerate()
            .flat_map(|(c, ch)| ch.coverage.iter().enumerate().map(move |(i, t)| (((c << 16) | i) as u32, t)))
    }
}
