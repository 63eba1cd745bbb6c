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
//!
//! Beyond the chapter (each off by default, so the chapter's scenes compute
//! exactly the formula above): point and spot lights, whose l is
//! normalize(position − p) at each point p and whose three terms are scaled
//! by distance attenuation (and the spot's cone); the Blinn-Phong specular
//! max(n·h, 0)^sh with h = normalize(l + v); and gating the specular term by
//! n·l > 0.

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
    /// Which specular term (not the chapter's choice to make: it uses r·v).
    pub specular_model: SpecularModel,
    /// Whether the specular term is dropped where n·l ≤ 0. Off, as in the
    /// chapter: its formula lights highlights on surfaces facing away from
    /// the light when r happens to point at the viewer.
    pub gate_specular: bool,
}

/// The specular term's form.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum SpecularModel {
    /// max(r·v, 0)^sh, r = 2n(n·l) − l: the chapter's.
    #[default]
    Phong,
    /// max(n·h, 0)^sh, h = normalize(l + v): Blinn's, cheaper and wider.
    BlinnPhong,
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
            specular_model: SpecularModel::Phong,
            gate_specular: false,
        }
    }
}

/// A light: the `src*` uniforms and `lightDir` of the shader for the
/// chapter's directional light; point and spot lights add a position.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Light {
    pub kind: LightKind,
    /// Directional: l, `lightDir`, the unit vector from the surface TOWARD
    /// the light, the same everywhere. Spot: the unit axis of its cone,
    /// pointing from the light toward what it lights (GL_SPOT_DIRECTION).
    pub direction: Vec3,
    /// Point and spot: where the light is, in world space.
    pub position: Vec3,
    /// Point and spot: (constant, linear, quadratic); the light's terms are
    /// divided by constant + linear·d + quadratic·d² at distance d.
    pub attenuation: Vec3,
    /// Spot: cosines of the inner and outer cone half-angles. Inside the
    /// inner cone the light is full, outside the outer none, smoothly
    /// (smoothstep) between.
    pub cos_inner: f32,
    pub cos_outer: f32,
    /// s_d, `srcDiff`.
    pub diffuse: Vec3,
    /// s_s, `srcSpec`.
    pub specular: Vec3,
    /// s_a, `srcAmbi`.
    pub ambient: Vec3,
}

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum LightKind {
    /// The chapter's: infinitely far, one direction for every point.
    #[default]
    Directional,
    /// At a position, shining every way.
    Point,
    /// At a position, shining within a cone.
    Spot,
}

impl Default for Light {
    /// A white directional light from +z, the scene format's defaults.
    fn default() -> Light {
        Light {
            kind: LightKind::Directional,
            direction: Vec3::Z,
            position: Vec3::ZERO,
            attenuation: Vec3::X,
            cos_inner: 1.0,
            cos_outer: 0.0,
            diffuse: Vec3::ONE,
            specular: Vec3::ONE,
            ambient: Vec3::splat(0.2),
        }
    }
}

impl Light {
    /// A light whose direction is normalised here, as the shader's
    /// `normalize(lightDir)` does. `None` for a zero or non-finite direction.
    pub fn directional(direction: Vec3, diffuse: Vec3, specular: Vec3, ambient: Vec3) -> Option<Light> {
        let direction = direction.try_normalize()?;
        Some(Light { direction, diffuse, specular, ambient, ..Light::default() })
    }

    /// A point light at `position`.
    pub fn point(position: Vec3, attenuation: Vec3, diffuse: Vec3, specular: Vec3, ambient: Vec3) -> Light {
        Light { kind: LightKind::Point, position, attenuation, diffuse, specular, ambient, ..Light::default() }
    }

    /// A spot light at `position` shining along `direction` (normalised
    /// here; `None` if zero), full within `inner_deg` of its axis, dark
    /// past `outer_deg`.
    #[allow(clippy::too_many_arguments)]
    pub fn spot(
        position: Vec3,
        direction: Vec3,
        inner_deg: f32,
        outer_deg: f32,
        attenuation: Vec3,
        diffuse: Vec3,
        specular: Vec3,
        ambient: Vec3,
    ) -> Option<Light> {
        Some(Light {
            kind: LightKind::Spot,
            position,
            direction: direction.try_normalize()?,
            cos_inner: inner_deg.to_radians().cos(),
            cos_outer: outer_deg.to_radians().cos(),
            attenuation,
            diffuse,
            specular,
            ambient,
        })
    }

    /// l at the world point `p` and the factor the light's terms are
    /// scaled by there (1 for a directional light).
    #[inline]
    pub fn toward(&self, p: Vec3) -> (Vec3, f32) {
        if self.kind == LightKind::Directional {
            return (self.direction, 1.0);
        }
        let to_light = self.position - p;
        let d = to_light.length();
        // at the light itself there is no direction: l = 0, so only the
        // ambient term remains (attenuated at distance 0)
        let l = if d > 0.0 && d.is_finite() { to_light / d } else { Vec3::ZERO };
        let d = if d.is_finite() { d } else { f32::MAX };
        let a = self.attenuation;
        // at least 1e-6, so that no light is infinitely bright
        let factor = 1.0 / (a.x + a.y * d + a.z * d * d).max(1e-6);
        let factor = if factor.is_finite() { factor } else { 0.0 };
        if self.kind == LightKind::Point {
            return (l, factor);
        }
        (l, factor * self.cone(-l.dot(self.direction)))
    }

    /// The spot's falloff at cos θ from its axis: 0 outside the outer cone,
    /// 1 inside the inner, smoothstep between.
    #[inline]
    pub fn cone(&self, cos_theta: f32) -> f32 {
        let (lo, hi) = (self.cos_outer, self.cos_inner);
        if cos_theta.is_nan() || cos_theta < lo {
            return 0.0;
        }
        if cos_theta >= hi || hi <= lo {
            return 1.0;
        }
        let t = (cos_theta - lo) / (hi - lo);
        t * t * (3.0 - 2.0 * t)
    }

    /// Whether l and the factor are the same everywhere (no need for p).
    pub fn is_directional(&self) -> bool {
        self.kind == LightKind::Directional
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
/// `pow` is [`crate::math::pow`]: repeated squaring for a whole-number
/// sh, else GLSL's exp2(sh · log2 x). The base is at most 1 for unit
/// vectors; it is capped there against the last bit of rounding.
///
/// As in the chapter, it is not gated by n·l: a light behind the surface can
/// still give a highlight where r happens to point at the viewer.
#[inline]
pub fn specular(r: Vec3, v: Vec3, sh: f32, s_s: Vec3, m_s: Vec3) -> Vec3 {
    crate::math::pow(crate::math::saturate(r.dot(v)), sh) * s_s * m_s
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

/// The halfway vector h = normalize(l + v) of Blinn-Phong.
#[inline]
pub fn halfway(l: Vec3, v: Vec3) -> Vec3 {
    crate::math::normalize(l + v)
}

/// Blinn-Phong's specular term: max(n·h, 0)^sh s_s ⊗ m_s.
#[inline]
pub fn blinn_specular(n: Vec3, h: Vec3, sh: f32, s_s: Vec3, m_s: Vec3) -> Vec3 {
    crate::math::pow(crate::math::saturate(n.dot(h)), sh) * s_s * m_s
}

/// The Phong model: the sum of the selected terms over every light, with m_e
/// once. `n` and `v` must be unit vectors; `m_d` comes from the texture or the
/// material; `p` is the point in world space (used by point and spot lights
/// only).
#[inline]
pub fn phong(n: Vec3, v: Vec3, p: Vec3, m_d: Vec3, material: &Material, lights: &[Light], terms: Terms) -> Vec3 {
    let chapter = material.specular_model == SpecularModel::Phong && !material.gate_specular;
    let mut colour = Vec3::ZERO;
    for light in lights {
        if chapter && light.is_directional() {
            // the chapter's own: exactly its shader's operations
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
            continue;
        }
        let (l, factor) = light.toward(p);
        let mut c = Vec3::ZERO;
        if terms.diffuse {
            c += diffuse(n, l, light.diffuse, m_d);
        }
        if let Some(term) = specular_term(terms, material, light, n, l, v) {
            c += term;
        }
        if terms.ambient {
            c += ambient(light.ambient, material.ambient);
        }
        colour += c * factor;
    }
    if terms.emissive {
        colour += emissive(material.emissive);
    }
    colour
}

/// The specular term of `light` with `l` its direction at the point, in
/// the material's model; `None` where it is not summed (not selected, or
/// gated off by n·l ≤ 0).
#[inline]
fn specular_term(terms: Terms, material: &Material, light: &Light, n: Vec3, l: Vec3, v: Vec3) -> Option<Vec3> {
    // (a NaN n·l counts as not lit)
    let lit = n.dot(l) > 0.0;
    if !terms.specular || (material.gate_specular && !lit) {
        return None;
    }
    Some(match material.specular_model {
        SpecularModel::Phong => specular(reflect(n, l), v, material.shininess, light.specular, material.specular),
        SpecularModel::BlinnPhong => {
            blinn_specular(n, halfway(l, v), material.shininess, light.specular, material.specular)
        }
    })
}

/// [`phong`] split around m_d, for Gouraud shading: (D, S) with
/// colour = D ⊗ m_d + S, D the diffuse light Σ max(n·l, 0) s_d and S the
/// specular and ambient terms and m_e. Evaluated at the vertices, D and S
/// are interpolated and the texture (m_d) still sampled per fragment.
pub fn phong_split(n: Vec3, v: Vec3, p: Vec3, material: &Material, lights: &[Light], terms: Terms) -> (Vec3, Vec3) {
    let (mut d, mut s) = (Vec3::ZERO, Vec3::ZERO);
    for light in lights {
        let (l, factor) = light.toward(p);
        if terms.diffuse {
            d += n.dot(l).max(0.0) * light.diffuse * factor;
        }
        let mut c = Vec3::ZERO;
        if let Some(term) = specular_term(terms, material, light, n, l, v) {
            c += term;
        }
        if terms.ambient {
            c += ambient(light.ambient, material.ambient);
        }
        s += c * factor;
    }
    if terms.emissive {
        s += emissive(material.emissive);
    }
    (d, s)
}

/// Whether [`phong_lanes`] computes `lights` for `material` (the chapter's
/// case: directional lights, the Phong specular, ungated); otherwise the
/// fragment stage runs [`phong`] lane by lane.
pub fn lanes_cover(material: &Material, lights: &[Light]) -> bool {
    material.specular_model == SpecularModel::Phong
        && !material.gate_specular
        && lights.iter().all(Light::is_directional)
}

/// [`phong`] for N fragments at once, with every kind of light and
/// specular model (beyond the chapter; [`phong_lanes`] is the chapter's
/// case): `p` holds the fragments' world positions (used by point and spot
/// lights only). The same operations in the same order as [`phong`], lane by
/// lane (a light's direction and factor come from [`Light::toward`] itself).
#[inline(always)]
pub fn phong_lanes_at<const N: usize>(
    n: V<N>,
    v: V<N>,
    p: &V<N>,
    m_d: V<N>,
    material: &Material,
    lights: &[Light],
    terms: Terms,
) -> V<N> {
    let chapter = material.specular_model == SpecularModel::Phong && !material.gate_specular;
    let mut colour = V::splat(Vec3::ZERO);
    let zero = F::splat(0.0);
    for light in lights {
        if chapter && light.is_directional() {
            // the chapter's own, accumulated as `phong` does
            colour = add_chapter_light(colour, n, v, m_d, material, light, terms);
            continue;
        }
        let (l, factor) = if light.is_directional() {
            (V::splat(light.direction), F::splat(1.0))
        } else {
            let (mut l, mut f) = (V::<N>::default(), F::<N>::default());
            for i in 0..N {
                let (li, fi) = light.toward(Vec3::new(p.x.0[i], p.y.0[i], p.z.0[i]));
                (l.x.0[i], l.y.0[i], l.z.0[i], f.0[i]) = (li.x, li.y, li.z, fi);
            }
            (l, f)
        };
        let n_dot_l = n.dot(l);
        let mut c = V::splat(Vec3::ZERO);
        if terms.diffuse {
            c = c + V::splat(light.diffuse).scale(n_dot_l.max(zero)) * m_d;
        }
        if terms.specular {
            let base = match material.specular_model {
                SpecularModel::Phong => (n.scale(F::splat(2.0)).scale(n_dot_l) - l).dot(v),
                SpecularModel::BlinnPhong => n.dot((l + v).normalize_or_zero()),
            };
            let highlight = lanes::pow(base.max(zero).min(F::splat(1.0)), material.shininess);
            let term = V::splat(light.specular).scale(highlight) * V::splat(material.specular);
            c = if material.gate_specular {
                // only where n·l > 0
                let mut lit = crate::lanes::M::<N>::default();
                for i in 0..N {
                    lit.0[i] = if n_dot_l.0[i] > 0.0 { u32::MAX } else { 0 };
                }
                let added = c + term;
                V { x: lit.select(added.x, c.x), y: lit.select(added.y, c.y), z: lit.select(added.z, c.z) }
            } else {
                c + term
            };
        }
        if terms.ambient {
            c = c + V::splat(ambient(light.ambient, material.ambient));
        }
        colour = colour + c.scale(factor);
    }
    if terms.emissive {
        colour = colour + V::splat(emissive(material.emissive));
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
    for light in lights {
        colour = add_chapter_light(colour, n, v, m_d, material, light, terms);
    }
    if terms.emissive {
        colour = colour + V::splat(emissive(material.emissive));
    }
    colour
}

/// One directional light's diffuse, specular and ambient terms, the
/// chapter's way, added to `colour` term by term (in `phong`'s order).
#[inline(always)]
fn add_chapter_light<const N: usize>(
    mut colour: V<N>,
    n: V<N>,
    v: V<N>,
    m_d: V<N>,
    material: &Material,
    light: &Light,
    terms: Terms,
) -> V<N> {
    let zero = F::splat(0.0);
    let l = V::splat(light.direction);
    let n_dot_l = n.dot(l);
    if terms.diffuse {
        // max(n·l, 0) s_d ⊗ m_d
        colour = colour + V::splat(light.diffuse).scale(n_dot_l.max(zero)) * m_d;
    }
    if terms.specular {
        // r = 2n(n·l) − l;  max(r·v, 0)^sh s_s ⊗ m_s
        let r = n.scale(F::splat(2.0)).scale(n_dot_l) - l;
        let highlight = lanes::pow(r.dot(v).max(zero).min(F::splat(1.0)), material.shininess);
        colour = colour + V::splat(light.specular).scale(highlight) * V::splat(material.specular);
    }
    if terms.ambient {
        colour = colour + V::splat(ambient(light.ambient, material.ambient));
    }
    colour
}
