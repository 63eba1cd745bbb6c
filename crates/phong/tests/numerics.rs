//! Numerical robustness: each degenerate input has a defined result, and no
//! NaN or infinity is ever computed as a colour from inputs the scene format
//! accepts (colours within ±10⁶, shininess 0 ..= 10⁶), whatever the
//! geometry hands the fragment stage (zero, NaN, infinite, denormal normals
//! and view vectors; texture coordinates of any size).

mod common;

use glam::{Vec2, Vec3};
use phong::lighting::SpecularModel;
use phong::options::Shading;
use phong::pipeline::fragment::{shade_fragment, At, FragmentUniforms};
use phong::pipeline::vertex::Varyings;
use phong::{Filter, Light, Material, Terms};
use proptest::prelude::*;

fn light(direction: Vec3) -> Light {
    Light { direction, diffuse: Vec3::ONE, specular: Vec3::ONE, ambient: Vec3::splat(0.25), ..Light::default() }
}

fn shade(material: &Material, lights: &[Light], normal: Vec3, view: Vec3) -> Vec3 {
    let u = FragmentUniforms::new(material, None, Filter::Bilinear, lights);
    shade_fragment(&u, &Varyings { normal, view, uv: Vec2::ZERO, colour: glam::Vec3::ZERO }, &At::default())
}

fn material(shininess: f32) -> Material {
    Material {
        diffuse: Vec3::splat(0.5),
        specular: Vec3::splat(0.5),
        ambient: Vec3::splat(0.5),
        emissive: Vec3::new(0.0, 0.0, 0.125),
        shininess,
        ..Material::default()
    }
}

/// Equal but for the fast reciprocal square root in `normalize` (relative
/// error ~10⁻⁵, far below 1/255).
#[track_caller]
fn close(a: Vec3, b: Vec3) {
    assert!((a - b).abs().max_element() < 1e-3, "{a} vs {b}");
}

/// s_a ⊗ m_a + m_e: what is left when n or l has no direction.
const AMBIENT_AND_EMISSIVE: Vec3 = Vec3::new(0.125, 0.125, 0.25);

#[test]
fn a_zero_or_nan_normal_leaves_ambient_and_emissive_only() {
    let l = light(Vec3::Z);
    // n = 0: n·l = 0, r = −l, so r·v = −1 for v = l: no specular either
    for n in [Vec3::ZERO, Vec3::NAN, Vec3::new(f32::INFINITY, 0.0, 0.0), Vec3::splat(1e-30)] {
        let c = shade(&material(32.0), &[l], n, Vec3::Z);
        assert_eq!(c, AMBIENT_AND_EMISSIVE, "n = {n}");
    }
    // n = 0 and v = −l: the formula's r = −l would give r·v = 1, a full
    // highlight; GL's normalize(0) is NaN, which lights nothing, and so
    // does phong's n = 0 (r = 0)
    for sh in [32.0, 1.0, 0.0] {
        assert_eq!(shade(&material(sh), &[l], Vec3::ZERO, -Vec3::Z), AMBIENT_AND_EMISSIVE, "sh = {sh}");
    }
}

#[test]
fn a_zero_light_direction_gives_no_diffuse_and_pow_0_sh_specular() {
    // the scene format refuses it; the library defines it: l = 0, r = 0
    assert!(Light::directional(Vec3::ZERO, Vec3::ONE, Vec3::ONE, Vec3::ZERO).is_none());
    let l = light(Vec3::ZERO);
    assert_eq!(shade(&material(32.0), &[l], Vec3::Z, Vec3::Z), AMBIENT_AND_EMISSIVE);
    // sh = 0: pow(0, 0) = 0, as GL's pow gives it on llvmpipe: no specular
    assert_eq!(shade(&material(0.0), &[l], Vec3::Z, Vec3::Z), AMBIENT_AND_EMISSIVE);
}

#[test]
fn the_eye_on_the_surface_has_no_view_direction() {
    // v = 0 (eye exactly at the fragment): r·v = 0, specular pow(0, sh)
    let l = light(Vec3::Z);
    let lit = AMBIENT_AND_EMISSIVE + Vec3::splat(0.5); // n·l = 1: s_d ⊗ m_d
    close(shade(&material(32.0), &[l], Vec3::Z, Vec3::ZERO), lit);
    close(shade(&material(0.0), &[l], Vec3::Z, Vec3::ZERO), lit);
}

#[test]
fn shininess_0_and_huge_are_pow_s_limits() {
    let l = light(Vec3::Z);
    let v = Vec3::new(0.6, 0.0, 0.8); // r = l = z, r·v = 0.8
    let base = shade(&Material { specular: Vec3::ZERO, ..material(1.0) }, &[l], Vec3::Z, v);
    // sh = 0: 0.8⁰ = 1; where r·v ≤ 0, max(r·v, 0)⁰ = 0⁰ = 0 (GL's pow on
    // llvmpipe, the limit as sh → 0⁺): the specular is a step
    close(shade(&material(0.0), &[l], Vec3::Z, v), base + Vec3::splat(0.5));
    close(shade(&material(0.0), &[l], Vec3::Z, Vec3::new(1e-6, 0.0, 1.0).normalize()), base + Vec3::splat(0.5));
    let behind = Vec3::new(-0.6, 0.0, -0.8); // r·v = −0.8
    let unlit = shade(&Material { specular: Vec3::ZERO, ..material(1.0) }, &[l], Vec3::Z, behind);
    assert_eq!(shade(&material(0.0), &[l], Vec3::Z, behind), unlit);
    let grazing = Vec3::new(1.0, 0.0, 0.0); // r·v = 0
    let unlit = shade(&Material { specular: Vec3::ZERO, ..material(1.0) }, &[l], Vec3::Z, grazing);
    assert_eq!(shade(&material(0.0), &[l], Vec3::Z, grazing), unlit);
    // sh = 10⁶: 0.8^10⁶ = 0
    assert_eq!(shade(&material(1e6), &[l], Vec3::Z, v), base);
    // and finite however near r·v comes to 1 (the fast normalise can put
    // it a little above 1, where x^10⁶ grows, but stays below 2)
    let c = shade(&material(1e6), &[l], Vec3::Z, Vec3::Z);
    assert!(c.is_finite() && c.max_element() < 2.0, "{c}");
}

#[test]
fn the_8_bit_conversion_sends_nan_to_0_and_infinities_to_the_ends() {
    use phong::pipeline::output::to_unorm8;
    assert_eq!(to_unorm8(f32::NAN), 0);
    assert_eq!(to_unorm8(f32::INFINITY), 255);
    assert_eq!(to_unorm8(f32::NEG_INFINITY), 0);
    assert_eq!(to_unorm8(f32::MAX), 255);
    assert_eq!(to_unorm8(-0.0), 0);
}

fn extreme() -> impl Strategy<Value = f32> + Clone {
    prop_oneof![
        6 => -2.0f32..2.0,
        1 => prop::sample::select(vec![
            0.0, -0.0, f32::NAN, f32::INFINITY, f32::NEG_INFINITY, f32::MAX, f32::MIN, 1e-38, 1e-45, -1e-45, 1e30, -1e30
        ]),
        1 => -1e20f32..1e20,
    ]
}

fn vec3(s: impl Strategy<Value = f32> + Clone) -> impl Strategy<Value = Vec3> {
    (s.clone(), s.clone(), s).prop_map(|(x, y, z)| Vec3::new(x, y, z))
}

/// A colour component the scene format accepts: within ±10⁶, often at the ends.
fn component() -> impl Strategy<Value = f32> + Clone {
    prop_oneof![4 => 0.0f32..2.0, 1 => -1e6f32..1e6, 1 => prop::sample::select(vec![1e6f32, -1e6, 0.0])]
}

fn material_strategy() -> impl Strategy<Value = Material> {
    let shininess = prop_oneof![3 => 0.0f32..200.0, 1 => prop::sample::select(vec![0.0f32, 1e6, 1e-30, 0.5])];
    let model = prop::sample::select(vec![SpecularModel::Phong, SpecularModel::BlinnPhong]);
    (vec3(component()), vec3(component()), vec3(component()), vec3(component()), shininess, model, any::<bool>())
        .prop_map(|(diffuse, specular, ambient, emissive, shininess, specular_model, gate_specular)| Material {
            diffuse,
            specular,
            ambient,
            emissive,
            shininess,
            specular_model,
            gate_specular,
        })
}

/// Lights as the scene format makes them: directional with any non-zero
/// direction, point and spot anywhere within ±10³⁰ with attenuation terms
/// 0 ..= 10⁶ (not all 0) and cones 0 < outer ≤ 90°, 0 ≤ inner ≤ outer.
fn light_strategy() -> impl Strategy<Value = Light> {
    let position = vec3(prop_oneof![4 => -10.0f32..10.0, 1 => prop::sample::select(vec![0.0f32, 1e30, -1e30, 1e-30])]);
    let attenuation = (0.0f32..1e6, 0.0f32..10.0, 0.0f32..1e6, any::<u8>()).prop_map(|(c, l, q, zeros)| {
        let a = Vec3::new(if zeros & 1 == 0 { c } else { 0.0 }, if zeros & 2 == 0 { l } else { 0.0 }, q);
        if a == Vec3::ZERO {
            Vec3::X
        } else {
            a
        }
    });
    (
        0u8..3,
        vec3(-1e6f32..1e6),
        position,
        attenuation,
        (0.0f32..=90.0, 0.0f32..=1.0),
        (vec3(component()), vec3(component()), vec3(component())),
    )
        .prop_map(|(kind, d, position, attenuation, (outer, inner_frac), (diffuse, specular, ambient))| {
            let fallback = Light::directional(Vec3::Z, diffuse, specular, ambient).unwrap();
            let outer = outer.max(1e-3);
            match kind {
                0 => Light::directional(d, diffuse, specular, ambient).unwrap_or(fallback),
                1 => Light::point(position, attenuation, diffuse, specular, ambient),
                _ => Light::spot(position, d, outer * inner_frac, outer, attenuation, diffuse, specular, ambient)
                    .unwrap_or(fallback),
            }
        })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 2000, ..ProptestConfig::default() })]

    #[test]
    fn every_colour_computed_is_finite(
        material in material_strategy(),
        lights in prop::collection::vec(light_strategy(), 1..5),
        normal in vec3(extreme()),
        view in vec3(extreme()),
        uv in (extreme(), extreme()).prop_map(|(u, v)| Vec2::new(u, v)),
        textured in any::<bool>(),
        p in vec3(extreme()),
        back in any::<bool>(),
        two_sided in any::<bool>(),
        gouraud in any::<bool>(),
    ) {
        let texture = phong::demo::checker(8, 2, [255, 255, 255], [0, 0, 0]);
        for filter in [Filter::Nearest, Filter::Bilinear] {
            let u = FragmentUniforms {
                two_sided,
                shading: if gouraud { Shading::Gouraud } else { Shading::Phong },
                ..FragmentUniforms::new(&material, textured.then_some(&texture), filter, &lights)
            };
            // with Gouraud shading, the varyings are the vertex's D and S
            let (normal, view) = if gouraud {
                let model = phong::lighting::Model::new(&material, &lights, Terms::ALL);
                let at = phong::lighting::Surface {
                    n: phong::math::normalize_vec3(normal).into(),
                    v: phong::math::normalize_vec3(view).into(),
                    p: Some(p.into()),
                    m_d: Vec3::ONE.into(),
                    maps: None,
                    lit: None,
                };
                let (d, s) = phong::lighting::phong_split(phong::simd::Scalar, &model, &at);
                (d.into(), s.into())
            } else {
                (normal, view)
            };
            let c = shade_fragment(&u, &Varyings { normal, view, uv, colour: glam::Vec3::ZERO }, &At { position: p, back_facing: back, ..At::default() });
            prop_assert!(c.is_finite(), "{c} from n = {normal}, v = {view}, uv = {uv}, {material:?}, {lights:?}");
        }
    }
}

#[test]
fn a_vertex_normal_without_direction_leaves_its_triangles_unlit_as_gl_does() {
    // GL's normalize(0) in the vertex shader is NaN, which interpolation
    // spreads over the triangle: every fragment of it gets ambient and
    // emissive only (llvmpipe, measured). Its neighbour is lit as usual.
    use glam::DVec3;
    use phong::{Mesh, RenderOptions};
    let quad = |normal_0: Vec3| Mesh {
        positions: vec![
            Vec3::new(-1.0, -1.0, 0.0),
            Vec3::new(1.0, -1.0, 0.0),
            Vec3::new(1.0, 1.0, 0.0),
            Vec3::new(-1.0, 1.0, 0.0),
        ],
        normals: vec![normal_0, Vec3::Z, Vec3::Z, Vec3::Z],
        texcoords: Vec::new(),
        triangles: vec![[0, 1, 2], [0, 2, 3]],
        colours: Vec::new(),
    };
    let l = Light::directional(Vec3::new(0.3, 0.4, 1.0), Vec3::ONE, Vec3::ONE, Vec3::splat(0.5)).expect("a light");
    let image = |normal_0: Vec3, shading: Shading| {
        let cam = common::camera(DVec3::new(0.0, 0.0, 3.0), DVec3::ZERO, 60.0, 0.5, 10.0);
        let s = common::scene(64, 48, cam, vec![common::object(quad(normal_0), material(8.0))], vec![l]);
        phong::render(&s, &RenderOptions { shading: Some(shading), ..Default::default() })
    };
    let lit = image(Vec3::Z, Shading::Phong);
    // s_a ⊗ m_a + m_e = 0.25 + (0, 0, 0.125), as 8-bit
    let unlit = [64u8, 64, 96];
    for no_direction in [Vec3::ZERO, Vec3::NAN, Vec3::new(f32::INFINITY, 0.0, 0.0)] {
        let poisoned = image(no_direction, Shading::Phong);
        let (mut same, mut dark) = (0, 0);
        for (p, q) in poisoned.rgb.chunks(3).zip(lit.rgb.chunks(3)) {
            if p == q {
                same += 1;
            } else {
                assert_eq!(p, unlit, "n = {no_direction}: a pixel neither as lit nor unlit");
                dark += 1;
            }
        }
        assert!(dark > 300 && same > dark, "n = {no_direction}: {dark} unlit pixels, {same} as lit");
    }
    // Gouraud (not GL's: lit at the vertices) stays finite: the one vertex
    // unlit, the others lit
    let g = image(Vec3::ZERO, Shading::Gouraud);
    assert!(g.rgb != image(Vec3::Z, Shading::Gouraud).rgb);
}
