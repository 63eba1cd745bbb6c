//! Fragment stage: the chapter's per-fragment lighting shader, run once per
//! covered pixel.
//!
//! ```text
//! n = normalize(v_normal)    v = normalize(v_view)    l = normalize(lightDir)
//! m_d = texture(s_tex0, v_texCoord).rgb
//! fragColor = max(n·l, 0) s_d ⊗ m_d + max(r·v, 0)^sh s_s ⊗ m_s + s_a ⊗ m_a + m_e
//! ```
//!
//! The interpolated normal and view vector are shorter than 1 between
//! vertices, hence the normalisations; `l` was normalised once with the scene.

use glam::Vec3;

use super::output::to_unorm8;
use super::raster::{TileVisibility, Triangles, NO_TRIANGLE, TILE};
use super::vertex::Varyings;
use crate::lanes::{F8, LANES, V8};
use crate::lighting::{self, Light, Material, Terms};
use crate::texture::{Filter, Texture};

/// What one draw call's fragments are shaded with: the fragment shader's
/// uniforms and sampler.
#[derive(Clone, Copy, Debug)]
pub struct FragmentUniforms<'a> {
    pub material: &'a Material,
    /// `s_tex0`; `None` uses `material.diffuse` as m_d.
    pub texture: Option<&'a Texture>,
    pub filter: Filter,
    pub lights: &'a [Light],
    pub terms: Terms,
}

/// The fragment shader for one fragment: its colour before clamping.
#[inline]
pub fn shade_fragment(u: &FragmentUniforms, f: &Varyings) -> Vec3 {
    // A zero vector has no direction; GLSL's normalize would give NaN, and
    // zero is the defined answer here (no diffuse, no specular).
    let n = f.normal.normalize_or_zero();
    let v = f.view.normalize_or_zero();
    let m_d = match u.texture {
        Some(t) => t.sample(f.uv, u.filter),
        None => u.material.diffuse,
    };
    lighting::phong(n, v, m_d, u.material, u.lights, u.terms)
}

/// Where a tile's pixels are in the framebuffer band being written.
#[derive(Clone, Copy, Debug)]
pub struct TileTarget {
    /// Left pixel column of the tile.
    pub ox: usize,
    /// Width of the framebuffer, in pixels.
    pub width: usize,
    /// Pixels of the tile inside the framebuffer.
    pub tile_w: usize,
    pub tile_h: usize,
}

/// The fragment stage of one tile: every pixel the visibility pass kept is
/// interpolated, shaded eight at a time and written as 8-bit RGB to `band`
/// (the framebuffer rows of this row of tiles).
///
/// The lanes run as AVX2 where the CPU has it, checked once per call.
pub fn shade_tile(
    uniforms: &[FragmentUniforms],
    triangles: &Triangles,
    vis: &TileVisibility,
    target: TileTarget,
    band: &mut [u8],
) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU has AVX2, checked just above.
        unsafe { shade_tile_avx2(uniforms, triangles, vis, target, band) };
        return;
    }
    shade_tile_lanes(uniforms, triangles, vis, target, band);
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn shade_tile_avx2(
    uniforms: &[FragmentUniforms],
    triangles: &Triangles,
    vis: &TileVisibility,
    target: TileTarget,
    band: &mut [u8],
) {
    shade_tile_lanes(uniforms, triangles, vis, target, band);
}

/// Up to eight fragments of one draw call, gathered for shading.
struct Batch {
    /// 1/w and the varyings over w, one `F8` per value.
    attrs: [F8; 9],
    /// Byte offset of each lane's pixel in the band.
    dest: [usize; LANES],
    len: usize,
    object: u32,
}

#[inline(always)]
fn shade_tile_lanes(
    uniforms: &[FragmentUniforms],
    triangles: &Triangles,
    vis: &TileVisibility,
    target: TileTarget,
    band: &mut [u8],
) {
    let mut batch = Batch { attrs: [F8::splat(0.0); 9], dest: [0; LANES], len: 0, object: 0 };
    for y in 0..target.tile_h {
        for x in 0..target.tile_w {
            let k = y * TILE + x;
            let id = vis.triangle[k];
            if id == NO_TRIANGLE {
                continue;
            }
            let t = triangles.interpolants(id);
            if batch.len > 0 && t.object != batch.object {
                shade_batch(&uniforms[batch.object as usize], &mut batch, band);
            }
            batch.object = t.object;
            let a = t.at([vis.lambda1[k], vis.lambda2[k]]);
            for (lane, value) in batch.attrs.iter_mut().zip(a) {
                lane.0[batch.len] = value;
            }
            batch.dest[batch.len] = (y * target.width + target.ox + x) * 3;
            batch.len += 1;
            if batch.len == LANES {
                shade_batch(&uniforms[batch.object as usize], &mut batch, band);
            }
        }
    }
    if batch.len > 0 {
        shade_batch(&uniforms[batch.object as usize], &mut batch, band);
    }
}

/// The fragment shader on a batch, then the output merge's colour write.
#[inline(always)]
fn shade_batch(u: &FragmentUniforms, batch: &mut Batch, band: &mut [u8]) {
    let n = batch.len;
    // unused lanes repeat lane 0, so every lane computes something finite
    for a in batch.attrs.iter_mut() {
        for i in n..LANES {
            a.0[i] = a.0[0];
        }
    }
    let a = &batch.attrs;
    let w = F8::splat(1.0) / a[0];
    let normal = V8 { x: a[1], y: a[2], z: a[3] }.scale(w);
    let view = V8 { x: a[4], y: a[5], z: a[6] }.scale(w);
    let m_d = match u.texture {
        None => V8::splat(u.material.diffuse),
        Some(t) => {
            let (s, tc) = (a[7] * w, a[8] * w);
            let mut m = V8::default();
            for i in 0..LANES {
                let c = t.sample(glam::Vec2::new(s.0[i], tc.0[i]), u.filter);
                (m.x.0[i], m.y.0[i], m.z.0[i]) = (c.x, c.y, c.z);
            }
            m
        }
    };
    let colour =
        lighting::phong_lanes(normal.normalize_or_zero(), view.normalize_or_zero(), m_d, u.material, u.lights, u.terms);
    for i in 0..n {
        let d = batch.dest[i];
        band[d] = to_unorm8(colour.x.0[i]);
        band[d + 1] = to_unorm8(colour.y.0[i]);
        band[d + 2] = to_unorm8(colour.z.0[i]);
    }
    batch.len = 0;
}
