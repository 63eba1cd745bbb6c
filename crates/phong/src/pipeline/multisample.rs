//! Multisampling (beyond the chapter: `[output] samples = 2 | 4 | 8`):
//! coverage and depth per sample, shading once per pixel per triangle,
//! resolved by averaging.
//!
//! ```text
//! sample s of pixel (x, y):  E_i at (x + ½ + dx_s, y + ½ + dy_s)   covered when all E_i pass the fill rule
//!                            z_s = z_0 + λ_1 Δz_1 + λ_2 Δz_2 at the sample, GL_LESS per sample
//! pixel colour:              Σ_t (samples won by t / S) · colour_t   colour_t shaded once, at the pixel centre
//! ```
//!
//! The sample positions are the standard pattern (Direct3D's, Mesa's) in
//! GL's window coordinates, whose y axis points up: mirrored in y against
//! the image rows phong walks down. (Taken in y-down rows, as Direct3D
//! has them, the 4-sample image differs from llvmpipe's by 54 dB against
//! 68 dB here.) As in GL without `centroid`, a triangle's varyings are taken at
//! the pixel centre even when only an off-centre sample is covered.
//!
//! Coverage is tested plainly, edge functions in i64 per sample, one
//! triangle at a time. Shading goes through the fragment stage's SIMD path:
//! each pixel's main triangle (the one with the most samples) is shaded for
//! the whole tile at once, as without multisampling, and only edge pixels
//! shade their other triangles one by one. The resolve averages the 8-bit
//! sample values, as a GL multisample resolve does.

use glam::Vec3;

use super::bins::TileFaces;
use super::fragment::{self, AlphaTest, FragmentUniforms, TileTarget};
use super::output::{depth_test, to_rgb8, TileRows};
use super::raster::{interpolate, TileFragments};
use super::setup::{Triangles, ONE, TILE};
use super::vertex::Varyings;
use crate::simd::Isa;

/// Sample offsets from the pixel centre, in 1/16 pixel, in image rows (y
/// down): the standard positions of GL's y-up window, mirrored.
pub fn sample_offsets(samples: u32) -> &'static [(i64, i64)] {
    match samples {
        2 => &[(4, -4), (-4, 4)],
        4 => &[(-2, 6), (6, 2), (-6, -2), (2, -6)],
        8 => &[(1, 3), (-1, -3), (5, -1), (-3, 5), (-5, -5), (-7, 1), (3, -7), (7, 7)],
        _ => &[(0, 0)],
    }
}

/// The per-sample depth and winning triangle of one tile, and the
/// fragments its pixels' main triangles give.
pub struct SampleBuffers {
    depth: Vec<f32>,
    triangle: Vec<u32>,
    fragments: Box<TileFragments>,
    /// Pixels covered by more than their main triangle: tile index, and
    /// (triangle, samples won) with the count of the rest.
    edges: Vec<Edge>,
}

struct Edge {
    k: usize,
    won: [(u32, u32); 8],
    distinct: usize,
    empty: u32,
}

impl SampleBuffers {
    /// Buffers for `samples` samples a pixel.
    pub fn new(samples: u32) -> SampleBuffers {
        let n = samples as usize * TILE * TILE;
        SampleBuffers { depth: vec![1.0; n], triangle: vec![0; n], fragments: TileFragments::new(), edges: Vec::new() }
    }
}

/// Every sample of `target` that triangle `id` covers: `sample(i, z)` with
/// `i` = (tile pixel index) · samples + the sample's number and `z` its
/// depth there.
///
/// With an alpha test, a masked triangle's pixels are tested at their
/// centre first (as GL runs the shader, and its `discard`, once per pixel):
/// a discarded pixel gets none of its samples.
#[inline]
fn each_sample(
    triangles: &Triangles,
    id: u32,
    samples: u32,
    target: TileTarget,
    alpha_test: Option<AlphaTest>,
    mut sample: impl FnMut(usize, f32),
) {
    let offsets = sample_offsets(samples);
    let s_count = offsets.len();
    let (ox, oy) = (target.ox as i64, target.oy as i64);
    let c = triangles.coverage(id);
    let bbox = c.bbox();
    let x0 = (bbox[0] as i64).max(ox);
    let x1 = (bbox[2] as i64).min(ox + target.tile_w as i64 - 1);
    let y0 = (bbox[1] as i64).max(oy);
    let y1 = (bbox[3] as i64).min(oy + target.tile_h as i64 - 1);
    if x0 > x1 || y0 > y1 {
        return;
    }
    // E_i at a sample = E_i at the pixel centre + a_i dx + b_i dy; from
    // one pixel to the next, E_i grows by a_i (in x) or b_i (in y) · ONE
    let (a, b) = (c.a.map(|a| a as i64), c.b.map(|b| b as i64));
    let mut shift = [[0i64; 3]; 8];
    for (s, &(dx, dy)) in offsets.iter().enumerate() {
        shift[s] = [0, 1, 2].map(|i| a[i] * dx * (ONE / 16) + b[i] * dy * (ONE / 16));
    }
    let mut row = c.edges_at(x0 as i32, y0 as i32);
    for y in y0..=y1 {
        let mut e = row;
        for x in x0..=x1 {
            let k = ((y - oy) as usize * TILE + (x - ox) as usize) * s_count;
            let discarded = alpha_test.is_some_and(|t| !t.keeps(triangles, id, c.barycentrics(e)));
            for (s, d) in shift[..s_count].iter().enumerate().filter(|_| !discarded) {
                let es = [e[0] + d[0], e[1] + d[1], e[2] + d[2]];
                if es[0] < 0 || es[1] < 0 || es[2] < 0 {
                    continue;
                }
                let (l1, l2) = (es[1] as f32 * c.inv_area, es[2] as f32 * c.inv_area);
                sample(k + s, super::setup::plane_at(c.z[0], c.z[1], c.z[2], l1, l2));
            }
            for i in 0..3 {
                e[i] += a[i] * ONE;
            }
        }
        for i in 0..3 {
            row[i] += b[i] * ONE;
        }
    }
}

/// How many of each pixel's samples some fragment of `ids` covers, nearer
/// than the cleared depth (GL_LESS against 1.0): `counts[k]` for tile pixel
/// `k`, with `depth` (samples · TILE² floats) as room. The alpha of a
/// transparent background.
pub fn covered_samples(
    triangles: &Triangles,
    ids: TileFaces,
    samples: u32,
    target: TileTarget,
    alpha_test: Option<AlphaTest>,
    depth: &mut [f32],
    counts: &mut [u8],
) {
    let s_count = sample_offsets(samples).len();
    depth.fill(1.0);
    for id in ids.front.iter().copied().chain(ids.back_ids()) {
        each_sample(triangles, id, samples, target, alpha_test, |i, z| depth[i] = depth[i].min(z));
    }
    for (k, count) in counts.iter_mut().enumerate() {
        *count = depth[k * s_count..(k + 1) * s_count].iter().filter(|&&z| z < 1.0).count() as u8;
    }
}

/// Rasterizes, shades and resolves one tile with `samples` samples a pixel.
#[allow(clippy::too_many_arguments)]
pub fn render_tile(
    isa: Isa,
    uniforms: &[FragmentUniforms],
    triangles: &Triangles,
    ids: TileFaces,
    samples: u32,
    target: TileTarget,
    background: Vec3,
    want_w: bool,
    alpha_test: Option<AlphaTest>,
    buffers: &mut SampleBuffers,
    rows: &mut TileRows,
) {
    let s_count = sample_offsets(samples).len();
    buffers.depth.fill(1.0);
    // coverage and depth, sample by sample, triangles in draw order
    for id in ids.in_draw_order() {
        each_sample(triangles, id, samples, target, alpha_test, |i, z| {
            if depth_test(z, buffers.depth[i]) {
                buffers.depth[i] = z;
                buffers.triangle[i] = id;
            }
        });
    }
    // each pixel's main triangle, at its centre, as one tile of fragments
    let f = &mut buffers.fragments;
    f.clear();
    f.depth_is_clear = false; // written below
    f.want_w = want_w;
    buffers.edges.clear();
    for ty in 0..target.tile_h {
        for tx in 0..target.tile_w {
            let k = ty * TILE + tx;
            let mut won: [(u32, u32); 8] = [(0, 0); 8];
            let mut distinct = 0;
            let mut empty = 0;
            for s in 0..s_count {
                if buffers.depth[k * s_count + s] >= 1.0 {
                    empty += 1;
                    continue;
                }
                let id = buffers.triangle[k * s_count + s];
                match won[..distinct].iter_mut().find(|(t, _)| *t == id) {
                    Some((_, n)) => *n += 1,
                    None => {
                        won[distinct] = (id, 1);
                        distinct += 1;
                    }
                }
            }
            if distinct == 0 {
                continue; // the clear colour is already there
            }
            // the one with the most samples (of equal counts, the first found)
            let main = (1..distinct).fold(0, |m, i| if won[i].1 > won[m].1 { i } else { m });
            won.swap(0, main);
            let id = won[0].0;
            let c = triangles.coverage(id);
            let l = c.barycentrics(c.edges_at((target.ox + tx) as i32, (target.oy + ty) as i32));
            (f.depth[k], f.triangle[k], f.lambda1[k], f.lambda2[k]) = (0.0, id, l[0], l[1]);
            if distinct > 1 || empty > 0 {
                buffers.edges.push(Edge { k, won, distinct, empty });
            }
        }
    }
    interpolate(isa, triangles, f);
    fragment::shade_tile(isa, uniforms, triangles, f, target, rows);
    // the resolve, where a pixel's samples are not all its main triangle's
    let clear = to_rgb8(background);
    for e in &buffers.edges {
        let (tx, ty) = (e.k % TILE, e.k / TILE);
        let (row, i) = (rows.row(ty), tx * 3);
        let main = [row[i], row[i + 1], row[i + 2]];
        let mut sum = [0u32; 3];
        let mut add = |rgb: [u8; 3], n: u32| sum.iter_mut().zip(rgb).for_each(|(s, c)| *s += c as u32 * n);
        add(main, e.won[0].1);
        add(clear, e.empty);
        for &(id, n) in &e.won[1..e.distinct] {
            let (x, y) = ((target.ox + tx) as i64, (target.oy + ty) as i64);
            add(to_rgb8(shade_at_centre(uniforms, triangles, id, x, y)), n);
        }
        let s = s_count as u32;
        let row = rows.row(ty);
        for c in 0..3 {
            row[i + c] = ((sum[c] + s / 2) / s) as u8;
        }
    }
}

/// Triangle `id` shaded at the centre of pixel (x, y), clamped to [0, 1]
/// after the output transform (what a sample of an 8-bit framebuffer holds).
fn shade_at_centre(uniforms: &[FragmentUniforms], triangles: &Triangles, id: u32, x: i64, y: i64) -> Vec3 {
    let (c, tri) = (triangles.coverage(id), triangles.interpolants(id));
    let e = c.edges_at(x as i32, y as i32);
    let l = c.barycentrics(e);
    let u = &uniforms[tri.draw_call() as usize];
    let mut v: Varyings = tri.interpolate(l);
    // the vertex colour, kept by the chunk where the draw call has them
    v.colour = triangles.colour(id, l).unwrap_or_default();
    let w = 1.0 / tri.at(l)[0];
    let at = fragment::at_fragment(u, triangles, id, l, (x as usize, y as usize), w, v.normal);
    let colour = fragment::shade_fragment(u, &v, &at);
    let colour = if u.output.is_identity() { colour } else { u.output.apply(colour) };
    // NaN → 0, as the 8-bit conversion does
    colour.max(Vec3::ZERO).min(Vec3::ONE)
}
