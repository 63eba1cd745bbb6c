//! What a frame costs, checked against the [`Limits`] before anything is
//! drawn: the counts of vertices and triangles, the image size, and an
//! estimate of the memory the stages need.

use crate::error::{Error, Result};
use crate::limits::{over, Limits, MAX_OUTPUT_SIZE};
use crate::scene::Scene;
use rayon::prelude::*;

/// Bytes per vertex held during a frame: the mesh's position, normal and
/// texture coordinate (32 B), the vertex stage's output (48 B) and the
/// projected vertex (64 B).
pub const BYTES_PER_VERTEX: u64 = 32 + 48 + 64;

/// Bytes per triangle: the mesh's indices (12 B), and once set up its
/// coverage and interpolation data (80 + 112 B) and its entries in the
/// tile bins (at most [`super::bins::MAX_BINNED_TILES`], each 4 B, or 16
/// for a back face: [`super::bins::BackFace`]).
pub const BYTES_PER_TRIANGLE: u64 =
    12 + 200 + (std::mem::size_of::<super::bins::BackFace>() * super::bins::MAX_BINNED_TILES) as u64;

/// Bytes per output pixel: the framebuffer (RGB8) and the PNG encoder's copy.
pub const BYTES_PER_PIXEL: u64 = 3 + 3;

/// What a frame of `scene` needs, in bytes, at most: per vertex, per
/// triangle and per pixel as the constants above say, plus the tiles'
/// working buffers. Clipping can split a triangle that crosses the near
/// plane or the guard band into up to seven, which this does not count:
/// such triangles are few in any scene a camera can see.
pub fn memory_estimate(scene: &Scene) -> u64 {
    let (vertices, triangles) = counts(scene);
    estimate(scene, vertices, triangles)
}

/// Checks a loaded scene (output size, vertex and triangle counts,
/// memory) before anything is drawn. `name` is the file it came from.
pub fn check_limits(limits: &Limits, scene: &Scene, name: &std::path::Path) -> Result<()> {
    let (w, h) = (scene.output.width, scene.output.height);
    if w == 0 || h == 0 || w > MAX_OUTPUT_SIZE || h > MAX_OUTPUT_SIZE {
        return Err(Error::input(name, format!("the image is {w}×{h}: expected 1 ..= {MAX_OUTPUT_SIZE} on each side")));
    }
    let (vertices, triangles) = counts(scene);
    let checks = [
        ("output-pixels", "pixels in the image", w as u64 * h as u64, limits.output_pixels),
        ("vertices", "vertices to draw", vertices, limits.vertices),
        ("triangles", "triangles to draw", triangles, limits.triangles),
        ("memory", "bytes of memory needed", estimate(scene, vertices, triangles), limits.memory),
    ];
    for (limit, what, value, max) in checks {
        over(name, limit, what, value, max)?;
    }
    // the vertex counts first: this walks the vertices
    over(name, "fragments", "pixels covered by the triangles, summed", covered_pixels(scene), limits.fragments)
}

/// The pixels the triangles of a frame of `scene` cover, summed over the
/// triangles: each one's area in the image (at most its bounding box's
/// part of the image; the whole image for one that crosses the plane of
/// the eye), culling not counted. A closed mesh in view covers about twice
/// its silhouette; a file of thousands of layers over one another covers
/// the image thousands of times, and so costs the rasterizer as much.
pub fn covered_pixels(scene: &Scene) -> u64 {
    let (w, h) = (scene.output.width as f64, scene.output.height as f64);
    let (view, proj) =
        (scene.camera.view_matrix(), scene.camera.projection_matrix(scene.output.width, scene.output.height));
    let total: f64 = scene
        .objects
        .iter()
        .map(|o| {
            // the vertex stage's own gl_Position matrix
            let m = super::vertex::Uniforms::new(o.world, view, proj, scene.camera.eye).world_view_proj;
            // window coordinates, or None behind the plane of the eye
            let window: Vec<Option<(f64, f64)>> = o
                .mesh
                .positions
                .par_iter()
                .map(|&p| {
                    let c = m * p.extend(1.0);
                    (c.w > 0.0).then(|| (((c.x / c.w) as f64 + 1.0) * 0.5 * w, ((c.y / c.w) as f64 + 1.0) * 0.5 * h))
                })
                .collect();
            o.mesh
                .triangles
                .par_chunks(4096)
                .map(|chunk| {
                    let mut total = 0f64;
                    for t in chunk {
                        let v = t.map(|i| window.get(i as usize).copied().flatten());
                        let [Some(a), Some(b), Some(c)] = v else {
                            if v.iter().any(Option::is_some) {
                                total += w * h; // crosses the eye's plane
                            }
                            continue;
                        };
                        let area = ((b.0 - a.0) * (c.1 - a.1) - (c.0 - a.0) * (b.1 - a.1)).abs() / 2.0;
                        let x = (a.0.min(b.0).min(c.0).max(0.0), a.0.max(b.0).max(c.0).min(w));
                        let y = (a.1.min(b.1).min(c.1).max(0.0), a.1.max(b.1).max(c.1).min(h));
                        let boxed = (x.1 - x.0).max(0.0) * (y.1 - y.0).max(0.0);
                        if area.is_finite() {
                            total += area.min(boxed);
                        }
                    }
                    total
                })
                // summed in order, so that the total is the same for any
                // number of threads
                .collect::<Vec<f64>>()
                .into_iter()
                .sum::<f64>()
        })
        .sum();
    total.min(u64::MAX as f64) as u64
}

/// [`memory_estimate`] with the counts already made. Shadows add their
/// maps (5 B a texel: the depth along the axis and its bound,
/// [`super::shadow::Blocks::texels`]; six faces for a point light)
/// and the maps' own pass, which holds the casters' vertices and
/// triangles a second time.
fn estimate(scene: &Scene, vertices: u64, triangles: u64) -> u64 {
    let pixels = scene.output.width as u64 * scene.output.height as u64;
    let tiles = rayon::current_num_threads() as u64 * super::raster::TILE_BUFFER_BYTES as u64;
    let shadowing = scene.lights.iter().filter(|l| l.shadow.is_on()).take(crate::lighting::MAX_SHADOWED_LIGHTS);
    let texels = shadowing
        .map(|l| {
            let faces = if l.kind == crate::lighting::LightKind::Point { 6 } else { 1 };
            faces * (l.shadow.resolution as u64).pow(2)
        })
        .fold(0u64, u64::saturating_add);
    let pass = if texels > 0 {
        vertices.saturating_mul(BYTES_PER_VERTEX).saturating_add(triangles.saturating_mul(BYTES_PER_TRIANGLE))
    } else {
        0
    };
    vertices
        .saturating_mul(BYTES_PER_VERTEX)
        .saturating_add(triangles.saturating_mul(BYTES_PER_TRIANGLE))
        .saturating_add(pixels.saturating_mul(BYTES_PER_PIXEL))
        .saturating_add(tiles)
        .saturating_add(texels.saturating_mul(5))
        .saturating_add(pass)
}

/// Vertices and triangles drawn per frame.
fn counts(scene: &Scene) -> (u64, u64) {
    scene.objects.iter().fold((0u64, 0u64), |(v, t), o| {
        (v.saturating_add(o.mesh.positions.len() as u64), t.saturating_add(o.mesh.triangles.len() as u64))
    })
}
