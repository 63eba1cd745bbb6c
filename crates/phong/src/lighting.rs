//! The Phong lighting model of the chapter, as pure functions.
//!
//! ```text
//! colour = max(n·l, 0) s_d ⊗ m_d  +  max(r·v, 0)^sh s_s ⊗ m_s  +  s_a ⊗ m_a  +  m_e
//!          \_____ diffuse _____/     \_______ specular _______/    ambient    emissive
//! r = 2n(n·l) − l
//! ```
//!
//! `⊗` is the component-wise product. Every vector is in world space and
//! unit length: the fragment stage normalises `n` and `v`, the scene
//! normalises `l` once.
//!
//! This file is the only place the model is written. It is generic over a
//! [`Simd`] token, so that one fragment ([`Scalar`], `f32`), the portable
//! lanes and the fused AVX2 pass all run this source: a change to a term
//! here changes every path, and the tests that hold the paths to the same
//! bytes fail or pass together. The constants of a draw call (each light's
//! colours times the material's) are found once, in [`Model::new`].
//!
//! Beyond the chapter (each off by default, so the chapter's scenes compute
//! exactly the formula above): point and spot lights, whose l is
//! normalize(position − p) at each point p and whose three terms are scaled
//! by distance attenuation (and the spot's cone); the Blinn-Phong specular
//! max(n·h, 0)^sh with h = normalize(l + v); and gating the specular term by
//! n·l > 0; and shadows (`crate::pipeline::shadow`), which scale a light's
//! diffuse and specular terms by the share of it that reaches the point,
//! never its ambient term or m_e:
//!
//! ```text
//! colour = Σ_lights [ lit · (diffuse + specular) + ambient ] + m_e     lit ∈ [0, 1]
//! ```

use glam::Vec3;

use crate::math::{self, Exponent};
use crate::simd::{Real, Scalar, Simd, V3};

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
    /// Directional (the chapter's), point or spot.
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
    /// Spot: cos of the outer half-angle (no light beyond it).
    pub cos_outer: f32,
    /// s_d, `srcDiff`.
    pub diffuse: Vec3,
    /// s_s, `srcSpec`.
    pub specular: Vec3,
    /// s_a, `srcAmbi`.
    pub ambient: Vec3,
    /// Whether and how it casts shadows (beyond the chapter; none by
    /// default).
    pub shadow: Shadow,
}

/// A light's shadow map settings (`shadow`, `shadow_resolution`,
/// `shadow_bias` in a scene file).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Shadow {
    /// None (the chapter's), one comparison, or percentage-closer filtering.
    pub mode: ShadowMode,
    /// Texels on each side of the shadow map (of each face, for a point
    /// light's six).
    pub resolution: u32,
    /// The depth bias in shadow-map texels: `[constant, slope]`, the
    /// comparison allowing a point to lie (constant + slope · tan θ)
    /// texels' width behind the stored depth, θ the angle between n and l.
    pub bias: [f32; 2],
}

/// How a shadow map is read.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum ShadowMode {
    /// No shadow: the light reaches every point (the chapter's model).
    #[default]
    None,
    /// One comparison with the nearest texel: lit or not.
    Hard,
    /// Percentage-closer filtering: the share of the 3×3 texels around
    /// the point that it lies in front of.
    Pcf,
}

impl Shadow {
    /// The defaults: 2048² texels, a bias of 1 texel plus 2 · tan θ.
    pub const DEFAULT_RESOLUTION: u32 = 2048;
    /// The bias's default `[constant, slope]`, in texels.
    pub const DEFAULT_BIAS: [f32; 2] = [1.0, 2.0];

    /// `mode` with the default resolution and bias.
    pub fn new(mode: ShadowMode) -> Shadow {
        Shadow { mode, resolution: Shadow::DEFAULT_RESOLUTION, bias: Shadow::DEFAULT_BIAS }
    }

    /// Whether the light casts shadows.
    pub fn is_on(&self) -> bool {
        self.mode != ShadowMode::None
    }
}

impl Default for Shadow {
    fn default() -> Shadow {
        Shadow::new(ShadowMode::None)
    }
}

/// At most this many lights cast shadows in one scene.
pub const MAX_SHADOWED_LIGHTS: usize = 4;

/// The kinds of light.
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
            shadow: Shadow::default(),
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
            shadow: Shadow::default(),
        })
    }

    /// l at the points `p` and the factor the light's terms are scaled
    /// by there: `None` for a directional light (l the same everywhere, no
    /// factor), else 1 / (constant + linear·d + quadratic·d²), times the
    /// spot's cone.
    #[inline(always)]
    pub fn toward<S: Simd>(&self, s: S, p: V3<S::F>) -> (V3<S::F>, Option<S::F>) {
        if self.kind == LightKind::Directional {
            return (V3::splat(s, self.direction), None);
        }
        let zero = s.splat(0.0);
        let to_light = V3::splat(s, self.position) - p;
        let d = to_light.dot(to_light).sqrt();
        // at the light itself there is no direction: l = 0, so only the
        // ambient term remains (attenuated at distance 0)
        let l = V3::select(math::is_positive_finite(s, d), to_light.over(d), V3::splat(s, Vec3::ZERO));
        let d = S::F::select(math::is_finite(s, d), d, s.splat(f32::MAX));
        let a = self.attenuation;
        // at least 1e-6, so that no light is infinitely bright
        let falloff = s.splat(a.x) + s.splat(a.y) * d + s.splat(a.z) * d * d;
        let factor = s.splat(1.0) / falloff.max(s.splat(1e-6));
        let factor = S::F::select(math::is_finite(s, factor), factor, zero);
        if self.kind == LightKind::Point {
            return (l, Some(factor));
        }
        (l, Some(factor * self.cone(s, -l.dot(V3::splat(s, self.direction)))))
    }

    /// The spot's falloff at cos θ from its axis: 0 outside the outer cone
    /// (or for NaN), 1 inside the inner, smoothstep between.
    #[inline(always)]
    pub fn cone<S: Simd>(&self, s: S, cos_theta: S::F) -> S::F {
        let (lo, hi) = (self.cos_outer, self.cos_inner);
        if hi <= lo {
            return S::F::select(cos_theta.ge(s.splat(lo)), s.splat(1.0), s.splat(0.0));
        }
        let t = (cos_theta - s.splat(lo)) / s.splat(hi - lo);
        let smooth = t * t * (s.splat(3.0) - s.splat(2.0) * t);
        let smooth = S::F::select(cos_theta.ge(s.splat(hi)), s.splat(1.0), smooth);
        S::F::select(cos_theta.ge(s.splat(lo)), smooth, s.splat(0.0))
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
    /// max(n·l, 0) s_d ⊗ m_d, figure (a).
    pub diffuse: bool,
    /// max(r·v, 0)^sh s_s ⊗ m_s, figure (b).
    pub specular: bool,
    /// s_a ⊗ m_a, figure (c).
    pub ambient: bool,
    /// m_e, figure (d).
    pub emissive: bool,
}

impl Terms {
    /// All four terms: the Phong model itself, figure (e).
    pub const ALL: Terms = Terms { diffuse: true, specular: true, ambient: true, emissive: true };
    /// No term: black wherever a fragment is.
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

/// Per-channel factors that one value is multiplied by, in the shader's
/// order (x·a, then ·b), with each factor that is exactly 1 left out
/// (x·1 = x, bit for bit) and, where every kept factor is the same in the
/// three channels, one product for all three: the same bits as the full
/// products, fewer multiplications (white lights, grey materials). Which
/// of these cases holds is found once, so a fragment pays one branch.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Scale {
    factors: [[f32; 3]; 2],
    kind: ScaleKind,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum ScaleKind {
    None,
    Grey1,
    Grey2,
    Colour1,
    Colour2,
}

impl Scale {
    /// Multiplication by each of `factors` in turn (at most two), channel
    /// by channel.
    pub fn new(factors: &[Vec3]) -> Scale {
        let mut kept = [[1.0; 3]; 2];
        let mut count = 0;
        let mut grey = true;
        for f in factors.iter().map(|f| f.to_array()) {
            let bits = f.map(f32::to_bits);
            if bits == [1.0f32.to_bits(); 3] {
                continue;
            }
            assert!(count < 2, "a Scale takes at most two factors");
            kept[count] = f;
            count += 1;
            grey &= bits[0] == bits[1] && bits[1] == bits[2];
        }
        let kind = match (count, grey) {
            (0, _) => ScaleKind::None,
            (1, true) => ScaleKind::Grey1,
            (1, false) => ScaleKind::Colour1,
            (_, true) => ScaleKind::Grey2,
            (_, false) => ScaleKind::Colour2,
        };
        Scale { factors: kept, kind }
    }

    /// x times the factors, channel by channel.
    #[inline(always)]
    pub fn of<S: Simd>(&self, s: S, x: S::F) -> V3<S::F> {
        let [a, b] = &self.factors;
        match self.kind {
            ScaleKind::None => V3 { x, y: x, z: x },
            ScaleKind::Grey1 => {
                let p = x * s.splat(a[0]);
                V3 { x: p, y: p, z: p }
            }
            ScaleKind::Grey2 => {
                let p = x * s.splat(a[0]) * s.splat(b[0]);
                V3 { x: p, y: p, z: p }
            }
            ScaleKind::Colour1 => V3 { x: x * s.splat(a[0]), y: x * s.splat(a[1]), z: x * s.splat(a[2]) },
            ScaleKind::Colour2 => V3 {
                x: x * s.splat(a[0]) * s.splat(b[0]),
                y: x * s.splat(a[1]) * s.splat(b[1]),
                z: x * s.splat(a[2]) * s.splat(b[2]),
            },
        }
    }
}

/// What the model needs of one light for one material, found once per draw
/// call.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LightTerms {
    /// The light itself (its kind, l or position, attenuation, cone).
    pub light: Light,
    /// s_d, the factors of max(n·l, 0).
    pub s_d: Scale,
    /// s_s then m_s, the factors of max(r·v, 0)^sh.
    pub s_s_m_s: Scale,
    /// s_a ⊗ m_a, `None` where zero or not summed (adding zero changes no
    /// byte: x + 0 = x but for the sign of a zero, and the output merge
    /// takes both zeros to 0).
    pub ambient: Option<Vec3>,
    /// Where its share lit is in [`Surface::lit`], if it casts shadows.
    pub shadow_slot: Option<usize>,
}

/// The model's constants for one draw call: the material, every light,
/// and which terms are summed.
#[derive(Clone, Debug, PartialEq)]
pub struct Model {
    /// Each light, in the scene's order.
    pub lights: Vec<LightTerms>,
    /// m_s.
    pub m_s: Vec3,
    /// m_e, `None` where zero or not summed (see [`LightTerms::ambient`]).
    pub m_e: Option<Vec3>,
    /// sh, prepared for [`math::pow`].
    pub sh: Exponent,
    /// The specular term's form.
    pub specular_model: SpecularModel,
    /// No specular term where n·l ≤ 0.
    pub gate_specular: bool,
    /// Which terms are summed.
    pub terms: Terms,
}

impl Model {
    /// The constants of `material` lit by `lights`.
    pub fn new(material: &Material, lights: &[Light], terms: Terms) -> Model {
        Model {
            lights: lights
                .iter()
                .enumerate()
                .map(|(i, l)| LightTerms {
                    light: *l,
                    s_d: Scale::new(&[l.diffuse]),
                    s_s_m_s: Scale::new(&[l.specular, material.specular]),
                    ambient: Some(ambient(l.ambient, material.ambient)).filter(|a| terms.ambient && *a != Vec3::ZERO),
                    shadow_slot: shadow_slot(lights, i),
                })
                .collect(),
            m_s: material.specular,
            m_e: Some(emissive(material.emissive)).filter(|e| terms.emissive && *e != Vec3::ZERO),
            sh: Exponent::new(material.shininess),
            specular_model: material.specular_model,
            gate_specular: material.gate_specular,
            terms,
        }
    }

    /// The chapter's own case: every light directional, the r·v specular,
    /// not gated. The paths that compute only this case
    /// ([`phong`]`::<_, true>`) need nothing else.
    pub fn is_chapter(&self) -> bool {
        self.is_chapter_shadowed() && !self.shadowed()
    }

    /// The chapter's model, its directional lights perhaps casting
    /// shadows ([`phong`]'s `CHAPTER` case takes the shares lit too).
    pub fn is_chapter_shadowed(&self) -> bool {
        self.specular_model == SpecularModel::Phong && !self.gate_specular && self.directional()
    }

    /// Whether every light is directional (no fragment position needed).
    pub fn directional(&self) -> bool {
        self.lights.iter().all(|l| l.light.is_directional())
    }

    /// Whether some light casts shadows (the fragment stage must then find
    /// each fragment's share lit, [`Surface::lit`]).
    pub fn shadowed(&self) -> bool {
        self.lights.iter().any(|l| l.shadow_slot.is_some())
    }
}

/// The slot of light `i` among the lights that cast shadows (in order),
/// `None` if it casts none or comes after [`MAX_SHADOWED_LIGHTS`] others
/// (the scene format refuses such a scene).
pub fn shadow_slot(lights: &[Light], i: usize) -> Option<usize> {
    if !lights[i].shadow.is_on() {
        return None;
    }
    let slot = lights[..i].iter().filter(|l| l.shadow.is_on()).count();
    (slot < MAX_SHADOWED_LIGHTS).then_some(slot)
}

/// One surface point (or one per lane), as the fragment shader has it.
#[derive(Clone, Copy, Debug)]
pub struct Surface<T> {
    /// n, unit length (or zero).
    pub n: V3<T>,
    /// v, toward the eye, unit length (or zero).
    pub v: V3<T>,
    /// The point in world space (point and spot lights only).
    pub p: Option<V3<T>>,
    /// m_d, from the texture or the material.
    pub m_d: V3<T>,
    /// m_s and m_e where maps change them at this point.
    pub maps: Option<Maps>,
    /// The share of each shadowing light that reaches the point (1 lit, 0
    /// in shadow), by [`LightTerms::shadow_slot`]; `None` without shadows.
    pub lit: Option<[T; MAX_SHADOWED_LIGHTS]>,
}

/// m_s and m_e as a specular and an emissive map give them at one point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Maps {
    /// m_s ⊗ the map's grey level.
    pub m_s: Vec3,
    /// m_e ⊗ the map's colour, `None` where zero.
    pub m_e: Option<Vec3>,
}

/// What a light needs of n alone: n·l, max(n·l, 0) s_d and r. The same at
/// every point of a flat triangle under a directional light, where it is
/// found once.
#[derive(Clone, Copy, Debug)]
pub struct Facing<T> {
    /// n·l.
    pub n_dot_l: T,
    /// max(n·l, 0) s_d.
    pub diffuse_light: V3<T>,
    /// r = 2n(n·l) − l.
    pub r: V3<T>,
}

/// [`Facing`] of `n` toward `l` for `light`.
///
/// An n without direction (0: [`math::normalize`] of a zero, NaN or
/// infinite normal) reflects nothing: r = 0, so that neither the diffuse
/// nor the specular term lights it, as in GL, where `normalize` of such a
/// normal is NaN and both `max(…, 0.0)` give 0 (measured on llvmpipe).
/// The formula's r = −l would light it with max(−l·v, 0)^sh.
#[inline(always)]
pub fn facing<S: Simd>(s: S, light: &LightTerms, n: V3<S::F>, l: V3<S::F>) -> Facing<S::F> {
    let zero = s.splat(0.0);
    let n_dot_l = n.dot(l);
    let r = reflect(s, n, l, n_dot_l).and(n.dot(n).gt(zero));
    Facing { n_dot_l, diffuse_light: light.s_d.of(s, n_dot_l.max(zero)), r }
}

/// The reflection vector r = 2n(n·l) − l: l mirrored about n.
#[inline(always)]
pub fn reflect<S: Simd>(s: S, n: V3<S::F>, l: V3<S::F>, n_dot_l: S::F) -> V3<S::F> {
    n.scale(s.splat(2.0)).scale(n_dot_l) - l
}

/// The halfway vector h = normalize(l + v) of Blinn-Phong.
#[inline(always)]
pub fn halfway<S: Simd>(s: S, l: V3<S::F>, v: V3<S::F>) -> V3<S::F> {
    math::normalize(s, l + v)
}

/// Diffuse term, Lambert's law: max(n·l, 0) s_d ⊗ m_d, from the diffuse
/// light max(n·l, 0) s_d. Independent of the viewer.
#[inline(always)]
pub fn diffuse<T: Real>(diffuse_light: V3<T>, m_d: V3<T>) -> V3<T> {
    diffuse_light * m_d
}

/// Specular term: max(base, 0)^sh s_s ⊗ m_s (`s_s_m_s`), base = r·v (the chapter's) or
/// n·h (Blinn-Phong's). The base is at most 1 for unit vectors; it is
/// capped there against the last bit of rounding.
///
/// As in the chapter, it is not gated by n·l: a light behind the surface can
/// still give a highlight where r happens to point at the viewer.
#[inline(always)]
pub fn specular<S: Simd>(s: S, base: S::F, sh: Exponent, s_s_m_s: &Scale) -> V3<S::F> {
    s_s_m_s.of(s, math::pow(s, math::clamp01(s, base), sh))
}

/// Ambient term s_a ⊗ m_a: indirect light, the same from every direction.
#[inline(always)]
pub fn ambient(s_a: Vec3, m_a: Vec3) -> Vec3 {
    s_a * m_a
}

/// Emissive term m_e: the light the surface emits itself.
#[inline(always)]
pub fn emissive(m_e: Vec3) -> Vec3 {
    m_e
}

/// One light at a surface point: its vectors, and its three terms as
/// summed (`None` where not summed), before the light's factor.
#[derive(Clone, Copy, Debug)]
pub struct LightAt<T> {
    /// l, toward the light.
    pub l: V3<T>,
    /// The attenuation (times the cone), `None` for a directional light.
    pub factor: Option<T>,
    /// n·l.
    pub n_dot_l: T,
    /// r (the chapter's specular) or h (Blinn-Phong's).
    pub r: V3<T>,
    /// r·v or n·h: the specular term's base.
    pub base: T,
    /// max(n·l, 0) s_d ⊗ m_d.
    pub diffuse: Option<V3<T>>,
    /// max(r·v, 0)^sh s_s ⊗ m_s (zero where gated off).
    pub specular: Option<V3<T>>,
    /// s_a ⊗ m_a.
    pub ambient: Option<V3<T>>,
}

/// The light `light` at the surface point `at`; `face`, where given, is its
/// [`Facing`] (a flat triangle's, found once). `CHAPTER`: the caller knows
/// the model [`Model::is_chapter`], so the branches for the extensions
/// fold away.
#[inline(always)]
pub fn light_at<S: Simd, const CHAPTER: bool>(
    s: S,
    model: &Model,
    light: &LightTerms,
    at: &Surface<S::F>,
    face: Option<&Facing<S::F>>,
) -> LightAt<S::F> {
    let zero = s.splat(0.0);
    let (l, factor) = if CHAPTER {
        (V3::splat(s, light.light.direction), None)
    } else {
        light.light.toward(s, at.p.unwrap_or(V3 { x: zero, y: zero, z: zero }))
    };
    let f = match face {
        Some(f) => *f,
        None => facing(s, light, at.n, l),
    };
    let blinn = !CHAPTER && model.specular_model == SpecularModel::BlinnPhong;
    let r = if blinn { halfway(s, l, at.v) } else { f.r };
    let base = if blinn { at.n.dot(r) } else { r.dot(at.v) };
    let terms = model.terms;
    // (ifs and matches, not closures: closures are not always inlined, and
    // an AVX2 operation outside an AVX2 function is a call)
    let specular = if terms.specular {
        let mapped;
        let factors = match &at.maps {
            Some(m) => {
                mapped = Scale::new(&[light.light.specular, m.m_s]);
                &mapped
            }
            None => &light.s_s_m_s,
        };
        let term = specular(s, base, model.sh, factors);
        if !CHAPTER && model.gate_specular {
            // only where n·l > 0 (a NaN n·l counts as not lit)
            Some(V3::select(f.n_dot_l.gt(zero), term, V3::splat(s, Vec3::ZERO)))
        } else {
            Some(term)
        }
    } else {
        None
    };
    #[allow(clippy::manual_map)] // (no closure: see above)
    let ambient = match light.ambient {
        Some(a) => Some(V3::splat(s, a)),
        None => None,
    };
    let diffuse = if terms.diffuse { Some(diffuse(f.diffuse_light, at.m_d)) } else { None };
    // a shadow takes the light's diffuse and specular terms, never its
    // ambient term
    let (diffuse, specular) = match (light.shadow_slot, &at.lit) {
        (Some(slot), Some(lit)) if !CHAPTER => (shadowed(diffuse, lit[slot]), shadowed(specular, lit[slot])),
        _ => (diffuse, specular),
    };
    LightAt { l, factor, n_dot_l: f.n_dot_l, r, base, diffuse, specular, ambient }
}

/// A running sum of colours. It starts at −0, the exact identity of
/// addition (−0 + x = x for every x, a zero of either sign included), so
/// the compiler drops the first addition and the sum has the bits of its
/// terms added one after another. (Not an `Option` that starts with the
/// first term: an enum around vector registers, merged across branches,
/// goes through the stack.)
#[derive(Clone, Copy, Debug)]
pub struct Sum<T>(V3<T>);

impl<T: Real> Sum<T> {
    /// Nothing summed yet.
    #[inline(always)]
    pub fn new<S: Simd<F = T>>(s: S) -> Sum<T> {
        Sum(V3::splat(s, Vec3::splat(-0.0)))
    }

    /// Adds `term` where there is one.
    #[inline(always)]
    pub fn add(&mut self, term: Option<V3<T>>) {
        if let Some(t) = term {
            self.0 = self.0 + t;
        }
    }

    /// The sum (−0 if nothing was added).
    #[inline(always)]
    pub fn get(self) -> V3<T> {
        self.0
    }
}

/// The Phong model: the selected terms of every light, summed, and m_e
/// once.
///
/// ```text
/// colour = Σ_lights [ max(n·l, 0) s_d ⊗ m_d + max(r·v, 0)^sh s_s ⊗ m_s + s_a ⊗ m_a ] + m_e
/// ```
///
/// The chapter's directional lights add each term to the colour, as its
/// shader does; a light beyond the chapter (attenuated, or with another
/// specular term) sums its three terms, then scales them by its factor.
/// `faces`: each light's [`Facing`], where the caller found them once.
#[inline(always)]
pub fn phong<S: Simd, const CHAPTER: bool>(
    s: S,
    model: &Model,
    at: &Surface<S::F>,
    faces: Option<&[Facing<S::F>]>,
) -> V3<S::F> {
    let mut colour = Sum::new(s);
    if CHAPTER {
        // the chapter's shader, light by light, term by term
        for (i, light) in model.lights.iter().enumerate() {
            let l = V3::splat(s, light.light.direction);
            let f = match faces {
                Some(faces) => faces[i],
                None => facing(s, light, at.n, l),
            };
            // beyond the chapter: the share of a shadowing light that
            // reaches the point takes its diffuse and specular terms
            let lit = match (light.shadow_slot, &at.lit) {
                (Some(slot), Some(lit)) => Some(lit[slot]),
                _ => None,
            };
            if model.terms.diffuse {
                colour.add(Some(scaled(diffuse(f.diffuse_light, at.m_d), lit)));
            }
            if model.terms.specular {
                colour.add(Some(scaled(specular(s, f.r.dot(at.v), model.sh, &light.s_s_m_s), lit)));
            }
            if let Some(a) = light.ambient {
                colour.add(Some(V3::splat(s, a)));
            }
        }
        if let Some(e) = model.m_e {
            colour.add(Some(V3::splat(s, e)));
        }
        return colour.get();
    }
    let chapter_sum = model.specular_model == SpecularModel::Phong && !model.gate_specular;
    for (i, light) in model.lights.iter().enumerate() {
        // (a match, not Option::map's closure: see light_at)
        #[allow(clippy::manual_map)]
        let face = match faces {
            Some(f) => Some(&f[i]),
            None => None,
        };
        let t = light_at::<S, CHAPTER>(s, model, light, at, face);
        if chapter_sum && t.factor.is_none() {
            colour.add(t.diffuse);
            colour.add(t.specular);
            colour.add(t.ambient);
            continue;
        }
        let mut c = Sum::new(s);
        c.add(t.diffuse);
        c.add(t.specular);
        c.add(t.ambient);
        colour.add(Some(scaled(c.get(), t.factor)));
    }
    let m_e = match &at.maps {
        Some(m) => m.m_e,
        None => model.m_e,
    };
    if let Some(e) = m_e {
        colour.add(Some(V3::splat(s, e)));
    }
    colour.get()
}

/// A term times the share of its light that reaches the point.
#[inline(always)]
#[allow(clippy::manual_map)] // (no closure: see light_at)
fn shadowed<T: Real>(term: Option<V3<T>>, lit: T) -> Option<V3<T>> {
    match term {
        Some(t) => Some(t.scale(lit)),
        None => None,
    }
}

/// `c` times the light's factor, where it has one.
#[inline(always)]
fn scaled<T: Real>(c: V3<T>, factor: Option<T>) -> V3<T> {
    match factor {
        Some(f) => c.scale(f),
        None => c,
    }
}

/// [`phong`] split around m_d, for Gouraud shading: (D, S) with
/// colour = D ⊗ m_d + S, D the diffuse light Σ max(n·l, 0) s_d and S the
/// specular and ambient terms and m_e. Evaluated at the vertices, D and S
/// are interpolated and the texture (m_d) still sampled per fragment.
#[inline(always)]
pub fn phong_split<S: Simd>(s: S, model: &Model, at: &Surface<S::F>) -> (V3<S::F>, V3<S::F>) {
    let (mut d, mut rest) = (Sum::new(s), Sum::new(s));
    let one = V3::splat(s, Vec3::ONE);
    for light in &model.lights {
        // m_d = 1: the diffuse term is the diffuse light
        let t = light_at::<S, false>(s, model, light, &Surface { m_d: one, ..*at }, None);
        if let Some(diffuse) = t.diffuse {
            d.add(Some(scaled(diffuse, t.factor)));
        }
        let mut c = Sum::new(s);
        c.add(t.specular);
        c.add(t.ambient);
        rest.add(Some(scaled(c.get(), t.factor)));
    }
    if let Some(e) = model.m_e {
        rest.add(Some(V3::splat(s, e)));
    }
    (d.get(), rest.get())
}

/// [`phong`] of one point, with the constants found here: for tests and
/// one-off uses (the pipeline finds the [`Model`] once per draw call).
pub fn phong_one(n: Vec3, v: Vec3, p: Vec3, m_d: Vec3, material: &Material, lights: &[Light], terms: Terms) -> Vec3 {
    let model = Model::new(material, lights, terms);
    let at = Surface { n: n.into(), v: v.into(), p: Some(p.into()), m_d: m_d.into(), maps: None, lit: None };
    phong::<_, false>(Scalar, &model, &at, None).into()
}
