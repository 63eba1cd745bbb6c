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

use super::vertex::Varyings;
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
