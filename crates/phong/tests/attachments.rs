//! The attachments beside the colour (depth, position, normal, ids) held
//! to the sphere they show, to `explain`, and to the colour image's
//! coverage.

mod common;

use std::sync::Arc;

use glam::{DMat4, DVec3, Vec3};
use phong::options::Shading;
use phong::scene::{Intrinsics, Object};
use phong::{Material, RenderOptions, Renderer, Wanted};

use common::*;

const ALL: Wanted = Wanted { position: true, normal: true, ids: true };

/// A unit sphere at `centre`, finely tessellated, seen from the side.
fn sphere_scene(centre: DVec3, shading: Shading) -> phong::Scene {
    let mut sphere = Object::new(
        Arc::new(phong::demo::uv_sphere(256, 512)),
        DMat4::from_translation(centre),
        Material::default(),
        None,
    );
    sphere.options.shading = shading;
    let c = camera(DVec3::new(1.0, 0.8, 3.2), centre, 50.0, 0.5, 20.0);
    scene(320, 240, c, vec![sphere], vec![white_light(Vec3::new(1.0, 1.0, 1.0))])
}

#[test]
fn a_spheres_depth_position_and_normal_are_the_spheres() {
    let centre = DVec3::new(0.2, -0.1, 0.3);
    for shading in [Shading::Phong, Shading::Gouraud] {
        let s = sphere_scene(centre, shading);
        let a = Renderer::default().attachments(&s, &RenderOptions::default(), ALL);
        let forward = (s.camera.target - s.camera.eye).normalize();
        let mut covered = 0;
        for i in 0..a.depth.len() {
            if !a.covered(i) {
                assert_eq!((a.object[i], a.triangle[i], a.normal[i]), (-1, -1, [0.0; 3]));
                continue;
            }
            covered += 1;
            let p = Vec3::from(a.position[i]).as_dvec3();
            // on the sphere, to its tessellation
            let r = (p - centre).length();
            assert!((r - 1.0).abs() < 2e-3, "pixel {i}: |p − c| = {r}");
            // depth: the distance along the view axis
            let d = (p - s.camera.eye).dot(forward);
            assert!((d - a.depth[i] as f64).abs() < 1e-4 * d, "pixel {i}: depth {} vs {d}", a.depth[i]);
            // n = (p − c)/r, under Gouraud too
            let n = Vec3::from(a.normal[i]).as_dvec3();
            assert!((n - (p - centre) / r).length() < 5e-3, "pixel {i} ({shading:?}): n = {n}");
            assert_eq!(a.object[i], 0);
            assert!(a.triangle[i] >= 0 && (a.triangle[i] as usize) < 256 * 512 * 2);
        }
        assert!(covered > 20_000, "{covered}");
    }
}

#[test]
fn ids_and_depth_are_explains_and_coverage_is_the_images() {
    let s = sphere_scene(DVec3::ZERO, Shading::Phong);
    let options = RenderOptions::default();
    let mut r = Renderer::default();
    r.render(&s, &options);
    let alpha = r.coverage(&s, &options);
    let a = r.attachments(&s, &options, ALL);
    for (i, &al) in alpha.iter().enumerate() {
        assert_eq!(al == 255, a.covered(i), "pixel {i}");
    }
    let pixels: Vec<(u32, u32)> = (0..240).step_by(7).flat_map(|y| (0..320).step_by(9).map(move |x| (x, y))).collect();
    for e in phong::explain::explain(&s, &options, &pixels).expect("explain") {
        let i = (e.y * 320 + e.x) as usize;
        match &e.fragment {
            None => assert!(!a.covered(i)),
            Some(f) => {
                assert_eq!((a.object[i], a.triangle[i]), (f.object as i32, f.triangle as i32), "({}, {})", e.x, e.y);
                assert_eq!(a.position[i], f.position, "({}, {})", e.x, e.y);
                assert_eq!(a.normal[i], f.normal, "({}, {})", e.x, e.y);
            }
        }
    }
}

#[test]
fn a_calibrated_camera_puts_each_vertex_on_its_pixel() {
    // K with fx ≠ fy and the principal point off centre; R, t world → camera
    let (fx, fy, cx, cy, w, h) = (380.0, 330.0, 170.3, 101.6, 320u32, 240u32);
    let eye = DVec3::new(0.4, 0.5, 3.0);
    let forward = (DVec3::new(0.1, 0.0, 0.0) - eye).normalize();
    let down = forward.cross(DVec3::Y).cross(forward).normalize() * -1.0;
    let mut s = sphere_scene(DVec3::ZERO, Shading::Phong);
    s.camera.eye = eye;
    s.camera.target = eye + forward;
    s.camera.up = -down;
    s.camera.intrinsics = Some(Intrinsics { fx, fy, cx, cy, width: w, height: h });
    let a = Renderer::default().attachments(&s, &RenderOptions::default(), ALL);
    let right = down.cross(forward);
    let mesh = &s.objects[0].mesh;
    let mut checked = 0;
    for (k, p) in mesh.positions.iter().enumerate().step_by(97) {
        let p = p.as_dvec3();
        let q = p - eye;
        let (x, y, z) = (q.dot(right), q.dot(down), q.dot(forward));
        let (u, v) = (fx * x / z + cx, fy * y / z + cy);
        let (px, py) = (u.round(), v.round());
        if px < 0.0 || py < 0.0 || px >= w as f64 || py >= h as f64 {
            continue;
        }
        let i = py as usize * w as usize + px as usize;
        // a vertex on the far side is hidden; one facing the camera is
        // drawn there (at a grazing angle a pixel spans much of the surface)
        let facing = p.normalize().dot(-q.normalize());
        if !a.covered(i) || facing < 0.5 {
            continue;
        }
        let seen = Vec3::from(a.position[i]).as_dvec3();
        // within a pixel's footprint on the surface at that depth
        let footprint = z / fx.min(fy) / facing;
        assert!((seen - p).length() < footprint, "vertex {k} at ({u:.2}, {v:.2}): p = {seen}, expected {p}");
        checked += 1;
    }
    assert!(checked > 100, "{checked}");
}

/// One geometry pass for colour and attachments gives what two give: the
/// colour's bytes and the same attachments, for each shading (Gouraud runs
/// the geometry again), with multisampling and a transparent background.
#[test]
fn colour_with_attachments_is_colour_then_attachments() {
    for shading in [Shading::Phong, Shading::Flat, Shading::Gouraud] {
        for (samples, rgba) in [(1, false), (4, false), (1, true)] {
            let mut s = sphere_scene(DVec3::new(0.1, -0.2, 0.0), shading);
            s.output.samples = samples;
            let options = RenderOptions::default();
            let mut r = Renderer::default();
            let colour = if rgba { r.render_rgba(&s, &options) } else { r.render(&s, &options).rgb };
            let apart = r.attachments(&s, &options, ALL);
            let (together_colour, together) = Renderer::default().render_with_attachments(&s, &options, ALL, rgba);
            assert!(colour == together_colour, "{shading:?}, {samples} samples, rgba {rgba}: colour differs");
            assert!(apart == together, "{shading:?}, {samples} samples, rgba {rgba}: attachments differ");
        }
    }
}
