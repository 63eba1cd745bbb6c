//! Beside the colour: what the fragment that won each pixel's depth test
//! was, as a G-buffer holds it (beyond the chapter: for datasets, and for
//! seeing the stages' values as images).
//!
//! ```text
//! depth     w, clip space: the distance along the view axis (+∞ where no fragment)
//! position  p = eye + w · ray(x, y)        the fragment stage's p
//! normal    n = normalize(v_normal)        after a normal map, flipped on a two-sided back face
//! object    the draw call                  (−1 where no fragment)
//! triangle  its index in the object's mesh (−1 where no fragment)
//! ```
//!
//! They come from the frame's own setup, fill rule and depth test, tile by
//! tile, as the colour does: the pixels with a fragment are exactly those
//! the colour image drew (with multisampling, the fragment at the pixel's
//! centre). Under Gouraud shading the varying `v_normal` carries the
//! vertex's light, not its normal, so those objects are set up anew with
//! Phong's varyings (the same triangles and coverage) for their n.

use rayon::prelude::*;

use super::fragment::{self, PixelRays, TileTarget};
use super::raster::{self, TileFragments};
use super::setup::{draw_call, TILE};
use super::{RenderOptions, Renderer};
use crate::options::Shading;
use crate::scene::Scene;
use crate::simd::Isa;

/// Which attachments to fill (the depth always is: it says where there is
/// a fragment).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Wanted {
    /// World-space p.
    pub position: bool,
    /// The n the fragment stage lit.
    pub normal: bool,
    /// The object and triangle.
    pub ids: bool,
}

/// Each pixel's winning fragment, row by row from the top (`width` ×
/// `height` entries; the arrays not [`Wanted`] are empty).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Attachments {
    /// Pixels across.
    pub width: u32,
    /// Pixels down.
    pub height: u32,
    /// Clip-space w, the depth along the view axis in scene units; +∞
    /// where no fragment is.
    pub depth: Vec<f32>,
    /// World-space position p; 0 where no fragment is.
    pub position: Vec<[f32; 3]>,
    /// The unit normal n the model was given (0 where no fragment is, and
    /// where n has no direction).
    pub normal: Vec<[f32; 3]>,
    /// The object (draw call, as `explain` counts them), −1 where none.
    pub object: Vec<i32>,
    /// The triangle's index in its object's mesh, −1 where none.
    pub triangle: Vec<i32>,
}

impl Attachments {
    /// Whether a fragment covers pixel `i` (row-major).
    pub fn covered(&self, i: usize) -> bool {
        self.depth[i].is_finite()
    }
}

impl Renderer {
    /// The attachments of `scene` rendered with `options`: its geometry set
    /// up anew with each triangle's mesh index kept, then every tile
    /// rasterized and its winners interpolated. It replaces the renderer's
    /// set-up triangles and bins, so [`Renderer::coverage`] of the frame
    /// must come before it.
    pub fn attachments(&mut self, scene: &Scene, options: &RenderOptions, wanted: Wanted) -> Attachments {
        self.attachments_of(scene, options, wanted, false)
    }

    /// One frame's colour (RGB, or RGBA with a transparent background as
    /// [`Renderer::render_rgba`] makes it) and its attachments. Where no
    /// object is Gouraud-shaded the colour's own set-up triangles (their
    /// sources kept) and bins serve the attachments too, so the geometry
    /// runs once.
    pub fn render_with_attachments(
        &mut self,
        scene: &Scene,
        options: &RenderOptions,
        wanted: Wanted,
        rgba: bool,
    ) -> (Vec<u8>, Attachments) {
        let gouraud = scene.objects.iter().any(|o| options.shading.unwrap_or(o.options.shading) == Shading::Gouraud);
        let kept = self.record_sources;
        self.record_sources = !gouraud;
        let colour = self.render_pixels(scene, options, rgba);
        self.record_sources = kept;
        (colour, self.attachments_of(scene, options, wanted, !gouraud))
    }

    /// [`Renderer::attachments`], the last frame's triangles and bins used
    /// as they are where `reuse` (they must be `scene`'s, sources kept).
    fn attachments_of(&mut self, scene: &Scene, options: &RenderOptions, wanted: Wanted, reuse: bool) -> Attachments {
        // each object's own shading, Gouraud's varyings replaced by Phong's
        let mut scene = scene.clone();
        for o in &mut scene.objects {
            let shading = options.shading.unwrap_or(o.options.shading);
            o.options.shading = if shading == Shading::Gouraud { Shading::Phong } else { shading };
        }
        let options = RenderOptions { shading: None, ..*options };
        let (width, height) = (scene.output.width as usize, scene.output.height as usize);
        if !reuse {
            self.geometry(&scene, &options, true);
            // (blended surfaces write no depth: not in the attachments)
            self.bin(scene.output.width, scene.output.height);
        }

        let pixels = width * height;
        let mut out = Attachments {
            width: scene.output.width,
            height: scene.output.height,
            depth: vec![f32::INFINITY; pixels],
            position: if wanted.position { vec![[0.0; 3]; pixels] } else { Vec::new() },
            normal: if wanted.normal { vec![[0.0; 3]; pixels] } else { Vec::new() },
            object: if wanted.ids { vec![-1; pixels] } else { Vec::new() },
            triangle: if wanted.ids { vec![-1; pixels] } else { Vec::new() },
        };
        let rays = PixelRays::new(&scene.camera, scene.output.width, scene.output.height);
        let uniforms = super::fragment_uniforms(&scene, &options, rays, None);
        let masks = super::alpha_masks(&scene, &options);
        let alpha_test = masks.as_deref().map(|masks| fragment::AlphaTest { masks });
        let isa = Isa::detect();
        let band = width * TILE;
        // a band of rows of tiles per task, each array cut the same way
        let bands = out
            .depth
            .chunks_mut(band)
            .zip(chunks_or_empty(&mut out.position, band))
            .zip(chunks_or_empty(&mut out.normal, band))
            .zip(chunks_or_empty(&mut out.object, band))
            .zip(chunks_or_empty(&mut out.triangle, band))
            .enumerate()
            .collect::<Vec<_>>();
        let (triangles, bins) = (&self.triangles, &self.bins);
        bands.into_par_iter().for_each(|(ty, ((((depth, position), normal), object), triangle))| {
            let mut scratch = super::bins::TileScratch::default();
            let mut fragments = TileFragments::new();
            for tx in 0..bins.tiles_x {
                let ids = bins.tile(tx, ty, &mut scratch);
                if ids.is_empty() {
                    continue;
                }
                let (ox, oy) = (tx * TILE, ty * TILE);
                let target = TileTarget { ox, oy, tile_w: TILE.min(width - ox), tile_h: TILE.min(height - oy) };
                let f = &mut *fragments;
                f.clear();
                f.want_w = true;
                raster::rasterize_tested(isa, triangles, ids, (ox as i32, oy as i32), alpha_test, f);
                raster::interpolate(isa, triangles, f);
                for y in 0..target.tile_h {
                    for x in 0..target.tile_w {
                        let k = y * TILE + x;
                        if f.depth[k] >= 1.0 {
                            continue;
                        }
                        let (px, py) = (ox + x, oy + y);
                        let i = y * width + px;
                        let w = f.w[k];
                        depth[i] = w;
                        if !position.is_empty() {
                            position[i] = rays.position(px as f32, py as f32, w).to_array();
                        }
                        let id = f.triangle[k];
                        if !normal.is_empty() {
                            let u = &uniforms[draw_call(f.draw[k]) as usize];
                            let v = |c: usize| f.varyings[c][k];
                            let v_normal = glam::Vec3::new(v(0), v(1), v(2));
                            let n = if u.normal_map.is_some() || u.two_sided {
                                // the fragment shader's own first half
                                let l = [f.lambda1[k], f.lambda2[k]];
                                let varyings = triangles.interpolants(id).interpolate(l);
                                let at = fragment::at_fragment(u, triangles, id, l, (px, py), w, varyings.normal);
                                match fragment::fragment_inputs(u, &varyings, &at) {
                                    fragment::Inputs::PerFragment(s) => glam::Vec3::from(s.n),
                                    fragment::Inputs::Gouraud { .. } => crate::math::normalize_vec3(v_normal),
                                }
                            } else {
                                crate::math::normalize_vec3(v_normal)
                            };
                            normal[i] = n.to_array();
                        }
                        if !object.is_empty() {
                            object[i] = draw_call(f.draw[k]) as i32;
                            triangle[i] = triangles.source(id).map_or(-1, |t| t as i32);
                        }
                    }
                }
            }
        });
        out
    }
}

/// `v` in chunks of `n`, or as many empty slices as needed where `v` is
/// empty (an attachment not wanted).
fn chunks_or_empty<T>(v: &mut [T], n: usize) -> Box<dyn Iterator<Item = &mut [T]> + '_> {
    if v.is_empty() {
        Box::new(std::iter::repeat_with(|| &mut [][..]))
    } else {
        Box::new(v.chunks_mut(n))
    }
}
