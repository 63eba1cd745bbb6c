//! Why a pixel has its colour, in the chapter's terms: `phong explain`.
//!
//! For a pixel (x, y) of the image (origin at the top left, x to the
//! right, y down, as in the PNG), the story of its colour: the fragment that
//! won the depth test (object, triangle, barycentrics, depth, world
//! position), the shader's inputs (the interpolated and normalised n, v, the
//! texture coordinate, the texels read and m_d), each light's l, n·l,
//! r = 2n(n·l) − l, r·v and its three terms, m_e, the sum, and the 8-bit
//! value; and every other fragment that covered the pixel, with why it
//! lost.
//!
//! Nothing here is a second renderer. The frame is rendered as `phong
//! render` renders it and `rgb8` is its pixel; the winning fragment is found
//! with the pipeline's own setup, fill rule and depth test; the shader's
//! inputs come from [`fragment::fragment_inputs`] and the terms from
//! [`lighting::light_at`], the same source every path runs, and the sum from
//! [`fragment::shade_inputs`] (the shader's second half). `computed_rgb8`
//! is what those give; it equals `rgb8` on every single-sample pixel (tests/explain.rs holds them
//! to it on a dense grid); with multisampling `rgb8` is the resolve of the
//! pixel's samples and the explanation is of the fragment at its centre.

pub mod text;

use glam::{DVec3, Vec3};
use serde::Serialize;

use crate::colour::to_rgb8;
use crate::error::{Error, Result};
use crate::lighting::{self, LightKind, SpecularModel};
use crate::options::{Cull, Shading};
use crate::pipeline::fragment::{self, Inputs, PixelRays};
use crate::pipeline::setup::{draw_call, TILE};
use crate::pipeline::{RenderOptions, Renderer};
use crate::scene::Scene;
use crate::simd::Scalar;

/// The story of one pixel.
#[derive(Clone, Debug, Serialize)]
pub struct Explanation {
    /// Column, from the left.
    pub x: u32,
    /// Row, from the top.
    pub y: u32,
    /// No fragment covers the pixel: it is the clear colour.
    pub background: bool,
    /// The pixel as `phong render` writes it.
    pub rgb8: [u8; 3],
    /// Coverage samples per pixel (1: the chapter's).
    pub samples: u32,
    /// Which sample is explained: with multisampling, the fragment at the
    /// pixel's centre, where every triangle is shaded.
    pub sample: &'static str,
    /// The fragment that won the depth test, if any.
    #[serde(flatten)]
    pub fragment: Option<Fragment>,
    /// Every other fragment that covered the pixel's centre, nearest first.
    pub others: Vec<Other>,
}

/// The winning fragment and how the shader lit it.
#[derive(Clone, Debug, Serialize)]
pub struct Fragment {
    /// The object (draw call), 0-based in the scene's order.
    pub object: usize,
    /// Where its mesh came from.
    pub mesh: Option<String>,
    /// Its material's name in the mesh file (an OBJ's `usemtl`, a glTF
    /// material's name), where it has one.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub material: Option<String>,
    /// The triangle's index in that mesh.
    pub triangle: u32,
    /// Its three vertex indices in the mesh.
    pub vertices: [u32; 3],
    /// Perspective-correct barycentric weights of the fragment's world
    /// position in the mesh triangle (vertex 0, 1, 2).
    pub barycentric: [f64; 3],
    /// Window depth, 0 at the near plane, 1 at the far.
    pub depth: f32,
    /// The point in world space, p.
    pub position: [f32; 3],
    /// How it was shaded.
    pub shading: &'static str,
    /// `v_normal` as interpolated, before normalising (the face normal
    /// under flat shading). Under Gouraud: the interpolated diffuse light D.
    pub normal_interpolated: [f32; 3],
    /// n: the unit normal the model used (after a normal map and a
    /// two-sided flip).
    pub normal: [f32; 3],
    /// `v_view` as interpolated, before normalising. Under Gouraud: the
    /// interpolated rest S.
    pub view_interpolated: [f32; 3],
    /// v: the unit view vector the model used.
    pub view: [f32; 3],
    /// The texture coordinate (s, t), or none where the object has no
    /// texture.
    pub texcoord: Option<[f32; 2]>,
    /// The texels read on level 0, with their weights.
    pub texels: Vec<Texel>,
    /// The interpolated vertex colour, where the object draws them.
    pub vertex_colour: Option<[f32; 3]>,
    /// m_d: the filtered texture, or the material's diffuse colour (times
    /// the vertex colour, where there is one).
    pub m_d: [f32; 3],
    /// m_s as used (a specular map's grey level included).
    pub m_s: [f32; 3],
    /// m_a.
    pub m_a: [f32; 3],
    /// sh.
    pub shininess: f32,
    /// m_e as added (a map included; zero where the term is off).
    pub emissive: [f32; 3],
    /// Each light, in the scene's order.
    pub lights: Vec<LightReport>,
    /// Under Gouraud shading: the three vertices' D and S, which the
    /// fragment's are interpolated from.
    pub gouraud_vertices: Option<[GouraudVertex; 3]>,
    /// The colour before clamping: Σ terms + m_e (under Gouraud,
    /// D ⊗ m_d + S).
    pub sum: [f32; 3],
    /// After the output transform (exposure, tone map, sRGB), if any.
    pub transformed: [f32; 3],
    /// Clamped to [0, 1].
    pub clamped: [f32; 3],
    /// The 8-bit value this explanation computes.
    pub computed_rgb8: [u8; 3],
}

/// One texel a sample read.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct Texel {
    /// Column, from the left.
    pub x: u32,
    /// Row, from the bottom (GL's t = 0).
    pub y: u32,
    /// Its weight.
    pub weight: f32,
    /// Its value.
    pub rgb8: [u8; 3],
}

/// One light at the fragment.
#[derive(Clone, Debug, Serialize)]
pub struct LightReport {
    /// `directional`, `point` or `spot`.
    pub kind: &'static str,
    /// l: the unit vector toward the light.
    pub l: [f32; 3],
    /// n·l.
    pub n_dot_l: f32,
    /// r = 2n(n·l) − l (Blinn-Phong: h = normalize(l + v)).
    pub r: [f32; 3],
    /// r·v (Blinn-Phong: n·h).
    pub r_dot_v: f32,
    /// `phong` (r·v) or `blinn-phong` (n·h).
    pub specular_model: &'static str,
    /// Point and spot lights: 1 / (k_c + k_l d + k_q d²) times the cone;
    /// 1 for a directional light.
    pub factor: f32,
    /// Spot lights: the cone's smoothstep alone.
    pub cone: Option<f32>,
    /// max(n·l, 0) s_d ⊗ m_d, times the factor.
    pub diffuse: [f32; 3],
    /// max(r·v, 0)^sh s_s ⊗ m_s, times the factor (zero where gated off).
    pub specular: [f32; 3],
    /// s_a ⊗ m_a, times the factor.
    pub ambient: [f32; 3],
    /// Where the light casts shadows: the shadow test at this fragment
    /// (diffuse and specular above are already times its share lit).
    pub shadow: Option<ShadowReport>,
}

/// The shadow test of one light at a fragment.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct ShadowReport {
    /// `hard` or `pcf`.
    pub mode: &'static str,
    /// d: the fragment's depth along the light camera's axis (world units).
    pub light_depth: f32,
    /// d_s: the depth stored at its texel (`None` where nothing was drawn
    /// there, or the fragment is outside the map).
    pub stored_depth: Option<f32>,
    /// The bias allowed (world units).
    pub bias: f32,
    /// Samples the fragment is in front of (d − bias ≤ d_s).
    pub lit_samples: u32,
    /// Samples compared: 1 (hard) or 9 (PCF's 3×3).
    pub samples: u32,
    /// lit_samples / samples: the light's share that reaches the fragment.
    pub lit: f32,
}

/// A vertex's lighting under Gouraud shading.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct GouraudVertex {
    /// D: Σ max(n·l, 0) s_d.
    pub d: [f32; 3],
    /// S: the specular and ambient terms and m_e.
    pub s: [f32; 3],
}

/// A fragment that covered the pixel and lost.
#[derive(Clone, Debug, Serialize)]
pub struct Other {
    /// Its object.
    pub object: usize,
    /// Its triangle in that object's mesh.
    pub triangle: u32,
    /// Its window depth (none for a culled triangle, which is never set up).
    pub depth: Option<f32>,
    /// Why it lost: `depth test` (farther, or as near and drawn later),
    /// `culled` (its facing is culled), `far plane` (depth ≥ 1), `alpha
    /// mask` (discarded: its alpha is below the cutoff).
    pub lost: &'static str,
}

/// The shadow test of `light` at `surface`, where it casts shadows.
fn shadow_report(
    u: &crate::pipeline::fragment::FragmentUniforms,
    light: &lighting::LightTerms,
    surface: &lighting::Surface<f32>,
) -> Option<ShadowReport> {
    let map = u.shadows?.map(light.shadow_slot?)?;
    let look = map.lookup(&light.light, Vec3::from(surface.p?), Vec3::from(surface.n));
    Some(ShadowReport {
        mode: match map.mode {
            lighting::ShadowMode::Pcf => "pcf",
            _ => "hard",
        },
        light_depth: look.depth,
        stored_depth: look.stored.is_finite().then_some(look.stored),
        bias: look.bias,
        lit_samples: look.lit_samples,
        samples: look.samples,
        lit: look.lit,
    })
}

/// Explains each of `pixels` of `scene` rendered with `options`.
///
/// A pixel outside the image is an error naming it and the image size.
pub fn explain(scene: &Scene, options: &RenderOptions, pixels: &[(u32, u32)]) -> Result<Vec<Explanation>> {
    let (w, h) = (scene.output.width, scene.output.height);
    if let Some(&(x, y)) = pixels.iter().find(|&&(x, y)| x >= w || y >= h) {
        return Err(Error::input(
            std::path::Path::new("--pixel"),
            format!("pixel {x},{y} is outside the {w}×{h} image: expected x < {w} and y < {h}"),
        ));
    }
    // the frame, whose set-up triangles and bins (kept by the renderer)
    // then say which fragments cover each pixel
    let mut renderer = Renderer::default();
    renderer.record_sources = true;
    let image = renderer.render(scene, options);
    // the same scene with nothing culled: what the culled triangles were
    let uncull = culled_scene(scene);
    let mut all = Renderer::default();
    if let Some(uncull) = &uncull {
        all.geometry(uncull, options, true);
        all.bin(w, h);
    }
    let rays = PixelRays::new(&scene.camera, w, h);
    let uniforms = crate::pipeline::fragment_uniforms(scene, options, rays, renderer.shadows.as_ref());
    let masks = crate::pipeline::alpha_masks(scene, options);
    let alpha_test = masks.as_deref().map(|masks| crate::pipeline::fragment::AlphaTest { masks });
    let mut out = Vec::with_capacity(pixels.len());
    for &(x, y) in pixels {
        let mut covering = covering_in(&renderer, x, y);
        if let Some(test) = alpha_test {
            for c in &mut covering {
                c.discarded = !test.keeps(&renderer.triangles, c.id, c.l);
            }
        }
        let winner = covering
            .iter()
            .filter(|c| c.depth < 1.0 && !c.discarded)
            .min_by(|a, b| (a.depth, a.id).partial_cmp(&(b.depth, b.id)).unwrap_or(std::cmp::Ordering::Equal));
        let mut others: Vec<Other> = covering
            .iter()
            .filter(|c| Some(c.id) != winner.map(|w| w.id))
            .map(|c| Other {
                object: c.object,
                triangle: c.source,
                depth: Some(c.depth),
                lost: if c.discarded {
                    "alpha mask"
                } else if c.depth >= 1.0 {
                    "far plane"
                } else {
                    "depth test"
                },
            })
            .collect();
        if uncull.is_some() {
            for c in covering_in(&all, x, y) {
                let drawn = covering.iter().any(|d| d.object == c.object && d.source == c.source);
                if !drawn {
                    others.push(Other { object: c.object, triangle: c.source, depth: None, lost: "culled" });
                }
            }
        }
        others.sort_by(|a, b| a.depth.unwrap_or(f32::INFINITY).total_cmp(&b.depth.unwrap_or(f32::INFINITY)));
        let fragment = winner.map(|c| shade(scene, &renderer, &uniforms, c, x, y));
        out.push(Explanation {
            x,
            y,
            background: fragment.is_none(),
            rgb8: image.pixel(x, y),
            samples: scene.output.samples,
            sample: if scene.output.samples > 1 {
                "the pixel centre (where each triangle is shaded)"
            } else {
                "the pixel"
            },
            fragment,
            others,
        });
    }
    Ok(out)
}

/// `scene` with no face culled, if any object culls.
fn culled_scene(scene: &Scene) -> Option<Scene> {
    if scene.objects.iter().all(|o| o.options.cull == Cull::None) {
        return None;
    }
    let mut all = scene.clone();
    for o in &mut all.objects {
        o.options.cull = Cull::None;
    }
    Some(all)
}

/// A set-up triangle covering a pixel's centre.
#[derive(Clone, Copy, Debug)]
struct Covering {
    id: u32,
    object: usize,
    source: u32,
    depth: f32,
    l: [f32; 2],
    /// Discarded by its alpha mask.
    discarded: bool,
}

/// The set-up triangles of `r`'s last geometry that cover pixel (x, y)'s
/// centre, by the rasterizer's own edge functions and fill rule.
fn covering_in(r: &Renderer, x: u32, y: u32) -> Vec<Covering> {
    let (tx, ty) = (x as usize / TILE, y as usize / TILE);
    let mut scratch = crate::pipeline::bins::TileScratch::default();
    let ids: Vec<u32> = r.bins.tile(tx, ty, &mut scratch).in_draw_order().collect();
    let mut out = Vec::new();
    for id in ids {
        let c = r.triangles.coverage(id);
        let b = c.bbox();
        let (xi, yi) = (x as i32, y as i32);
        if xi < b[0] || xi > b[2] || yi < b[1] || yi > b[3] {
            continue;
        }
        let e = c.edges_at(xi, yi);
        if (e[0] | e[1] | e[2]) < 0 {
            continue;
        }
        let l = c.barycentrics(e);
        let object = draw_call(r.triangles.interpolants(id).draw) as usize;
        let source = r.triangles.source(id).unwrap_or(u32::MAX);
        out.push(Covering { id, object, source, depth: c.depth(l), l, discarded: false });
    }
    out
}

fn arr(v: Vec3) -> [f32; 3] {
    v.to_array()
}

/// The winning fragment, shaded as the fragment stage shades it, with the
/// model's terms spelled out.
fn shade(
    scene: &Scene,
    r: &Renderer,
    uniforms: &[fragment::FragmentUniforms],
    c: &Covering,
    x: u32,
    y: u32,
) -> Fragment {
    let u = &uniforms[c.object];
    let object = &scene.objects[c.object];
    let tri = r.triangles.interpolants(c.id);
    let mut varyings = tri.interpolate(c.l);
    let vertex_colour = r.triangles.colour(c.id, c.l).filter(|_| u.vertex_colours);
    varyings.colour = vertex_colour.unwrap_or_default();
    let w = 1.0 / tri.at(c.l)[0];
    let at = fragment::at_fragment(u, &r.triangles, c.id, c.l, (x as usize, y as usize), w, varyings.normal);
    let p = u.rays.position(x as f32, y as f32, w);
    let vertices = object.mesh.triangles.get(c.source as usize).copied().unwrap_or([0; 3]);
    let barycentric = barycentric(scene, c.object, vertices, p);
    let inputs = fragment::fragment_inputs(u, &varyings, &at);
    let sum = fragment::shade_inputs(u, &inputs);
    let transformed = if u.output.is_identity() { sum } else { u.output.apply(sum) };
    let unit = |x: f32| crate::math::clamp01(Scalar, x);
    let clamped = Vec3::new(unit(transformed.x), unit(transformed.y), unit(transformed.z));
    let textured = u.texture.filter(|_| object.mesh.has_texcoords());
    let texels = match textured {
        Some(t) => t
            .taps(varyings.uv, u.filter)
            .into_iter()
            .map(|t| Texel { x: t.x, y: t.y, weight: t.weight, rgb8: t.rgb })
            .collect(),
        None => Vec::new(),
    };
    let model = &u.model;
    let (n, v, m_d, m_s, emissive, lights, gouraud_vertices) = match inputs {
        Inputs::PerFragment(surface) => {
            let lights = model
                .lights
                .iter()
                .map(|light| {
                    let t = lighting::light_at::<Scalar, false>(Scalar, model, light, &surface, None);
                    let factor = t.factor.unwrap_or(1.0);
                    let scaled = |v: Option<crate::simd::V3<f32>>| Vec3::from(v.unwrap_or_default()) * factor;
                    let cone = (light.light.kind == LightKind::Spot)
                        .then(|| light.light.cone(Scalar, -Vec3::from(t.l).dot(light.light.direction)));
                    LightReport {
                        kind: match light.light.kind {
                            LightKind::Directional => "directional",
                            LightKind::Point => "point",
                            LightKind::Spot => "spot",
                        },
                        l: arr(t.l.into()),
                        n_dot_l: t.n_dot_l,
                        r: arr(t.r.into()),
                        r_dot_v: t.base,
                        specular_model: match model.specular_model {
                            SpecularModel::Phong => "phong",
                            SpecularModel::BlinnPhong => "blinn-phong",
                        },
                        factor,
                        cone,
                        diffuse: arr(scaled(t.diffuse)),
                        specular: arr(scaled(t.specular)),
                        ambient: arr(scaled(t.ambient)),
                        shadow: shadow_report(u, light, &surface),
                    }
                })
                .collect();
            let (m_s, m_e) = match surface.maps {
                Some(m) => (m.m_s, m.m_e),
                None => (object.material.specular, model.m_e),
            };
            let emissive = m_e.unwrap_or(Vec3::ZERO);
            (surface.n.into(), surface.v.into(), Vec3::from(surface.m_d), m_s, emissive, lights, None)
        }
        Inputs::Gouraud { m_d, .. } => {
            let verts = &r.clip_vertices[c.object];
            let gv = vertices.map(|i| {
                let v = verts.get(i as usize).map(|v| v.varyings).unwrap_or_default();
                GouraudVertex { d: arr(v.normal), s: arr(v.view) }
            });
            (
                Vec3::ZERO,
                Vec3::ZERO,
                m_d,
                object.material.specular,
                model.m_e.unwrap_or(Vec3::ZERO),
                Vec::new(),
                Some(gv),
            )
        }
    };
    let shading = match u.shading {
        Shading::Phong => "phong",
        Shading::Gouraud => "gouraud",
        Shading::Flat => "flat",
    };
    Fragment {
        object: c.object,
        mesh: object.source.clone(),
        material: object.material_name.clone(),
        triangle: c.source,
        vertices,
        barycentric,
        depth: c.depth,
        position: arr(p),
        shading,
        normal_interpolated: arr(varyings.normal),
        normal: arr(n),
        view_interpolated: arr(varyings.view),
        view: arr(v),
        texcoord: textured.map(|_| varyings.uv.to_array()),
        texels,
        vertex_colour: vertex_colour.map(arr),
        m_d: arr(m_d),
        m_s: arr(m_s),
        m_a: arr(object.material.ambient),
        shininess: object.material.shininess,
        emissive: arr(emissive),
        lights,
        gouraud_vertices,
        sum: arr(sum),
        transformed: arr(transformed),
        clamped: arr(clamped),
        computed_rgb8: to_rgb8(transformed),
    }
}

/// The weights of world point `p` in object `o`'s mesh triangle with
/// `vertices`, in f64: the areas of the sub-triangles over the whole.
fn barycentric(scene: &Scene, o: usize, vertices: [u32; 3], p: Vec3) -> [f64; 3] {
    let object = &scene.objects[o];
    let world = |i: u32| {
        let q = object.mesh.positions.get(i as usize).copied().unwrap_or(Vec3::ZERO).as_dvec3();
        object.world.transform_point3(q)
    };
    let [a, b, c] = vertices.map(world);
    let p: DVec3 = p.as_dvec3();
    let n = (b - a).cross(c - a);
    let nn = n.length_squared();
    if nn == 0.0 || !nn.is_finite() {
        return [1.0, 0.0, 0.0];
    }
    let w1 = (p - a).cross(c - a).dot(n) / nn;
    let w2 = (b - a).cross(p - a).dot(n) / nn;
    [1.0 - w1 - w2, w1, w2]
}
