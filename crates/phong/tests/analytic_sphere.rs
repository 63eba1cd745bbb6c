//! A finely tessellated unit sphere under a directional light, each covered
//! pixel against the Phong formula evaluated in f64 at the exact sphere
//! point seen through that pixel.

mod common;

use common::*;
use glam::{DVec3, Vec3};
use phong::{demo, render, Material, RenderOptions};

#[test]
fn every_pixel_matches_the_formula_in_f64() {
    let (w, h) = (240u32, 200u32);
    let cam = camera(DVec3::new(0.4, 0.7, 3.5), DVec3::ZERO, 40.0, 1.0, 10.0);
    let material = Material {
        diffuse: Vec3::new(0.7, 0.5, 0.3),
        specular: Vec3::splat(0.6),
        ambient: Vec3::splat(0.25),
        emissive: Vec3::new(0.02, 0.03, 0.04),
        shininess: 24.0,
        ..Material::default()
    };
    let l = DVec3::new(0.5, 0.8, 0.6).normalize();
    let light = phong::Light::directional(l.as_vec3(), Vec3::new(1.0, 0.95, 0.9), Vec3::ONE, Vec3::splat(0.3)).unwrap();
    let sphere = object(demo::uv_sphere(200, 400), material);
    let fb = render(&scene(w, h, cam, vec![sphere], vec![light]), &RenderOptions::default());

    let (mut compared, mut worst, mut sum_sq) = (0, 0.0f64, 0.0f64);
    let hit = |x: u32, y: u32| {
        let (o, d) = pixel_ray(&cam, w, h, x, y);
        // |o + t d| = 1, nearest root
        let b = o.dot(d);
        let disc = b * b - (o.length_squared() - 1.0);
        (disc > 0.0).then(|| o + d * (-b - disc.sqrt()))
    };
    for y in 1..h - 1 {
        for x in 1..w - 1 {
            let Some(p) = hit(x, y) else {
                assert_eq!(fb.pixel(x, y), [0, 0, 0], "({x}, {y}) is off the sphere");
                continue;
            };
            // silhouette pixels: the polygon and the sphere differ there
            if [(x - 1, y), (x + 1, y), (x, y - 1), (x, y + 1)].iter().any(|&(a, b)| hit(a, b).is_none()) {
                continue;
            }
            let n = p.normalize();
            let v = (cam.eye - p).normalize();
            let r = 2.0 * n * n.dot(l) - l;
            let md = material.diffuse.as_dvec3();
            let want = n.dot(l).max(0.0) * light.diffuse.as_dvec3() * md
                + r.dot(v).max(0.0).powf(material.shininess as f64)
                    * light.specular.as_dvec3()
                    * material.specular.as_dvec3()
                + light.ambient.as_dvec3() * material.ambient.as_dvec3()
                + material.emissive.as_dvec3();
            let got = fb.pixel(x, y);
            for k in 0..3 {
                let e = (got[k] as f64 - want[k].clamp(0.0, 1.0) * 255.0).abs();
                worst = worst.max(e);
                sum_sq += e * e;
            }
            compared += 1;
        }
    }
    let rms = (sum_sq / (3 * compared) as f64).sqrt();
    eprintln!("analytic sphere: {compared} pixels, worst {worst:.3}/255, rms {rms:.3}/255");
    assert!(compared > 15000, "{compared} pixels compared");
    // 0.5 of the error is the 8-bit rounding; the rest, the tessellation
    // (interpolated normals of a 200×400 sphere) and f32 arithmetic.
    assert!(worst <= 1.0, "worst error {worst:.2}/255");
    assert!(rms <= 0.4, "rms error {rms:.3}/255");
}
