//! The Phong lighting model of the chapter, as pure functions.
//!
//! ```text
//! colour = max(n·l, 0) s_d ⊗ m_d  +  max(r·v, 0)^sh s_s ⊗ m_s  +  s_a ⊗ m_a  +  m_e
//!          \_____ diffuse _____/     \_______ specular _______/    ambient    emissive
//! r = 2n(n·l) − l
//! ```
//!
//! `⊗` is the component-wise product (glam's `Vec3 * Vec3`). Every vector is
//! in world space and unit length: the fragment stage normalises `n` and `v`,
//! the scene normalises `l` once.

use glam::Vec3;

use crate::lanes::{self, F, V};

/// The material of a surface: the `m_*` of the chapter, the `mat*` uniforms of
/// its fragment shader.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Material {
    /// m_d where the object has no texture (the texture, `s_tex0`, gives m_d
    /// otherwise).
    pub diffuse: Vec3,
    /// m_s, `matSpec`: usually grey, so the highlight takes the light's colour.
    pub specular: Vec3,
    /// m_a, `matAmbi`.
    pub ambient: Vec3,
    /// m_e, `matEmit`: light the surface gives off by itself.
    pub emissive: Vec3,
    /// sh, `matSh`: the larger, the tighter the highlight.
    pub shininess: f32,
}

impl Default for Material {
    /// The scene format's defaults.
    fn default() -> Self {
        Material {
            diffuse: Vec3::splat(0.8),
            specular: Vec3::splat(0.5),
            ambient: Vec3::splat(0.2),
            emissive: Vec3::ZERO,
            shininess: 32.0,
        }
    }
}

/// A directional light: the `src*` uniforms and `lightDir` of the shader.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Light {
    /// l, `lightDir`: unit vector from the surface TOWARD the light, the same
    /// for every point of the scene.
    pub direction: Vec3,
    /// s_d, `srcDiff`.
    pub diffuse: Vec3,
    /// s_s, `srcSpec`.
    pub specular: Vec3,
    /// s_a, `srcAmbi`.
    pub ambient: Vec3,
}

impl Light {
    /// A light whose direction is normalised here, as the shader's
    /// `normalize(lightDir)` does. `None` for a zero or non-finite direction.
    pub fn directional(direction: Vec3, diffuse: Vec3, specular: Vec3, ambient: Vec3) -> Option<Light> {
        let direction = direction.try_normalize()?;
        Some(Light { direction, diffuse, specular, ambient })
    }
}

/// Which of the four terms are summed: the chapter's figure shows each alone,
/// (a) to (d), and their sum (e).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Terms {
    pub diffuse: bool,
    pub specular: bool,
    pub ambient: bool,
    pub emissive: bool,
}

impl Terms {
    /// All four terms: the Phong model itself, figure (e).
    pub const ALL: Terms = Terms { diffuse: true, specular: true, ambient: true, emissive: true };
    pub const NONE: Terms = Terms { diffuse: false, specular: false, ambient: false, emissive: false };
    /// The names, in the chapter's order.
    pub const NAMES: [&'static str; 4] = ["diffuse", "specular", "ambient", "emissive"];

    /// The single term called `name`.
    pub fn only(name: &str) -> Option<Terms> {
        let mut t = Terms::NONE;
        match name {
            "diffuse" => t.diffuse = true,
            "specular" => t.specular = true,
            "ambient" => t.ambient = true,
            "emissive" => t.emissive = true,
            _ => return None,
        }
        Some(t)
    }

    /// Parses a comma list such as `diffuse,specular`.
    pub fn parse_list(list: &str) -> Result<Terms, String> {
        let mut t = Terms::NONE;
        for name in list.split(',').map(str::trim) {
            let one = Terms::only(name).ok_or_else(|| {
                format!("unknown term `{name}`: expected a comma list of diffuse, specular, ambient, emissive")
            })?;
            t = t.union(one);
        }
        Ok(t)
    }

    fn union(self, o: Terms) -> Terms {
        Terms {
            diffuse: self.diffuse || o.diffuse,
            specular: self.specular || o.specular,
            ambient: self.ambient || o.ambient,
            emissive: self.emissive || o.emissive,
        }
    }
}

impl Default for Terms {
    fn default() -> Self {
        Terms::ALL
    }
}

/// The reflection vector r = 2n(n·l) − l: l mirrored about n.
#[inline]
pub fn reflect(n: Vec3, l: Vec3) -> Vec3 {
    2.0 * n * n.dot(l) - l
}

/// Diffuse term, Lambert's law: max(n·l, 0) s_d ⊗ m_d. Independent of the viewer.
#[inline]
pub fn diffuse(n: Vec3, l: Vec3, s_d: Vec3, m_d: Vec3) -> Vec3 {
    n.dot(l).max(0.0) * s_d * m_d
}

/// Specular term: max(r·v, 0)^sh s_s ⊗ m_s.
///
/// `pow` is GLSL's, exp2(sh · log2 x) ([`crate::math::pow`]).
///
/// As in the chapter, it is not gated by n·l: a light behind the surface can
/// still give a highlight where r happens to point at the viewer.
#[inline]
pub fn specular(r: Vec3, v: Vec3, sh: f32, s_s: Vec3, m_s: Vec3) -> Vec3 {
    crate::math::pow(r.dot(v).max(0.0), sh) * s_s * m_s
}

/// Ambient term s_a ⊗ m_a: indirect light, the same from every direction.
#[inline]
pub fn ambient(s_a: Vec3, m_a: Vec3) -> Vec3 {
    s_a * m_a
}

/// Emissive term m_e: the light the surface emits itself.
#[inline]
pub fn emissive(m_e: Vec3) -> Vec3 {
    m_e
}

/// The Phong model: the sum of the selected terms over every light, with m_e
/// once. `n` and `v` must be unit vectors; `m_d` comes from the texture or the
/// material.
#[inline]
pub fn phong(n: Vec3, v: Vec3, m_d: Vec3, material: &Material, lights: &[Light], terms: Terms) -> Vec3 {
    let mut colour = Vec3::ZERO;
    for light in lights {
        let l = light.direction;
        if terms.diffuse {
            colour += diffuse(n, l, light.diffuse, m_d);
        }
        if terms.specular {
            colour += specular(reflect(n, l), v, material.shininess, light.specular, material.specular);
        }
        if terms.ambient {
            colour += ambient(light.ambient, material.ambient);
        }
    }
    if terms.emissive {
        colour += emissive(material.emissive);
    }
    colour
}

/// [`phong`] for N fragments at once (the fragment stage's SIMD path):
/// the same operations in the same order, lane by lane, so each lane's
/// result is bit for bit the scalar one.
#[inline(always)]
pub fn phong_lanes<const N: usize>(
    n: V<N>,
    v: V<N>,
    m_d: V<N>,
    material: &Material,
    lights: &[Light],
    terms: Terms,
) -> V<N> {
    let mut colour = V::splat(Vec3::ZERO);
    let zero = F::splat(0.0);
    for light in lights {
        let l = V::splat(light.direction);
        let n_dot_l = n.dot(l);
        if terms.diffuse {
            // max(n·l, 0) s_d ⊗ m_d
            colour = colour + V::splat(light.diffuse).scale(n_dot_l.max(zero)) * m_d;
        }
        if terms.specular {
            // r = 2n(n·l) − l;  max(r·v, 0)^sh s_s ⊗ m_s
            let r = n.scale(F::splat(2.0)).scale(n_dot_l) - l;
            let highlight = lanes::pow(r.dot(v).max(zero), F::splat(material.shininess));
            colour = colour + V::splat(light.specular).scale(highlight) * V::splat(material.specular);
        }
        if terms.ambient {
            colour = colour + V::splat(ambient(light.ambient, material.ambient));
        }
    }
    if terms.emissive {
        colour = colour + V::splat(emissive(material.emissive));
    }
    colour
}
