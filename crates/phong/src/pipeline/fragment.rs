#![allow(clippy::needless_range_loop)] // lane loops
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
//! vertices, hence the normalisations (by a fast reciprocal square root,
//! [`crate::math::rsqrt`]); `l` was normalised once with the scene.
//!
//! Beyond the chapter: with Gouraud shading the vertex stage has already
//! lit each vertex, and the varyings carry the interpolated diffuse light D
//! and the rest S, so `fragColor = D ⊗ m_d + S`; with flat shading setup
//! gave all three vertices the face normal. Point and spot lights need the
//! fragment's world position p, found from the pixel's ray and the
//! interpolated clip-space w (no extra varyings); two-sided lighting flips
//! n on back faces.

use glam::{Vec2, Vec3};

use super::output::TileRows;
use super::raster::TileFragments;
pub use super::rays::PixelRays;
use super::setup::{draw_call, is_back_facing, Triangles, TILE};
use super::shadow::ShadowMaps;
use super::vertex::Varyings;
use crate::lighting::{self, Light, Maps, Material, Model, Surface, Terms, MAX_SHADOWED_LIGHTS};
use crate::options::Filter;
use crate::options::{ColourSpace, OutputTransform, Shading};
use crate::simd::portable::{Portable, F, LANES, V};
use crate::simd::{Isa, Scalar, V3};
use crate::texture::Texture;

/// What one draw call's fragments are shaded with: the fragment shader's
/// uniforms and sampler.
#[derive(Clone, Debug)]
pub struct FragmentUniforms<'a> {
    /// The material (m_d where there is no texture; the maps scale it).
    pub material: &'a Material,
    /// The model's constants for this material and these lights.
    pub model: Model,
    /// `s_tex0`; `None` uses `material.diffuse` as m_d.
    pub texture: Option<&'a Texture>,
    /// How `s_tex0` is filtered.
    pub filter: Filter,
    /// The scene's lights.
    pub lights: &'a [Light],

    /// How the varyings are to be read.
    pub shading: Shading,
    /// Flip n where the triangle faces away from the viewer.
    pub two_sided: bool,
    /// Each pixel's ray, for p.
    pub rays: PixelRays,
    /// Exposure, tone map, colour space (for all objects alike).
    pub output: OutputTransform,
    /// Scales m_s by its grey level.
    pub specular_map: Option<&'a Texture>,
    /// Multiplies m_e.
    pub emissive_map: Option<&'a Texture>,
    /// Tangent-space normals, (r, g, b) = (x, y, z) with 128 as 0.
    pub normal_map: Option<&'a Texture>,
    /// The frame's shadow maps, where lights cast shadows.
    pub shadows: Option<&'a ShadowMaps>,
    /// m_d multiplied by the interpolated vertex colour
    /// ([`Triangles::colour`]).
    pub vertex_colours: bool,
}

impl<'a> FragmentUniforms<'a> {
    /// A draw call with the chapter's choices: all four terms, Phong
    /// shading, one-sided, no maps, linear colour.
    pub fn new(material: &'a Material, texture: Option<&'a Texture>, filter: Filter, lights: &'a [Light]) -> Self {
        FragmentUniforms {
            material,
            model: Model::new(material, lights, Terms::ALL),
            texture,
            filter,
            lights,
            shading: Shading::Phong,
            two_sided: false,
            rays: PixelRays::default(),
            output: OutputTransform::default(),
            specular_map: None,
            emissive_map: None,
            normal_map: None,
            shadows: None,
            vertex_colours: false,
        }
    }

    /// Each shadowing light's share lit at `p` with unit normal `n`
    /// (`None` where no light casts shadows).
    #[inline]
    pub fn lit(&self, p: Vec3, n: Vec3) -> Option<[f32; MAX_SHADOWED_LIGHTS]> {
        match self.shadows {
            Some(maps) if self.model.shadowed() => Some(maps.lit(&self.model, p, n)),
            _ => None,
        }
    }

    /// Which path computes this draw call's fragments: the one place
    /// that decides.
    pub fn path(&self) -> Path {
        if self.shading == Shading::Gouraud
            || self.specular_map.is_some()
            || self.emissive_map.is_some()
            || self.normal_map.is_some()
        {
            // per-vertex colours and maps: the scalar shader, lane by lane
            return Path::Scalar;
        }
        let sampled_in_lanes = match self.texture {
            None => true,
            Some(_) => self.filter != Filter::Trilinear && self.output.colour == ColourSpace::Linear,
        };
        if self.model.is_chapter_shadowed()
            && !self.two_sided
            && !self.vertex_colours
            && sampled_in_lanes
            && self.output.is_identity()
        {
            if self.shading == Shading::Phong {
                return Path::Fused;
            }
            if !self.model.shadowed() {
                return Path::Chapter;
            }
        }
        Path::Lanes
    }
}

/// Beyond the chapter: glTF's alpha masks, the fragment shader's
/// `discard`, tested where the rasterizer hands a fragment to the depth
/// test (so that what lies behind a discarded fragment shows through, as
/// in GL, where a shader that discards is not tested early): each draw
/// call's mask, if any, with its texture filter.
#[derive(Clone, Copy, Debug)]
pub struct AlphaTest<'a> {
    /// Indexed by draw call.
    pub masks: &'a [Option<(&'a crate::texture::AlphaMask, Filter)>],
}

impl AlphaTest<'_> {
    /// Whether triangle `id`'s fragment at (λ_1, λ_2) = `l` is kept.
    #[inline]
    pub fn keeps(&self, triangles: &Triangles, id: u32, l: [f32; 2]) -> bool {
        let tri = triangles.interpolants(id);
        match self.masks.get(tri.draw_call() as usize) {
            Some(Some((mask, filter))) => mask.keeps(tri.uv(l), *filter),
            _ => true,
        }
    }
}

/// The ways a draw call's fragments are shaded, all giving the same bytes
/// (the tests hold them to it): what [`FragmentUniforms::path`] chooses.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Path {
    /// The chapter's case (directional lights, its specular, one-sided,
    /// nearest or bilinear textures in linear colour, no output transform)
    /// with Phong shading, its lights perhaps casting shadows:
    /// interpolation, the shadow test, shading and output in one AVX2 pass
    /// (`simd::x86_64::fused`), where the CPU has AVX2 and every draw call
    /// of the frame takes it, or four pixels at a time in SIMD128 on the
    /// web page (`simd::wasm32::fused`, without shadows); else as
    /// [`Path::Chapter`] (as [`Path::Lanes`] where lights cast shadows).
    Fused,
    /// The chapter's case in lanes, straight to 8 bits.
    Chapter,
    /// Any lights and specular models in lanes, with the fragments'
    /// positions, facing, and m_d sampled lane by lane where needed.
    Lanes,
    /// Gouraud shading and texture maps: [`shade_fragment`], lane by lane.
    Scalar,
}

/// What a fragment's shading needs besides its varyings, beyond the
/// chapter: its world position (point and spot lights), whether its
/// triangle faces away (two-sided lighting) and its texture level of
/// detail (trilinear filtering).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct At {
    /// The fragment's world position p.
    pub position: Vec3,
    /// Whether its triangle faces away from the viewer.
    pub back_facing: bool,
    /// How v_texCoord changes across the pixel quad, along x and y
    /// ([`texcoord_steps_at`]; zero unless filtering is trilinear): each
    /// texture's level of detail ([`level_of_detail`]).
    pub texcoord_steps: [Vec2; 2],
    /// The tangent and bitangent for a normal map ([`cotangent_frame`]).
    pub tangents: Option<[Vec3; 2]>,
}

/// GL's level of detail for the fragment at tile index `k`: over its 2×2
/// quad, the texture coordinates at the quad's pixels (extrapolated on the
/// fragment's triangle, as GL's helper invocations are) differenced along x
/// and y, in texels; λ = log2 of the longer of the two.
fn fragment_level_of_detail(triangles: &Triangles, f: &TileFragments, k: usize, texture: &Texture) -> f32 {
    let l = [f.lambda1[k], f.lambda2[k]];
    level_of_detail(texcoord_steps_at(triangles, f.triangle[k], l, k % TILE, k / TILE), texture)
}

/// How v_texCoord changes from one pixel to the next over the 2×2 quad of
/// triangle `id`'s fragment at pixel (x, y) (any origin with even
/// coordinates: only the quad matters), λ_1, λ_2 = `l` there: along x, and
/// along y. GL's derivatives, in texture coordinates, whatever the texture.
pub fn texcoord_steps_at(triangles: &Triangles, id: u32, l: [f32; 2], x: usize, y: usize) -> [Vec2; 2] {
    let (cov, tri) = (triangles.coverage(id), triangles.interpolants(id));
    let [[l1x, l1y], [l2x, l2y]] = cov.barycentric_steps();
    let (qx, qy) = ((x & !1) as f32, (y & !1) as f32);
    let (x, y) = (x as f32, y as f32);
    let (l1, l2) = (l[0] + l1x * (qx - x) + l1y * (qy - y), l[1] + l2x * (qx - x) + l2y * (qy - y));
    let uv = |dx: f32, dy: f32| tri.interpolate([l1 + l1x * dx + l1y * dy, l2 + l2x * dx + l2y * dy]).uv;
    let o = uv(0.0, 0.0);
    [uv(1.0, 0.0) - o, uv(0.0, 1.0) - o]
}

/// GL's level of detail λ of `texture` for texture coordinate steps
/// `steps` ([`texcoord_steps_at`]): log2 of the longer step, in this
/// texture's texels (each texture its own: a map of another size than the
/// diffuse texture has another λ).
pub fn level_of_detail(steps: [Vec2; 2], texture: &Texture) -> f32 {
    let size = Vec2::new(texture.width() as f32, texture.height() as f32);
    let rho = (steps[0] * size).length().max((steps[1] * size).length());
    if rho.is_finite() && rho > 0.0 {
        rho.log2()
    } else {
        0.0
    }
}

/// A normal map's texel as a tangent-space vector: (c·255 − 128) / 127 per
/// channel, so that 128 is exactly 0 and (128, 128, 255) is exactly +z (a
/// flat map changes nothing).
#[inline]
pub fn decode_normal(c: Vec3) -> Vec3 {
    ((c * 255.0 - Vec3::splat(128.0)) / 127.0).clamp(Vec3::NEG_ONE, Vec3::ONE)
}

/// The tangent frame a normal map needs, for triangle `id` at pixel (x, y)
/// (λ = `l` there), without precomputed tangents: from the screen-space
/// derivatives of the world position and the texture coordinates over the
/// triangle's plane (Schüler's cotangent frame), with `n` the interpolated
/// normal. `None` where the texture coordinates do not vary (no frame).
pub fn cotangent_frame(
    triangles: &Triangles,
    rays: &PixelRays,
    id: u32,
    l: [f32; 2],
    (x, y): (f32, f32),
    n: Vec3,
) -> Option<[Vec3; 2]> {
    let (cov, tri) = (triangles.coverage(id), triangles.interpolants(id));
    let [[l1x, l1y], [l2x, l2y]] = cov.barycentric_steps();
    // position and uv at this pixel and its right and lower neighbours,
    // extrapolated on the triangle's plane
    let at = |dx: f32, dy: f32| {
        let l = [l[0] + l1x * dx + l1y * dy, l[1] + l2x * dx + l2y * dy];
        let w = 1.0 / tri.at(l)[0];
        (rays.position(x + dx, y + dy, w), tri.interpolate(l).uv)
    };
    let (p0, uv0) = at(0.0, 0.0);
    let (px, uvx) = at(1.0, 0.0);
    let (py, uvy) = at(0.0, 1.0);
    // dFdx and dFdy as GL has them: GL's window y goes up, ours down
    let (dp1, dp2, duv1, duv2) = (px - p0, p0 - py, uvx - uv0, uv0 - uvy);
    let n = crate::math::normalize_vec3(n);
    let dp2perp = dp2.cross(n);
    let dp1perp = n.cross(dp1);
    let t = dp2perp * duv1.x + dp1perp * duv2.x;
    let b = dp2perp * duv1.y + dp1perp * duv2.y;
    let scale = t.length_squared().max(b.length_squared());
    if !(scale > 0.0 && scale.is_finite()) {
        return None;
    }
    let inv = 1.0 / scale.sqrt();
    let (t, b) = (t * inv, b * inv);
    (t.is_finite() && b.is_finite()).then_some([t, b])
}

/// What [`shade_fragment`] needs beyond the varyings for the fragment of
/// triangle `id` at pixel (x, y), λ = `l` there, with clip-space `w` and
/// interpolated `normal`: its position (if a light needs it), facing,
/// texture level of detail and tangent frame (if asked for).
#[allow(clippy::too_many_arguments)]
pub fn at_fragment(
    u: &FragmentUniforms,
    triangles: &Triangles,
    id: u32,
    l: [f32; 2],
    (x, y): (usize, usize),
    w: f32,
    normal: Vec3,
) -> At {
    let (px, py) = (x as f32, y as f32);
    At {
        position: if needs_position(u.lights) { u.rays.position(px, py, w) } else { Vec3::ZERO },
        back_facing: is_back_facing(triangles.interpolants(id).draw),
        texcoord_steps: match u.filter {
            Filter::Trilinear => texcoord_steps_at(triangles, id, l, x, y),
            _ => [Vec2::ZERO; 2],
        },
        tangents: u.normal_map.and_then(|_| cotangent_frame(triangles, &u.rays, id, l, (px, py), normal)),
    }
}

/// Does any light need the fragment's position (a point or spot light, or
/// a shadow map)?
pub fn needs_position(lights: &[Light]) -> bool {
    lights.iter().any(|l| !l.is_directional() || l.shadow.is_on())
}

/// The fragment shader for one fragment, as the chapter writes it: its
/// colour before clamping (and before the output transform). [`shade_tile`]
/// runs the same operations on sixteen fragments at once (a test holds the
/// two to the same bytes).
#[inline]
pub fn shade_fragment(u: &FragmentUniforms, f: &Varyings, at: &At) -> Vec3 {
    shade_inputs(u, &fragment_inputs(u, f, at))
}

/// The fragment shader's second half: the colour of [`fragment_inputs`]'
/// result (before clamping and the output transform).
pub fn shade_inputs(u: &FragmentUniforms, inputs: &Inputs) -> Vec3 {
    match inputs {
        Inputs::Gouraud { d, s, m_d } => *d * *m_d + *s,
        Inputs::PerFragment(surface) => lighting::phong::<_, false>(Scalar, &u.model, surface, None).into(),
    }
}

/// What the model is given at one fragment: the shader's first half.
#[derive(Clone, Copy, Debug)]
pub enum Inputs {
    /// Gouraud shading: the vertex stage's diffuse light D and the rest S,
    /// interpolated, and m_d; the colour is D ⊗ m_d + S.
    Gouraud {
        /// D, interpolated.
        d: Vec3,
        /// S, interpolated.
        s: Vec3,
        /// m_d.
        m_d: Vec3,
    },
    /// Phong or flat shading: n (normalised, normal-mapped, flipped on a
    /// two-sided back face), v (normalised), p, m_d and the maps' m_s, m_e.
    PerFragment(Surface<f32>),
}

/// The fragment shader's first half for one fragment: m_d sampled, n and v
/// normalised ([`shade_fragment`] then runs the model on them; `explain`
/// reports them).
pub fn fragment_inputs(u: &FragmentUniforms, f: &Varyings, at: &At) -> Inputs {
    let srgb = u.output.colour == ColourSpace::Srgb;
    let m_d = match u.texture {
        Some(t) if srgb || u.filter == Filter::Trilinear => {
            t.sample_lod(f.uv, u.filter, level_of_detail(at.texcoord_steps, t), srgb)
        }
        Some(t) => t.sample(f.uv, u.filter),
        None => u.material.diffuse,
    };
    // beyond the chapter: the vertex colour scales m_d, as glTF's COLOR_0
    // scales its base colour
    let m_d = if u.vertex_colours { m_d * f.colour } else { m_d };
    let (p, back) = (at.position, at.back_facing);
    if u.shading == Shading::Gouraud {
        // the vertex stage's D and S, interpolated (maps of m_s and m_e,
        // per fragment by nature, do not apply)
        return Inputs::Gouraud { d: f.normal, s: f.view, m_d };
    }
    let maps = if u.specular_map.is_none() && u.emissive_map.is_none() {
        None
    } else {
        let mut m = *u.material;
        if let Some(t) = u.specular_map {
            // a grey level is data, never sRGB-encoded
            let c = t.sample_lod(f.uv, u.filter, level_of_detail(at.texcoord_steps, t), false);
            m.specular *= (c.x + c.y + c.z) / 3.0;
        }
        if let Some(t) = u.emissive_map {
            m.emissive *= t.sample_lod(f.uv, u.filter, level_of_detail(at.texcoord_steps, t), srgb);
        }
        Some(Maps {
            m_s: m.specular,
            m_e: Some(lighting::emissive(m.emissive)).filter(|e| u.model.terms.emissive && *e != Vec3::ZERO),
        })
    };
    // A zero or NaN vector has no direction; GLSL's normalize gives NaN,
    // which lights nothing, and n = 0 here does the same (no diffuse, no
    // specular: lighting::facing). A normal map does not give it one.
    let n = crate::math::normalize_vec3(f.normal);
    let n = match (u.normal_map, at.tangents) {
        (Some(t), Some([tangent, bitangent])) if n != Vec3::ZERO => {
            let m = decode_normal(t.sample_lod(f.uv, u.filter, level_of_detail(at.texcoord_steps, t), false));
            crate::math::normalize_vec3(tangent * m.x + bitangent * m.y + n * m.z)
        }
        _ => n,
    };
    let n = if u.two_sided && back { -n } else { n };
    let v = crate::math::normalize_vec3(f.view);
    let lit = u.lit(p, n);
    Inputs::PerFragment(Surface { n: n.into(), v: v.into(), p: Some(p.into()), m_d: m_d.into(), maps, lit })
}

/// Where a tile is in the image.
#[derive(Clone, Copy, Debug)]
pub struct TileTarget {
    /// Left pixel column of the tile.
    pub ox: usize,
    /// Top pixel row of the tile.
    pub oy: usize,
    /// Pixels of the tile inside the image.
    pub tile_w: usize,
    /// Rows of the tile inside the image.
    pub tile_h: usize,
}

/// The fragment stage of one tile: every pixel that kept a fragment is
/// shaded, eight at a time, and written as 8-bit RGB to `band` (the
/// framebuffer rows of this row of tiles).
///
/// The lanes run as AVX2 where `isa` has it. `triangles` gives trilinear
/// filtering its texture-coordinate derivatives (the set-up triangles'
/// planes, as GL's derivatives come from the rasterizer's).
pub fn shade_tile(
    isa: Isa,
    uniforms: &[FragmentUniforms],
    triangles: &Triangles,
    fragments: &TileFragments,
    target: TileTarget,
    rows: &mut TileRows,
) {
    #[cfg(target_arch = "x86_64")]
    if let Some(avx2) = isa.avx2() {
        crate::simd::x86_64::fragment::shade_tile(avx2, uniforms, triangles, fragments, target, rows);
        return;
    }
    shade_tile_lanes(isa, uniforms, triangles, fragments, target, rows);
}

/// [`shade_tile`] in portable lanes (compiled for AVX2 too, by
/// `simd::x86_64::fragment`, with `isa` its token for the gathers).
#[inline(always)]
pub fn shade_tile_lanes(
    isa: Isa,
    uniforms: &[FragmentUniforms],
    triangles: &Triangles,
    fragments: &TileFragments,
    target: TileTarget,
    rows: &mut TileRows,
) {
    // sixteen pixels of a row (two of the rasterizer's groups) at a time
    const N: usize = 2 * LANES;
    let paths: Vec<Path> = uniforms.iter().map(FragmentUniforms::path).collect();
    for y in 0..target.tile_h {
        for x0 in (0..target.tile_w).step_by(N) {
            let k = y * TILE + x0;
            let lanes = N.min(target.tile_w - x0); // fewer past the image's edge
            let mut left = 0u32;
            for (i, &z) in fragments.depth[k..k + N].iter().enumerate() {
                left |= ((z < 1.0) as u32) << i;
            }
            left &= (1u32 << lanes) - 1;
            if left == 0 {
                continue;
            }
            let draws: [u32; N] = fragments.draw[k..k + N].try_into().expect("16 lanes");
            // usually one draw call (and one facing) covers all of them;
            // otherwise each in turn
            while left != 0 {
                let draw = draws[left.trailing_zeros() as usize];
                let mut mine = 0u32;
                for (i, &d) in draws.iter().enumerate() {
                    mine |= ((d == draw) as u32) << i;
                }
                mine &= left;
                left &= !mine;
                let at = |j: usize| F::<N>(fragments.varyings[j][k..k + N].try_into().expect("16 lanes"));
                let index = draw_call(draw) as usize;
                let u = &uniforms[index];
                let varyings = [at(0), at(1), at(2), at(3), at(4), at(5), at(6), at(7)];
                let out = &mut rows.row(y)[3 * x0..];
                let colour = match paths[index] {
                    // the chapter's own: lanes straight to 8 bits
                    Path::Chapter => shade_lanes::<N>(isa, u, varyings, mine, None),
                    Path::Fused if !u.model.shadowed() => shade_lanes::<N>(isa, u, varyings, mine, None),
                    Path::Fused | Path::Lanes => {
                        let at = lanes_at(u, triangles, fragments, k, target.ox + x0, target.oy + y, draw, mine);
                        shade_lanes::<N>(isa, u, varyings, mine, Some(&at))
                    }
                    Path::Scalar => {
                        let at = Group { triangles, fragments, k, x: target.ox + x0, y: target.oy + y, lanes };
                        shade_lanes_scalar(u, &at, varyings, mine)
                    }
                };
                let mut colour = colour;
                if !u.output.is_identity() {
                    apply_output(&u.output, &mut colour);
                }
                write_group(colour, mine, lanes, out);
            }
        }
    }
}

/// The output merge of a group: 8-bit RGB, packed per pixel, for the lanes
/// in `mine` (of the first `lanes`) into `out`, which starts at the first.
#[inline(always)]
fn write_group<const N: usize>(colour: V<N>, mine: u32, lanes: usize, out: &mut [u8]) {
    let rgb = crate::simd::portable::pack_rgb8(colour.x, colour.y, colour.z);
    if mine == (1 << N) - 1 {
        // all sixteen: one 48-byte write
        let mut bytes = [0u8; 48];
        for (chunk, px) in bytes.chunks_exact_mut(3).zip(rgb) {
            chunk.copy_from_slice(&px.to_le_bytes()[..3]);
        }
        out[..3 * N].copy_from_slice(&bytes[..3 * N]);
    } else {
        for (i, px) in rgb.iter().enumerate().take(lanes) {
            if mine & (1 << i) != 0 {
                out[3 * i..3 * i + 3].copy_from_slice(&px.to_le_bytes()[..3]);
            }
        }
    }
}

/// The world positions (for point and spot lights) and the facing of a
/// group of 16 fragments.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn lanes_at<const N: usize>(
    u: &FragmentUniforms,
    triangles: &Triangles,
    f: &TileFragments,
    k: usize,
    x: usize,
    y: usize,
    draw: u32,
    mine: u32,
) -> LanesAt<N> {
    let mut position = V::<N>::default();
    if needs_position(u.lights) {
        for i in 0..N {
            let p = u.rays.position((x + i) as f32, y as f32, f.w[k + i]);
            (position.x.0[i], position.y.0[i], position.z.0[i]) = (p.x, p.y, p.z);
        }
    }
    let srgb = u.output.colour == ColourSpace::Srgb;
    let m_d = match u.texture {
        Some(t) if srgb || u.filter == Filter::Trilinear => {
            let mut m = V::<N>::default();
            for i in (0..N).filter(|i| mine & (1 << i) != 0) {
                let lod =
                    if u.filter == Filter::Trilinear { fragment_level_of_detail(triangles, f, k + i, t) } else { 0.0 };
                let uv = Vec2::new(f.varyings[6][k + i], f.varyings[7][k + i]);
                let c = t.sample_lod(uv, u.filter, lod, srgb);
                (m.x.0[i], m.y.0[i], m.z.0[i]) = (c.x, c.y, c.z);
            }
            Some(m)
        }
        _ => None,
    };
    // beyond the chapter: each fragment's vertex colour, m_d's factor
    let colour = u.vertex_colours.then(|| {
        let mut c = V::<N>::default();
        for i in (0..N).filter(|i| mine & (1 << i) != 0) {
            let l = [f.lambda1[k + i], f.lambda2[k + i]];
            let rgb = triangles.colour(f.triangle[k + i], l).unwrap_or_default();
            (c.x.0[i], c.y.0[i], c.z.0[i]) = (rgb.x, rgb.y, rgb.z);
        }
        c
    });
    LanesAt { position, back_facing: is_back_facing(draw), m_d, colour }
}

/// Where a group of fragments is, for [`shade_lanes_scalar`].
struct Group<'a> {
    triangles: &'a Triangles,
    fragments: &'a TileFragments,
    /// Tile index of the first fragment.
    k: usize,
    /// Image column and row of the first fragment.
    x: usize,
    y: usize,
    /// How many of the 16 lie inside the image.
    lanes: usize,
}

/// Beyond the chapter: the scalar fragment shader, lane by lane, for the
/// lanes in `mine` (kept out of line so the chapter's SIMD loop stays tight).
#[inline(never)]
fn shade_lanes_scalar<const N: usize>(u: &FragmentUniforms, g: &Group, varyings: [F<N>; 8], mine: u32) -> V<N> {
    let f = g.fragments;
    let mut c = V::<N>::default();
    for i in 0..g.lanes {
        if mine & (1 << i) == 0 {
            continue;
        }
        let v = |j: usize| varyings[j].0[i];
        let k = g.k + i;
        let l = [f.lambda1[k], f.lambda2[k]];
        let vary = Varyings {
            normal: Vec3::new(v(0), v(1), v(2)),
            view: Vec3::new(v(3), v(4), v(5)),
            uv: Vec2::new(v(6), v(7)),
            colour: g.triangles.colour(f.triangle[k], l).unwrap_or_default(),
        };
        let at = at_fragment(u, g.triangles, f.triangle[k], l, (g.x + i, g.y), f.w[k], vary.normal);
        let rgb = shade_fragment(u, &vary, &at);
        (c.x.0[i], c.y.0[i], c.z.0[i]) = (rgb.x, rgb.y, rgb.z);
    }
    c
}

/// Exposure, tone map and encoding of N colours (out of line, as above).
#[inline(never)]
fn apply_output<const N: usize>(t: &OutputTransform, colour: &mut V<N>) {
    for i in 0..N {
        let c = t.apply(Vec3::new(colour.x.0[i], colour.y.0[i], colour.z.0[i]));
        (colour.x.0[i], colour.y.0[i], colour.z.0[i]) = (c.x, c.y, c.z);
    }
}

/// The fragment shader on N fragments (`v`: the components of
/// `v_normal`, `v_view` and `v_texCoord`); `lanes` marks the real ones (the
/// texture is sampled only for those). Without `at`, the chapter's case.
#[inline(always)]
fn shade_lanes<const N: usize>(
    isa: Isa,
    u: &FragmentUniforms,
    v: [F<N>; 8],
    lanes: u32,
    at: Option<&LanesAt<N>>,
) -> V<N> {
    let s = Portable::<N>;
    let normal = V3 { x: v[0], y: v[1], z: v[2] };
    let view = V3 { x: v[3], y: v[4], z: v[5] };
    let m_d = match (u.texture, at.and_then(|a| a.m_d)) {
        (_, Some(m)) => m,
        (None, None) => V3::splat(s, u.material.diffuse),
        (Some(t), None) => sample_lanes::<N>(isa, u, t, v, lanes),
    };
    let m_d = match at.and_then(|a| a.colour) {
        Some(c) => V3 { x: m_d.x * c.x, y: m_d.y * c.y, z: m_d.z * c.z },
        None => m_d,
    };
    let (n, v) = (crate::math::normalize(s, normal), crate::math::normalize(s, view));
    match at {
        None => {
            let at = Surface { n, v, p: None, m_d, maps: None, lit: None };
            lighting::phong::<_, true>(s, &u.model, &at, None)
        }
        Some(at) => {
            // beyond the chapter: n flipped on back faces, lights of every kind
            let n = if u.two_sided && at.back_facing { -n } else { n };
            let lit = if u.model.shadowed() { lit_lanes(u, &at.position, &n, lanes) } else { None };
            let at = Surface { n, v, p: Some(at.position), m_d, maps: None, lit };
            lighting::phong::<_, false>(s, &u.model, &at, None)
        }
    }
}

/// Each shadowing light's share lit at N fragments (positions `p`, unit
/// normals `n`), for the lanes in `lanes`; `None` where every share is 1.
#[inline(never)]
fn lit_lanes<const N: usize>(
    u: &FragmentUniforms,
    p: &V<N>,
    n: &V<N>,
    lanes: u32,
) -> Option<[F<N>; MAX_SHADOWED_LIGHTS]> {
    let maps = u.shadows?;
    let mut lit = [F::<N>([1.0; N]); MAX_SHADOWED_LIGHTS];
    let mut wholly_lit = true;
    for terms in &u.model.lights {
        if let Some((slot, map)) = terms.shadow_slot.and_then(|s| Some((s, maps.map(s)?))) {
            let share = map.lit_lanes(&terms.light, [&p.x.0, &p.y.0, &p.z.0], [&n.x.0, &n.y.0, &n.z.0], lanes);
            wholly_lit &= share.iter().all(|&s| s == 1.0);
            lit[slot] = F(share);
        }
    }
    // (every share 1, as over most of a lit surface: the model without
    // shares, the same bits, as c · 1 = c)
    (!wholly_lit).then_some(lit)
}

/// m_d of N fragments from a bilinear or nearest texture in linear colour
/// (the AVX2 gather where `isa` has it); `lanes` marks the real ones.
#[inline(always)]
fn sample_lanes<const N: usize>(isa: Isa, u: &FragmentUniforms, t: &Texture, v: [F<N>; 8], lanes: u32) -> V<N> {
    let mut m = V::<N>::default();
    #[cfg(target_arch = "x86_64")]
    if let (Some(avx2), Filter::Bilinear) = (isa.avx2(), u.filter) {
        // eight at a time, the gather's width
        for half in (0..N).step_by(LANES) {
            let c = crate::simd::x86_64::texture::sample_bilinear(avx2, t, v[6].part(half), v[7].part(half));
            m.x.0[half..half + LANES].copy_from_slice(&c.x.0);
            m.y.0[half..half + LANES].copy_from_slice(&c.y.0);
            m.z.0[half..half + LANES].copy_from_slice(&c.z.0);
        }
        return m;
    }
    let _ = isa;
    for i in 0..N {
        if lanes & (1 << i) != 0 {
            let c = t.sample(Vec2::new(v[6].0[i], v[7].0[i]), u.filter);
            (m.x.0[i], m.y.0[i], m.z.0[i]) = (c.x, c.y, c.z);
        }
    }
    m
}

/// What [`shade_lanes`] needs beyond the chapter's case.
struct LanesAt<const N: usize> {
    position: V<N>,
    back_facing: bool,
    /// m_d already sampled lane by lane (trilinear or sRGB textures).
    m_d: Option<V<N>>,
    /// Each fragment's vertex colour, where the draw call has them.
    colour: Option<V<N>>,
}

#[cfg(test)]
mod tests;
