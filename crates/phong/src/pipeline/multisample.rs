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
//! The sample positions are the standard ones of Direct3D and most GL
//! drivers. As in GL without `centroid`, a triangle's varyings are taken at
//! the pixel centre even when only an off-centre sample is covered.
//!
//! This path is written for clarity, not speed: edge functions in i64 per
//! sample, one triangle at a time (the single-sample path in
//! [`super::raster`] is the fast one).

use glam::Vec3;

use super::fragment::{self, At, FragmentUniforms, TileTarget};
use super::output::{depth_test, to_rgb8};
use super::raster::{Triangles, BACK_FACING, HALF, ONE, TILE};
use super::vertex::Varyings;
use crate::texture::Filter;

/// Sample offsets from the pixel centre, in 1/16 pixel, y down.
pub fn sample_offsets(samples: u32) -> &'static [(i64, i64)] {
    match samples {
        2 => &[(4, 4), (-4, -4)],
        4 => &[(-2, -6), (6, -2), (-6, 2), (2, 6)],
        8 => &[(1, -3), (-1, 3), (5, 1), (-3, -5), (-5, 5), (-7, -1), (3, 7), (7, -7)],
        _ => &[(0, 0)],
    }
}

/// The per-sample depth and winning triangle of one tile.
pub struct SampleBuffers {
    depth: Vec<f32>,
    triangle: Vec<u32>,
}

impl SampleBuffers {
    pub fn new(samples: u32) -> SampleBuffers {
        let n = samples as usize * TILE * TILE;
        SampleBuffers { depth: vec![1.0; n], triangle: vec![0; n] }
    }
}

/// Rasterizes, shades and resolves one tile with `samples` samples a pixel.
#[allow(clippy::too_many_arguments)]
pub fn render_tile(
    uniforms: &[FragmentUniforms],
    triangles: &Triangles,
    ids: &[u32],
    samples: u32,
    target: TileTarget,
    background: Vec3,
    buffers: &mut SampleBuffers,
    band: &mut [u8],
) {
    let offsets = sample_offsets(samples);
    let s_count = offsets.len();
    buffers.depth.fill(1.0);
    let (ox, oy) = (target.ox as i64, target.oy as i64);
    // coverage and depth, sample by sample, triangles in draw order
    for &id in ids {
        let c = triangles.coverage(id);
        let x0 = (c.bbox[0] as i64).max(ox);
        let x1 = (c.bbox[2] as i64).min(ox + target.tile_w as i64 - 1);
        let y0 = (c.bbox[1] as i64).max(oy);
        let y1 = (c.bbox[3] as i64).min(oy + target.tile_h as i64 - 1);
        for y in y0..=y1 {
            for x in x0..=x1 {
                let k = ((y - oy) as usize * TILE + (x - ox) as usize) * s_count;
                for (s, &(dx, dy)) in offsets.iter().enumerate() {
                    let (sx, sy) = (x * ONE + HALF + dx * (ONE / 16), y * ONE + HALF + dy * (ONE / 16));
                    let e = [0, 1, 2].map(|i| c.a[i] as i64 * sx + c.b[i] as i64 * sy + c.c[i]);
                    if e.iter().any(|&e| e < 0) {
                        continue;
                    }
                    let (l1, l2) = (e[1] as f32 * c.inv_area, e[2] as f32 * c.inv_area);
                    let z = c.z[0] + l1 * c.z[1] + l2 * c.z[2];
                    if depth_test(z, buffers.depth[k + s]) {
                        buffers.depth[k + s] = z;
                        buffers.triangle[k + s] = id;
                    }
                }
            }
        }
    }
    // shade each (pixel, triangle) once and average
    for ty in 0..target.tile_h {
        for tx in 0..target.tile_w {
            let k = (ty * TILE + tx) * s_count;
            let mut won: [(u32, u32); 8] = [(0, 0); 8];
            let mut distinct = 0;
            let mut empty = 0;
            for s in 0..s_count {
                if buffers.depth[k + s] >= 1.0 {
                    empty += 1;
                    continue;
                }
                let id = buffers.triangle[k + s];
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
            let (x, y) = ((target.ox + tx) as i64, (target.oy + ty) as i64);
            let mut sum = background * empty as f32;
            for &(id, n) in &won[..distinct] {
                sum += shade_at_centre(uniforms, triangles, id, x, y) * n as f32;
            }
            let rgb = to_rgb8(sum / s_count as f32);
            let i = (ty * target.width + target.ox + tx) * 3;
            band[i..i + 3].copy_from_slice(&rgb);
        }
    }
}

/// Triangle `id` shaded at the centre of pixel (x, y), clamped to [0, 1]
/// after the output transform (what a sample of an 8-bit framebuffer holds).
fn shade_at_centre(uniforms: &[FragmentUniforms], triangles: &Triangles, id: u32, x: i64, y: i64) -> Vec3 {
    let (c, tri) = (triangles.coverage(id), triangles.interpolants(id));
    let e = c.edges_at(x as i32, y as i32);
    let l = c.barycentrics(e);
    let u = &uniforms[(tri.object & !BACK_FACING) as usize];
    let v: Varyings = tri.interpolate(l);
    let w = 1.0 / tri.at(l)[0];
    let (px, py) = (x as f32, y as f32);
    let needs_p = u.lights.iter().any(|l| !l.is_directional());
    let at = At {
        position: if needs_p { u.rays.position(px, py, w) } else { Vec3::ZERO },
        back_facing: tri.object & BACK_FACING != 0,
        lod: match (u.filter, u.texture) {
            (Filter::Trilinear, Some(t)) => fragment::level_of_detail_at(triangles, id, l, x as usize, y as usize, t),
            _ => 0.0,
        },
        tangents: u.normal_map.and_then(|_| fragment::cotangent_frame(triangles, &u.rays, id, l, (px, py), v.normal)),
    };
    let colour = fragment::shade_fragment(u, &v, &at);
    let colour = if u.output.is_identity() { colour } else { u.output.apply(colour) };
    // NaN → 0, as the 8-bit conversion does
    colour.max(Vec3::ZERO).min(Vec3::ONE)
}
