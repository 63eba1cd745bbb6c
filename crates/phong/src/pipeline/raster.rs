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
//! its centre (x + 0.5, y + 0.5), or zero on an edge the fill rule includes,
//! so a pixel on an edge shared by two triangles is drawn by exactly one.
//!
//! **Interpolation.** `λ_i = E_i / (E_0 + E_1 + E_2)` are the screen-space
//! barycentric coordinates. Depth is interpolated linearly in screen space,
//! as GL does; every varying is interpolated perspective-correctly:
//!
//! ```text
//! a = Σ λ_i a_i / w_i  ÷  Σ λ_i / w_i
//! ```
//!
//! **Tiles.** Triangles are binned to the 64×64 tiles their bounding boxes
//! touch, in draw order, so tiles can be rasterized independently (in
//! parallel) and each tile's depth and colour stay in cache.

use super::vertex::{ClipVertex, Varyings};

/// Sub-pixel precision: window coordinates are snapped to 1/256 pixel, as
/// Mesa's llvmpipe does.
pub const SUBPIXEL_BITS: u32 = 8;
const ONE: i64 = 1 << SUBPIXEL_BITS;
const HALF: i64 = ONE / 2;

/// Edge of a screen tile, in pixels.
pub const TILE: usize = 64;

/// Largest |window coordinate| the fixed-point format takes, in pixels; the
/// clipper's guard band keeps every vertex within it.
pub const MAX_COORD: f32 = 32768.0;

/// A triangle ready to rasterize: edge functions, bounding box and the
/// per-vertex values to interpolate.
#[derive(Clone, Copy, Debug)]
pub struct Triangle {
    /// Pixels `x0..=x1`, `y0..=y1`, already clamped to the viewport.
    pub bbox: [i32; 4],
    /// Edge function coefficients at fixed-point sample positions; `c` holds
    /// the fill-rule bias.
    pub a: [i64; 3],
    pub b: [i64; 3],
    pub c: [i64; 3],
    /// 1 / (E_0 + E_1 + E_2), the same at every point.
    pub inv_area: f32,
    /// Window depth at each vertex.
    pub z: [f32; 3],
    /// 1 / w at each vertex.
    pub inv_w: [f32; 3],
    /// Each vertex's varyings divided by its w.
    pub varyings: [Varyings; 3],
    /// Which draw call (object) it came from.
    pub object: u32,
}

impl Triangle {
    /// The edge functions at the centre of pixel (x, y).
    #[inline]
    pub fn edges_at(&self, x: i32, y: i32) -> [i64; 3] {
        let (sx, sy) = (x as i64 * ONE + HALF, y as i64 * ONE + HALF);
        [0, 1, 2].map(|i| self.a[i] * sx + self.b[i] * sy + self.c[i])
    }

    /// Screen-space barycentric coordinates from edge function values.
    #[inline]
    pub fn barycentrics(&self, e: [i64; 3]) -> [f32; 3] {
        e.map(|e| e as f32 * self.inv_area)
    }

    /// Window depth at barycentrics `l`: linear in screen space.
    #[inline]
    pub fn depth(&self, l: [f32; 3]) -> f32 {
        l[0] * self.z[0] + l[1] * self.z[1] + l[2] * self.z[2]
    }

    /// The perspective-correct varyings at barycentrics `l`.
    #[inline]
    pub fn interpolate(&self, l: [f32; 3]) -> Varyings {
        let one_over_w = l[0] * self.inv_w[0] + l[1] * self.inv_w[1] + l[2] * self.inv_w[2];
        let sum = self.varyings[0] * l[0] + self.varyings[1] * l[1] + self.varyings[2] * l[2];
        sum * (1.0 / one_over_w)
    }
}

/// A vertex in window coordinates, after the perspective divide.
#[derive(Clone, Copy, Debug)]
struct WindowVertex {
    x: i64,
    y: i64,
    z: f32,
    inv_w: f32,
    varyings: Varyings,
}

/// The viewport transform of one clip-space vertex.
#[inline]
fn to_window(v: &ClipVertex, width: u32, height: u32) -> WindowVertex {
    let inv_w = 1.0 / v.position.w;
    let (xn, yn, zn) = (v.position.x * inv_w, v.position.y * inv_w, v.position.z * inv_w);
    let xw = (xn + 1.0) * (width as f32 * 0.5);
    let yw = (1.0 - yn) * (height as f32 * 0.5);
    let snap = |c: f32| (c.clamp(-MAX_COORD, MAX_COORD) * ONE as f32).round_ties_even() as i64;
    WindowVertex { x: snap(xw), y: snap(yw), z: (zn * 0.5 + 0.5).clamp(0.0, 1.0), inv_w, varyings: v.varyings * inv_w }
}

/// Triangle setup for the polygon `poly` (a triangle, or what clipping left
/// of one) of draw call `object`: fans it into triangles and appends those
/// that cover a pixel centre's worth of area to `out`.
pub fn setup_polygon(poly: &[ClipVertex], object: u32, width: u32, height: u32, out: &mut Vec<Triangle>) {
    if poly.len() < 3 {
        return;
    }
    let first = to_window(&poly[0], width, height);
    let mut prev = to_window(&poly[1], width, height);
    for v in &poly[2..] {
        let next = to_window(v, width, height);
        if let Some(t) = setup_triangle([first, prev, next], object, width, height) {
            out.push(t);
        }
        prev = next;
    }
}

fn setup_triangle(mut v: [WindowVertex; 3], object: u32, width: u32, height: u32) -> Option<Triangle> {
    // Twice the signed area; winding does not matter (nothing is culled),
    // so make it positive by swapping two vertices.
    let area2 = (v[1].x - v[0].x) * (v[2].y - v[0].y) - (v[2].x - v[0].x) * (v[1].y - v[0].y);
    if area2 == 0 {
        return None;
    }
    // In a y-down frame, a positive area2 means the vertices run clockwise
    // on screen; that is the orientation the edge functions below assume.
    if area2 < 0 {
        v.swap(1, 2);
    }
    // Bounding box in pixels whose centres may be covered.
    let min_x = v.iter().map(|p| p.x).min()?;
    let max_x = v.iter().map(|p| p.x).max()?;
    let min_y = v.iter().map(|p| p.y).min()?;
    let max_y = v.iter().map(|p| p.y).max()?;
    // pixel x is a candidate when min ≤ x·256 + 128 ≤ max
    let first_px = |lo: i64| (lo - HALF + ONE - 1).div_euclid(ONE);
    let last_px = |hi: i64| (hi - HALF).div_euclid(ONE);
    let x0 = first_px(min_x).max(0);
    let x1 = last_px(max_x).min(width as i64 - 1);
    let y0 = first_px(min_y).max(0);
    let y1 = last_px(max_y).min(height as i64 - 1);
    if x0 > x1 || y0 > y1 {
        return None;
    }
    let mut a = [0i64; 3];
    let mut b = [0i64; 3];
    let mut c = [0i64; 3];
    for i in 0..3 {
        // edge from P to Q, opposite vertex i
        let (p, q) = (&v[(i + 1) % 3], &v[(i + 2) % 3]);
        // E(X, Y) = (Q − P) × (S − P), positive toward vertex i
        a[i] = p.y - q.y;
        b[i] = q.x - p.x;
        c[i] = -(a[i] * p.x + b[i] * p.y);
        // Fill rule: coverage is tested as E ≥ 0 on edges that own the
        // samples lying on them, E > 0 (for integers, E − 1 ≥ 0) on the others.
        if !owns_samples_on_it(a[i], b[i]) {
            c[i] -= 1;
        }
    }
    let total = area2.abs() as f64;
    Some(Triangle {
        bbox: [x0 as i32, y0 as i32, x1 as i32, y1 as i32],
        a,
        b,
        c,
        inv_area: (1.0 / total) as f32,
        z: [v[0].z, v[1].z, v[2].z],
        inv_w: [v[0].inv_w, v[1].inv_w, v[2].inv_w],
        varyings: [v[0].varyings, v[1].varyings, v[2].varyings],
        object,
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

/// The triangles of each screen tile, in draw order.
#[derive(Clone, Debug, Default)]
pub struct Bins {
    pub tiles_x: usize,
    pub tiles_y: usize,
    bins: Vec<Vec<u32>>,
}

impl Bins {
    /// Empties the bins for a `width` × `height` frame, keeping their memory.
    pub fn reset(&mut self, width: u32, height: u32) {
        self.tiles_x = (width as usize).div_ceil(TILE);
        self.tiles_y = (height as usize).div_ceil(TILE);
        self.bins.resize_with(self.tiles_x * self.tiles_y, Vec::new);
        self.bins.truncate(self.tiles_x * self.tiles_y);
        self.bins.iter_mut().for_each(Vec::clear);
    }

    /// Adds triangle `index` to every tile its bounding box touches.
    pub fn insert(&mut self, index: u32, t: &Triangle) {
        let [x0, y0, x1, y1] = t.bbox.map(|c| c as usize / TILE);
        for ty in y0..=y1 {
            for tx in x0..=x1 {
                self.bins[ty * self.tiles_x + tx].push(index);
            }
        }
    }

    pub fn tile(&self, tx: usize, ty: usize) -> &[u32] {
        &self.bins[ty * self.tiles_x + tx]
    }
}

/// No triangle covers this pixel.
pub const NO_TRIANGLE: u32 = u32::MAX;

/// The visibility of one tile: for each pixel, the nearest triangle so far
/// and its depth.
pub struct TileVisibility {
    pub depth: [f32; TILE * TILE],
    pub triangle: [u32; TILE * TILE],
}

impl TileVisibility {
    pub fn new() -> Box<TileVisibility> {
        Box::new(TileVisibility { depth: [1.0; TILE * TILE], triangle: [NO_TRIANGLE; TILE * TILE] })
    }

    /// Clears to depth 1.0 (glClearDepth's default) and no triangle.
    pub fn clear(&mut self) {
        self.depth.fill(1.0);
        self.triangle.fill(NO_TRIANGLE);
    }
}

/// Rasterizes the triangles `ids` (in that order) over the tile whose
/// top-left pixel is (`ox`, `oy`), calling `fragment(k, id, z)` for every
/// covered pixel: `k` its index in the tile (row-major, `TILE` wide), `id`
/// the triangle, `z` its window depth there.
#[inline]
pub fn rasterize_tile<F: FnMut(usize, u32, f32)>(
    triangles: &[Triangle],
    ids: &[u32],
    ox: i32,
    oy: i32,
    mut fragment: F,
) {
    let tile_x1 = ox + TILE as i32 - 1;
    let tile_y1 = oy + TILE as i32 - 1;
    for &id in ids {
        let t = &triangles[id as usize];
        let x0 = t.bbox[0].max(ox);
        let x1 = t.bbox[2].min(tile_x1);
        let y0 = t.bbox[1].max(oy);
        let y1 = t.bbox[3].min(tile_y1);
        if x0 > x1 || y0 > y1 {
            continue;
        }
        let step = t.a.map(|a| a * ONE);
        let mut row = t.edges_at(x0, y0);
        for y in y0..=y1 {
            let mut e = row;
            let line = (y - oy) as usize * TILE;
            for x in x0..=x1 {
                if (e[0] | e[1] | e[2]) >= 0 {
                    let z = t.depth(t.barycentrics(e));
                    fragment(line + (x - ox) as usize, id, z);
                }
                e[0] += step[0];
                e[1] += step[1];
                e[2] += step[2];
            }
            for (r, b) in row.iter_mut().zip(t.b) {
                *r += b * ONE;
            }
        }
    }
}

/// The depth test of a whole tile: keeps, per pixel, the nearest fragment.
///
/// The fragment shader writes no depth, so, as GL allows, depth is tested
/// before shading ("early z"): each pixel is then shaded once, for the
/// fragment that won, and the image is the one shading every fragment
/// would give.
pub fn resolve_visibility(triangles: &[Triangle], ids: &[u32], ox: i32, oy: i32, vis: &mut TileVisibility) {
    rasterize_tile(triangles, ids, ox, oy, |k, id, z| {
        if super::output::depth_test(z, vis.depth[k]) {
            vis.depth[k] = z;
            vis.triangle[k] = id;
        }
    });
}
