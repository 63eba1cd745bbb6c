//! `explain` against the render and against the chapter's formulas: on a
//! dense grid of pixels of the demo and of scenes with every extension, the
//! 8-bit value the explanation computes is the rendered pixel, and its
//! vectors and terms satisfy n·l, r = 2n(n·l) − l, r·v,
//! max(n·l, 0) s_d ⊗ m_d, max(r·v, 0)^sh s_s ⊗ m_s, s_a ⊗ m_a and the sum.

mod common;

use std::sync::Arc;

use common::*;
use glam::{DMat4, DVec3, Vec3};
use phong::explain::{explain, Explanation};
use phong::lighting::{Light, SpecularModel};
use phong::options::{ColourSpace, Cull, Shading, ToneMap};
use phong::{demo, Filter, Material, RenderOptions, Scene, Terms};

fn grid(scene: &Scene, step: u32) -> Vec<(u32, u32)> {
    let (w, h) = (scene.output.width, scene.output.height);
    (0..h).step_by(step as usize).flat_map(|y| (0..w).step_by(step as usize).map(move |x| (x, y))).collect()
}

fn v(a: [f32; 3]) -> Vec3 {
    Vec3::from_array(a)
}

fn close(a: Vec3, b: Vec3, tol: f32, what: &str, e: &Explanation) {
    let d = (a - b).abs().max_element();
    let scale = 1.0f32.max(b.abs().max_element());
    assert!(d <= tol * scale, "pixel ({}, {}): {what}: {a} vs {b}", e.x, e.y);
}

/// Checks every explained pixel of `scene`; returns how many were covered.
fn check(scene: &Scene, options: &RenderOptions, step: u32, what: &str) -> usize {
    let pixels = grid(scene, step);
    let explained = explain(scene, options, &pixels).expect("pixels inside the image");
    let mut covered = 0;
    for e in &explained {
        let Some(f) = &e.fragment else {
            assert!(e.background);
            continue;
        };
        covered += 1;
        if scene.output.samples == 1 {
            assert_eq!(
                f.computed_rgb8, e.rgb8,
                "{what}: pixel ({}, {}): explained {:?}, rendered {:?}",
                e.x, e.y, f.computed_rgb8, e.rgb8
            );
        }
        let material = &scene.objects[f.object].material;
        let b = f.barycentric;
        assert!((b[0] + b[1] + b[2] - 1.0).abs() < 1e-9 && b.iter().all(|&w| w > -1e-3), "{what}: {b:?}");
        if f.gouraud_vertices.is_some() {
            close(v(f.sum), v(f.normal_interpolated) * v(f.m_d) + v(f.view_interpolated), 1e-6, "D ⊗ m_d + S", e);
            continue;
        }
        let (n, view) = (v(f.normal), v(f.view));
        let mut sum = v(f.emissive);
        for (light, l) in scene.lights.iter().zip(&f.lights) {
            let lv = v(l.l);
            assert!((n.dot(lv) - l.n_dot_l).abs() < 1e-5, "{what}: n·l");
            let factor = l.factor;
            if options.terms.diffuse {
                let want = n.dot(lv).max(0.0) * light.diffuse * v(f.m_d) * factor;
                close(v(l.diffuse), want, 1e-5, "diffuse", e);
            }
            if options.terms.specular {
                let base = if material.specular_model == SpecularModel::Phong {
                    let r = 2.0 * n * n.dot(lv) - lv;
                    close(v(l.r), r, 1e-5, "r = 2n(n·l) − l", e);
                    r.dot(view)
                } else {
                    let h = (lv + view).normalize_or_zero();
                    close(v(l.r), h, 1e-4, "h", e);
                    n.dot(h)
                };
                assert!((base - l.r_dot_v).abs() < 1e-5, "{what}: r·v");
                let gate = if material.gate_specular && n.dot(lv) <= 0.0 { 0.0 } else { 1.0 };
                // pow(0, 0) = 0, as GL's pow on llvmpipe (Rust's powf gives 1)
                let power = if base <= 0.0 { 0.0 } else { base.min(1.0).powf(material.shininess) };
                let want = power * light.specular * v(f.m_s) * factor * gate;
                close(v(l.specular), want, 2e-4, "specular", e);
            }
            if options.terms.ambient {
                close(v(l.ambient), light.ambient * material.ambient * factor, 1e-6, "ambient", e);
            }
            sum += v(l.diffuse) + v(l.specular) + v(l.ambient);
        }
        close(v(f.sum), sum, 1e-5, "the sum", e);
    }
    covered
}

#[test]
fn the_demo_explained_is_the_demo_rendered() {
    let scene = demo::scene(320, 180);
    let covered = check(&scene, &RenderOptions::default(), 3, "demo");
    assert!(covered > 1000, "{covered}");
    for terms in ["diffuse", "specular", "ambient,emissive"] {
        let options = RenderOptions { terms: Terms::parse_list(terms).unwrap(), ..RenderOptions::default() };
        check(&scene, &options, 5, terms);
    }
    for filter in [Filter::Nearest, Filter::Trilinear] {
        check(&scene, &RenderOptions { filter, ..RenderOptions::default() }, 5, "filter");
    }
    for shading in [Shading::Flat, Shading::Gouraud] {
        check(&scene, &RenderOptions { shading: Some(shading), ..RenderOptions::default() }, 5, "shading");
    }
}

/// The demo with everything beyond the chapter: point and spot lights,
/// Blinn-Phong and the gate, two-sided lighting and culling, sRGB output
/// with a tone map.
#[test]
fn every_extension_explained_is_what_renders() {
    let mut scene = demo::scene(256, 160);
    scene.lights.push(Light::point(
        Vec3::new(1.5, 1.0, 2.0),
        Vec3::new(1.0, 0.2, 0.1),
        Vec3::new(0.9, 0.5, 0.2),
        Vec3::ONE,
        Vec3::splat(0.05),
    ));
    scene.lights.push(
        Light::spot(
            Vec3::new(-1.0, 2.0, 2.5),
            Vec3::new(0.3, -0.6, -0.7),
            10.0,
            35.0,
            Vec3::X,
            Vec3::new(0.3, 0.6, 1.0),
            Vec3::ONE,
            Vec3::ZERO,
        )
        .unwrap(),
    );
    check(&scene, &RenderOptions::default(), 4, "point and spot");
    scene.objects[0].material.specular_model = SpecularModel::BlinnPhong;
    scene.objects[1].material.gate_specular = true;
    scene.objects[1].options.two_sided = true;
    scene.objects[0].options.cull = Cull::Back;
    check(&scene, &RenderOptions::default(), 4, "blinn, gate, two-sided, cull");
    scene.output.transform.colour = ColourSpace::Srgb;
    scene.output.transform.tone_map = ToneMap::Reinhard;
    scene.output.transform.exposure = 1.5;
    check(&scene, &RenderOptions::default(), 4, "sRGB, Reinhard");
}

/// Two overlapping quads: the far one's fragments lose the depth test and
/// are listed; a culled back face is listed as culled.
#[test]
fn the_losers_are_listed_with_why() {
    let quad = |z: f32| {
        let mut m = phong::Mesh {
            positions: vec![
                Vec3::new(-1.0, -1.0, z),
                Vec3::new(1.0, -1.0, z),
                Vec3::new(1.0, 1.0, z),
                Vec3::new(-1.0, 1.0, z),
            ],
            normals: vec![Vec3::Z; 4],
            texcoords: vec![],
            triangles: vec![[0, 1, 2], [0, 2, 3]],
            colours: Vec::new(),
        };
        m.normals = vec![Vec3::Z; 4];
        m
    };
    let cam = camera(DVec3::new(0.0, 0.0, 4.0), DVec3::ZERO, 40.0, 0.5, 10.0);
    let near = object(quad(0.5), Material::default());
    let far = object(quad(-0.5), Material::default());
    // a back face (clockwise seen from the eye) in front of both, culled
    let mut back = quad(1.0);
    back.triangles = vec![[0, 2, 1], [0, 3, 2]];
    let mut culled = phong::scene::Object::new(Arc::new(back), DMat4::IDENTITY, Material::default(), None);
    culled.options.cull = Cull::Back;
    let scene = scene(64, 64, cam, vec![far, near, culled], vec![white_light(Vec3::new(0.2, 0.3, 1.0))]);
    let e = explain(&scene, &RenderOptions::default(), &[(32, 32)]).unwrap();
    let f = e[0].fragment.as_ref().expect("covered");
    assert_eq!(f.object, 1, "the near quad wins");
    assert!(e[0].others.iter().any(|o| o.object == 0 && o.lost == "depth test"), "{:?}", e[0].others);
    assert!(e[0].others.iter().any(|o| o.object == 2 && o.lost == "culled"), "{:?}", e[0].others);
    assert_eq!(f.computed_rgb8, e[0].rgb8);
    // outside the image: an error naming the pixel and the size
    let err = explain(&scene, &RenderOptions::default(), &[(64, 3)]).unwrap_err().to_string();
    assert!(err.contains("64,3") && err.contains("64×64"), "{err}");
}
