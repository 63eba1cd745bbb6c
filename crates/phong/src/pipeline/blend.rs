//! Output merge for blended surfaces (glTF `alphaMode` BLEND, an MTL's
//! `d` below 1): GL's `glBlendFunc(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA)`.
//!
//! ```text
//! c = α · src + (1 − α) · dst          per pixel, in the framebuffer's 8 bits
//! α = opacity factor × texture alpha   at the fragment's texture coordinate
//! ```
//!
//! The opaque draw calls are drawn first, as the tile's other stages draw
//! them; then the blended ones, back to front by the centre of each one's
//! bounding box in view space (three.js's rule: the renderer's draw order,
//! [`super::Renderer::geometry_from`]), and each one's triangles in the
//! mesh's order, one triangle at a time: a fragment is depth-tested
//! against the opaque surfaces (GL_LESS) but writes no depth, so that what
//! lies behind a blended surface still shows through it, and a blended
//! surface behind another blends first. `src` is the fragment's colour as
//! it would be written opaque (the same fragment stage), `dst` what the
//! pixel holds. A pixel's transmittance Π(1 − α) is kept for the alpha of
//! a transparent background (GL's `glBlendFuncSeparate(SRC_ALPHA,
//! ONE_MINUS_SRC_ALPHA, ONE, ONE_MINUS_SRC_ALPHA)` alpha: 1 − (1 − a)·Π(1 − α)).

use super::bins::TileFaces;
use super::fragment::{self, FragmentUniforms, TileTarget};
use super::output::TileRows;
use super::raster::{self, FragmentSink, TileFragments};
use super::setup::{draw_call, Triangles, TILE};
use crate::options::Filter;
use crate::simd::Isa;
use crate::texture::Opacity;

/// `src` over `dst` with opacity `alpha`, as GL blends into an 8-bit
/// framebuffer: α·src + (1 − α)·dst, rounded to the nearest (ties to even).
#[inline]
pub fn over(src: [u8; 3], dst: [u8; 3], alpha: f32) -> [u8; 3] {
    std::array::from_fn(|c| {
        let v = alpha * src[c] as f32 + (1.0 - alpha) * dst[c] as f32;
        v.round_ties_even().clamp(0.0, 255.0) as u8
    })
}

/// The order `scene`'s draw calls are drawn in, seen by its camera: the
/// opaque ones in the scene's order, then the blended ones back to front
/// by their bounding box's centre in view space (ties in the scene's
/// order). The GPU backend draws in the same order.
pub fn draw_order(scene: &crate::Scene) -> Vec<usize> {
    order(scene, scene.camera.view_matrix())
}

/// [`draw_order`] seen through `view`.
pub(crate) fn order(scene: &crate::Scene, view: glam::DMat4) -> Vec<usize> {
    let mut order: Vec<usize> = (0..scene.objects.len()).collect();
    if !scene.objects.iter().any(|o| o.maps.opacity.is_some()) {
        return order;
    }
    let depth = |o: usize| {
        let ob = &scene.objects[o];
        let (lo, hi) = ob.mesh.bounds().unwrap_or_default();
        let centre = ob.world.transform_point3(((lo + hi) * 0.5).as_dvec3());
        // view space looks down −z: the farthest has the least z
        view.transform_point3(centre).z
    };
    let blended = |o: usize| scene.objects[o].maps.opacity.is_some();
    order.sort_by(|&a, &b| match (blended(a), blended(b)) {
        (false, false) => std::cmp::Ordering::Equal,
        (false, true) => std::cmp::Ordering::Less,
        (true, false) => std::cmp::Ordering::Greater,
        (true, true) => depth(a).total_cmp(&depth(b)),
    });
    order
}

/// Each draw call's opacity and filter, or `None` where no object of the
/// scene is blended.
pub(crate) fn opacities<'a>(
    scene: &'a crate::Scene,
    options: &super::RenderOptions,
) -> Option<Vec<Option<(&'a Opacity, Filter)>>> {
    super::per_draw(scene, options, |o| o.maps.opacity.as_deref())
}

/// A tile's working buffers for its blended triangles.
pub(crate) struct Layer {
    /// One triangle's fragments that pass the depth test.
    fragments: Box<TileFragments>,
    /// Their colours, as written opaque.
    colours: Vec<u8>,
}

impl Layer {
    pub(crate) fn new() -> Layer {
        Layer { fragments: TileFragments::new(), colours: vec![0; TILE * TILE * 3] }
    }
}

/// What the blend needs of the frame.
pub(crate) struct Blend<'a> {
    pub isa: Isa,
    pub uniforms: &'a [FragmentUniforms<'a>],
    pub triangles: &'a Triangles,
    pub opacities: &'a [Option<(&'a Opacity, Filter)>],
}

impl Blend<'_> {
    /// Blends the triangles `ids`, in draw order, over the tile `rows`,
    /// whose opaque fragments (their depths) are `opaque`; `transmittance`
    /// (per tile pixel, from 1) is multiplied by each fragment's 1 − α.
    ///
    /// Triangles are gathered into one layer while none covers a pixel an
    /// earlier one in it covers (so that blending them together is
    /// blending them one after another), and each layer is shaded and
    /// blended at once: a closed mesh's triangles rarely overlap their
    /// neighbours in the mesh's order.
    pub(crate) fn tile(
        &self,
        ids: TileFaces,
        opaque: &TileFragments,
        target: TileTarget,
        rows: &mut TileRows,
        layer: &mut Layer,
        transmittance: &mut [f32],
    ) {
        let (ox, oy) = (target.ox as i32, target.oy as i32);
        layer.fragments.clear();
        layer.fragments.want_w = opaque.want_w;
        let mut filled = false;
        for id in ids.in_draw_order() {
            // a pixel of this triangle already in the layer: blend the layer first
            let mut probe = Probe { layer: &layer.fragments, opaque: &opaque.depth, hit: false };
            raster::rasterize_tile(self.triangles, TileFaces::one(&id), ox, oy, &mut probe);
            if probe.hit {
                self.flush(layer, target, rows, transmittance);
                filled = false;
            }
            // GL_LESS against the opaque surfaces; no depth written
            let mut write = Write { layer: &mut layer.fragments, opaque: &opaque.depth, any: false };
            raster::rasterize_tile(self.triangles, TileFaces::one(&id), ox, oy, &mut write);
            filled |= write.any;
        }
        if filled {
            self.flush(layer, target, rows, transmittance);
        }
    }

    /// Shades the layer's fragments, blends them over `rows`, and clears it.
    fn flush(&self, layer: &mut Layer, target: TileTarget, rows: &mut TileRows, transmittance: &mut [f32]) {
        let f = &mut *layer.fragments;
        raster::interpolate(self.isa, self.triangles, f);
        let mut src = TileRows::whole(&mut layer.colours, TILE, TILE);
        fragment::shade_tile(self.isa, self.uniforms, self.triangles, f, target, &mut src);
        for y in 0..target.tile_h {
            let k0 = y * TILE;
            if f.depth[k0..k0 + target.tile_w].iter().all(|&z| z >= 1.0) {
                continue;
            }
            let src = src.row(y);
            let dst = rows.row(y);
            for x in 0..target.tile_w {
                let k = k0 + x;
                if f.depth[k] >= 1.0 {
                    continue;
                }
                let Some((opacity, filter)) = self.opacities[draw_call(f.draw[k]) as usize] else { continue };
                let uv = glam::Vec2::new(f.varyings[6][k], f.varyings[7][k]);
                let alpha = opacity.at(uv, filter);
                let (s, d) = (&src[3 * x..3 * x + 3], &mut dst[3 * x..3 * x + 3]);
                let c = over([s[0], s[1], s[2]], [d[0], d[1], d[2]], alpha);
                d.copy_from_slice(&c);
                transmittance[k] *= 1.0 - alpha;
            }
        }
        f.depth_is_clear = false;
        f.clear();
    }
}

/// Whether a triangle covers, in front of the opaque surfaces, a pixel the
/// layer already holds.
struct Probe<'a> {
    layer: &'a TileFragments,
    opaque: &'a [f32],
    hit: bool,
}

impl FragmentSink for Probe<'_> {
    #[inline(always)]
    fn fragment(&mut self, k: usize, _id: u32, z: f32, _l: [f32; 2]) {
        self.hit |= z < self.opaque[k] && self.layer.depth[k] < 1.0;
    }
}

/// A triangle's fragments in front of the opaque surfaces, into the layer.
struct Write<'a> {
    layer: &'a mut TileFragments,
    opaque: &'a [f32],
    any: bool,
}

impl FragmentSink for Write<'_> {
    #[inline(always)]
    fn begin_tile(&mut self) {
        self.layer.depth_is_clear = false;
    }

    #[inline(always)]
    fn fragment(&mut self, k: usize, id: u32, z: f32, l: [f32; 2]) {
        if z < self.opaque[k] {
            let f = &mut *self.layer;
            f.depth[k] = z;
            f.triangle[k] = id;
            f.lambda1[k] = l[0];
            f.lambda2[k] = l[1];
            self.any = true;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn over_is_the_blend_equation_rounded_to_8_bits() {
        assert_eq!(over([200, 100, 0], [0, 100, 255], 0.5), [100, 100, 128]);
        assert_eq!(over([255, 255, 255], [0, 0, 0], 1.0), [255, 255, 255]);
        assert_eq!(over([255, 255, 255], [7, 8, 9], 0.0), [7, 8, 9]);
        // ties to even: 0.5 · 1 + 0.5 · 0 = 0.5 → 0; 0.5 · 3 = 1.5 → 2
        assert_eq!(over([1, 3, 5], [0, 0, 0], 0.5), [0, 2, 2]);
    }
}
