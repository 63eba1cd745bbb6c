//! The Phong model's functions against values worked out by hand.

use glam::Vec3;
use phong::lighting::{self, ambient, emissive, phong_one as phong, Light, Material, Scale, Terms};
use phong::math::Exponent;
use phong::simd::Scalar;

// the model's generic functions, for one vector (`Scalar`)
fn reflect(n: Vec3, l: Vec3) -> Vec3 {
    lighting::reflect(Scalar, n.into(), l.into(), n.dot(l)).into()
}

fn diffuse(n: Vec3, l: Vec3, s_d: Vec3, m_d: Vec3) -> Vec3 {
    let f = lighting::facing(Scalar, &light_terms(s_d, Vec3::ONE), n.into(), l.into());
    lighting::diffuse(f.diffuse_light, m_d.into()).into()
}

fn specular(r: Vec3, v: Vec3, sh: f32, s_s: Vec3, m_s: Vec3) -> Vec3 {
    lighting::specular(Scalar, r.dot(v), Exponent::new(sh), &Scale::new(&[s_s, m_s])).into()
}

fn light_terms(s_d: Vec3, s_s: Vec3) -> lighting::LightTerms {
    let light = Light { diffuse: s_d, specular: s_s, ..Light::default() };
    lighting::Model::new(&Material::default(), &[light], Terms::ALL).lights[0]
}

fn close(a: Vec3, b: Vec3) -> bool {
    (a - b).abs().max_element() < 1e-6
}

#[test]
fn reflection_vector_mirrors_l_about_n() {
    // l at 45° in the x-y plane: r = 2n(n·l) − l = 2(0,1,0)(√½) − (√½,√½,0) = (−√½, √½, 0)
    let h = 0.5f32.sqrt();
    assert!(close(reflect(Vec3::Y, Vec3::new(h, h, 0.0)), Vec3::new(-h, h, 0.0)));
    // head-on light reflects onto itself; grazing light stays put
    assert!(close(reflect(Vec3::Y, Vec3::Y), Vec3::Y));
    assert!(close(reflect(Vec3::Y, Vec3::X), -Vec3::X));
}

#[test]
fn diffuse_is_lambert_times_the_component_wise_product() {
    // the chapter's example: a white light on a (1, 1, 0) material looks yellow
    assert!(close(diffuse(Vec3::Z, Vec3::Z, Vec3::ONE, Vec3::new(1.0, 1.0, 0.0)), Vec3::new(1.0, 1.0, 0.0)));
    // n·l = cos 60° = 0.5
    let l = Vec3::new(0.0, 3f32.sqrt() / 2.0, 0.5);
    let d = diffuse(Vec3::Z, l, Vec3::new(1.0, 0.5, 0.25), Vec3::new(0.8, 0.8, 0.4));
    assert!(close(d, Vec3::new(0.4, 0.2, 0.05)), "{d}");
    // light from behind: max(n·l, 0) = 0
    assert_eq!(diffuse(Vec3::Z, -Vec3::Z, Vec3::ONE, Vec3::ONE), Vec3::ZERO);
}

#[test]
fn specular_falls_off_as_the_power_of_r_dot_v() {
    let ms = Vec3::splat(0.5); // m_s grey: the highlight takes the light's colour
    let ss = Vec3::new(1.0, 0.8, 0.6);
    // r = v: the full highlight, s_s ⊗ m_s
    assert!(close(specular(Vec3::Z, Vec3::Z, 32.0, ss, ms), Vec3::new(0.5, 0.4, 0.3)));
    // r·v = 0.5, sh = 3: 0.125
    let v = Vec3::new(0.0, 3f32.sqrt() / 2.0, 0.5);
    assert!(close(specular(Vec3::Z, v, 3.0, Vec3::ONE, Vec3::ONE), Vec3::splat(0.125)));
    // r·v < 0 is clamped to 0
    assert_eq!(specular(Vec3::Z, -Vec3::Z, 8.0, Vec3::ONE, Vec3::ONE), Vec3::ZERO);
}

#[test]
fn ambient_and_emissive() {
    assert!(close(ambient(Vec3::new(0.2, 0.4, 1.0), Vec3::new(0.5, 0.5, 0.1)), Vec3::new(0.1, 0.2, 0.1)));
    assert_eq!(emissive(Vec3::new(0.1, 0.2, 0.3)), Vec3::new(0.1, 0.2, 0.3));
}

fn material() -> Material {
    Material {
        diffuse: Vec3::new(0.6, 0.4, 0.2),
        specular: Vec3::splat(0.5),
        ambient: Vec3::splat(0.2),
        emissive: Vec3::new(0.05, 0.0, 0.0),
        shininess: 2.0,
        ..Material::default()
    }
}

#[test]
fn the_sum_of_the_four_terms() {
    let m = material();
    let light = Light::directional(Vec3::new(0.0, 1.0, 1.0), Vec3::ONE, Vec3::ONE, Vec3::splat(0.5)).unwrap();
    // n = z, l = (0, √½, √½): n·l = √½; r = (0, −√½, √½); v = z: r·v = √½, squared ½
    let h = 0.5f32.sqrt();
    let want = h * m.diffuse + 0.5 * Vec3::splat(0.5) + Vec3::splat(0.1) + m.emissive;
    let got = phong(Vec3::Z, Vec3::Z, Vec3::ZERO, m.diffuse, &m, &[light], Terms::ALL);
    assert!(close(got, want), "{got} vs {want}");
    // each term alone, as the chapter's figures (a)-(d)
    let only = |name| phong(Vec3::Z, Vec3::Z, Vec3::ZERO, m.diffuse, &m, &[light], Terms::only(name).unwrap());
    assert!(close(only("diffuse"), h * m.diffuse));
    assert!(close(only("specular"), Vec3::splat(0.25)));
    assert!(close(only("ambient"), Vec3::splat(0.1)));
    assert!(close(only("emissive"), m.emissive));
    // two lights: diffuse, specular and ambient add up, m_e counts once
    let two = phong(Vec3::Z, Vec3::Z, Vec3::ZERO, m.diffuse, &m, &[light, light], Terms::ALL);
    assert!(close(two, 2.0 * (want - m.emissive) + m.emissive));
}

#[test]
fn a_light_from_behind_still_gives_the_chapters_specular() {
    // l below the surface: n·l < 0, so no diffuse. r = 2n(n·l) − l still
    // exists, and the chapter's specular term is not gated by n·l.
    let m = material();
    let l = Vec3::new(0.0, 0.6, -0.8);
    let light = Light::directional(l, Vec3::ONE, Vec3::ONE, Vec3::ZERO).unwrap();
    let r = reflect(Vec3::Z, l); // (0, −0.6, −0.8)
    assert!(close(r, Vec3::new(0.0, -0.6, -0.8)));
    let v = Vec3::new(0.0, -0.6, -0.8); // looking along r: a viewer below the surface
    let got = phong(Vec3::Z, v, Vec3::ZERO, m.diffuse, &m, &[light], Terms::ALL);
    assert!(close(got, Vec3::splat(0.5) + m.emissive), "{got}");
}

#[test]
fn term_lists_parse() {
    assert_eq!(Terms::parse_list("diffuse,specular,ambient,emissive").unwrap(), Terms::ALL);
    let t = Terms::parse_list("specular, emissive").unwrap();
    assert!(!t.diffuse && t.specular && !t.ambient && t.emissive);
    assert!(Terms::parse_list("diffuse,glow").unwrap_err().contains("glow"));
}

#[test]
fn eight_lanes_give_the_scalar_bits() {
    use phong::simd::portable::{Portable, V8};
    let model = lighting::Model::new(&material(), &lights_of_the_test(), Terms::ALL);
    let m = material();
    let lights = lights_of_the_test();
    let mut seed = 12345u32;
    let mut rnd = || {
        seed = seed.wrapping_mul(1664525).wrapping_add(1013904223);
        (seed >> 8) as f32 / (1 << 24) as f32 * 2.0 - 1.0
    };
    for _ in 0..2000 {
        let mut n8 = V8::default();
        let mut v8 = V8::default();
        let mut ns = [Vec3::ZERO; 8];
        let mut vs = [Vec3::ZERO; 8];
        for i in 0..8 {
            // raw (unnormalised) interpolated vectors, one of them zero
            ns[i] = if i == 3 { Vec3::ZERO } else { Vec3::new(rnd(), rnd(), rnd()) };
            vs[i] = Vec3::new(rnd(), rnd(), rnd() + 1.5);
            (n8.x.0[i], n8.y.0[i], n8.z.0[i]) = (ns[i].x, ns[i].y, ns[i].z);
            (v8.x.0[i], v8.y.0[i], v8.z.0[i]) = (vs[i].x, vs[i].y, vs[i].z);
        }
        let s = Portable::<8>;
        let at = lighting::Surface {
            n: phong::math::normalize(s, n8),
            v: phong::math::normalize(s, v8),
            p: None,
            m_d: phong::simd::V3::splat(s, m.diffuse),
            maps: None,
            lit: None,
        };
        let got = lighting::phong::<_, true>(s, &model, &at, None);
        for i in 0..8 {
            let want = phong(
                phong::math::normalize_vec3(ns[i]),
                phong::math::normalize_vec3(vs[i]),
                Vec3::ZERO,
                m.diffuse,
                &m,
                &lights,
                Terms::ALL,
            );
            let lane = Vec3::new(got.x.0[i], got.y.0[i], got.z.0[i]);
            assert_eq!(
                lane.to_array().map(f32::to_bits),
                want.to_array().map(f32::to_bits),
                "lane {i}: {lane} vs {want}"
            );
        }
    }
}

fn lights_of_the_test() -> [Light; 2] {
    [
        Light::directional(Vec3::new(0.3, 1.0, 0.8), Vec3::new(1.0, 0.9, 0.8), Vec3::ONE, Vec3::splat(0.2)).unwrap(),
        Light::directional(Vec3::new(-1.0, 0.2, 0.1), Vec3::splat(0.5), Vec3::splat(0.7), Vec3::ZERO).unwrap(),
    ]
}

/// The fast paths leave a shadowing light's shares out where all are 1
/// (`simd::x86_64::fused`'s `lit`, `pipeline::fragment`'s `lit_lanes`):
/// that holds only if a share of exactly 1 gives the bits of no shares,
/// under the chapter's sum and the general model (a point light's
/// attenuation among its factors).
#[test]
fn a_share_of_one_gives_the_bits_of_no_shadow() {
    use phong::lighting::{Shadow, ShadowMode};
    use phong::simd::portable::{Portable, V8};
    let shadowed = |mut l: Light| {
        l.shadow = Shadow::new(ShadowMode::Pcf);
        l
    };
    let [a, b] = lights_of_the_test();
    let point =
        Light::point(Vec3::new(1.0, 2.0, 3.0), Vec3::new(1.0, 0.1, 0.02), Vec3::ONE, Vec3::splat(0.6), Vec3::ZERO);
    let chapter = [shadowed(a), b];
    let general = [shadowed(a), shadowed(point)];
    let mut seed = 777u32;
    let mut rnd = || {
        seed = seed.wrapping_mul(1664525).wrapping_add(1013904223);
        (seed >> 8) as f32 / (1 << 24) as f32 * 2.0 - 1.0
    };
    let s = Portable::<8>;
    for _ in 0..500 {
        let mut lanes = || {
            let mut v = V8::default();
            for i in 0..8 {
                (v.x.0[i], v.y.0[i], v.z.0[i]) = (rnd(), rnd(), rnd() + 0.5);
            }
            v
        };
        let (n, v, p, mut m_d) = (lanes(), lanes(), lanes(), lanes());
        // (m_d a colour: in 0..=1)
        for c in [&mut m_d.x, &mut m_d.y, &mut m_d.z] {
            c.0 = c.0.map(f32::abs);
        }
        let at = |lit| lighting::Surface {
            n: phong::math::normalize(s, n),
            v: phong::math::normalize(s, v),
            p: Some(p),
            m_d,
            maps: None,
            lit,
        };
        let ones = Some([phong::simd::portable::F([1.0; 8]); lighting::MAX_SHADOWED_LIGHTS]);
        let bits = |c: V8| [c.x.0, c.y.0, c.z.0].map(|l| l.map(f32::to_bits));
        let model = lighting::Model::new(&material(), &chapter, Terms::ALL);
        assert!(model.shadowed());
        let (lit, none) = (
            lighting::phong::<_, true>(s, &model, &at(ones), None),
            lighting::phong::<_, true>(s, &model, &at(None), None),
        );
        assert_eq!(bits(lit), bits(none), "the chapter's sum");
        let model = lighting::Model::new(&material(), &general, Terms::ALL);
        let (lit, none) = (
            lighting::phong::<_, false>(s, &model, &at(ones), None),
            lighting::phong::<_, false>(s, &model, &at(None), None),
        );
        assert_eq!(bits(lit), bits(none), "the general model");
    }
}
