//! Vertex colours (beyond the chapter): m_d = colour ⊗ (texture or
//! diffuse), the colour interpolated perspective-correctly; every path
//! alike; off unless asked for in a scene; read from PLY, OBJ and glTF.

mod common;

use std::sync::Arc;

use common::*;
use glam::{DVec3, Vec2, Vec3};
use phong::options::Shading;
use phong::{load, render, Light, Material, Mesh, RenderOptions, Scene};

/// One big triangle leaning far away from the camera, red, green and blue
/// at its corners, its normal +z.
fn leaning() -> Mesh {
    Mesh {
        positions: vec![Vec3::new(-1.5, -1.0, 1.0), Vec3::new(1.5, -1.0, 1.0), Vec3::new(0.0, 1.0, -12.0)],
        normals: vec![Vec3::Z; 3],
        texcoords: Vec::new(),
        triangles: vec![[0, 1, 2]],
        colours: vec![Vec3::X, Vec3::Y, Vec3::Z],
    }
}

/// Diffuse only, m_d = white: with the light along the normal, a pixel is
/// its colour times n·l.
fn matte() -> Material {
    Material { diffuse: Vec3::ONE, specular: Vec3::ZERO, ambient: Vec3::ZERO, ..Material::default() }
}

fn leaning_scene(colours: bool) -> Scene {
    let cam = camera(DVec3::new(0.0, 0.0, 3.0), DVec3::new(0.0, -0.2, 0.0), 50.0, 0.5, 30.0);
    let mut o = object(leaning(), matte());
    o.options.vertex_colours = colours;
    scene(160, 120, cam, vec![o], vec![white_light(Vec3::new(0.0, 0.3, 1.0))])
}

#[test]
fn colours_are_interpolated_perspective_correctly_and_scale_m_d() {
    let s = leaning_scene(true);
    let fb = render(&s, &RenderOptions::default());
    let m = leaning();
    let p: Vec<DVec3> = m.positions.iter().map(|p| p.as_dvec3()).collect();
    let n_dot_l = Vec3::new(0.0, 0.3, 1.0).normalize().z as f64;
    let (mut compared, mut affine_far) = (0, 0);
    for y in 0..s.output.height {
        for x in 0..s.output.width {
            let (o, d) = pixel_ray(&s.camera, s.output.width, s.output.height, x, y);
            let Some((_, u, v)) = ray_triangle(o, d, p[0], p[1], p[2]) else { continue };
            if u < 0.02 || v < 0.02 || u + v > 0.98 {
                continue; // near an edge, where coverage decides
            }
            // the colour at the world point: its barycentrics in the triangle
            let want = DVec3::new(1.0 - u - v, u, v) * n_dot_l;
            let got = fb.pixel(x, y);
            for c in 0..3 {
                let diff = (got[c] as f64 - want[c] * 255.0).abs();
                assert!(diff <= 1.5, "pixel ({x}, {y}) channel {c}: {} vs {:.2}", got[c], want[c] * 255.0);
            }
            // screen-space (affine) barycentrics would differ here by much
            let screen = |q: DVec3| {
                let r = (q - o).normalize();
                let t = (s.camera.target - s.camera.eye).normalize();
                r / r.dot(t)
            };
            let (a, b, c) = (screen(p[0]), screen(p[1]), screen(p[2]));
            let q = screen(p[0] + (p[1] - p[0]) * u + (p[2] - p[0]) * v);
            let area = (b - a).cross(c - a).length();
            let blue_affine = (b - a).cross(q - a).length() / area;
            if (blue_affine - v).abs() * 255.0 > 10.0 {
                affine_far += 1;
            }
            compared += 1;
        }
    }
    assert!(compared > 3000, "{compared} pixels compared");
    assert!(affine_far > 500, "the test must tell perspective from affine interpolation ({affine_far})");
}

#[test]
fn colours_are_off_unless_asked_for_and_then_every_path_agrees() {
    let mut plain = leaning_scene(false);
    let without = render(&plain, &RenderOptions::default());
    let mut bare = plain.clone();
    bare.objects[0].mesh = Arc::new(Mesh { colours: Vec::new(), ..leaning() });
    assert_eq!(without.rgb, render(&bare, &RenderOptions::default()).rgb, "colours drawn though not asked for");
    plain.objects[0].options.vertex_colours = true;
    let with = render(&plain, &RenderOptions::default());
    assert_ne!(without.rgb, with.rgb);
    // the fragment stage's paths: lanes (a point light) and the scalar
    // shader (a white specular map, m_s × 1): the same bytes
    let mut lanes = plain.clone();
    lanes.lights.push(Light::point(
        Vec3::new(0.0, 2.0, 2.0),
        Vec3::new(1.0, 0.0, 0.0),
        Vec3::splat(0.4),
        Vec3::ZERO,
        Vec3::ZERO,
    ));
    let mut scalar = lanes.clone();
    let white = phong::texture::Texture::from_rgba8_top_down(1, 1, &[255, 255, 255, 255]).unwrap();
    scalar.objects[0].maps.specular = Some(Arc::new(white));
    scalar.objects[0].mesh = Arc::new(Mesh { texcoords: vec![Vec2::ZERO; 3], ..leaning() });
    let (a, b) = (render(&lanes, &RenderOptions::default()), render(&scalar, &RenderOptions::default()));
    assert_eq!(a.rgb, b.rgb, "the lanes and the scalar shader differ");
    // four samples change edge pixels only: the colour reaches the
    // pixels where triangles meet too (it was once black there)
    let mut ball = phong::demo::uv_sphere(24, 48);
    ball.colours = ball.positions.iter().map(|p| (*p + Vec3::ONE) * 0.5).collect();
    let mut sphere = plain.clone();
    sphere.objects[0].mesh = Arc::new(ball);
    let mut four = sphere.clone();
    four.output.samples = 4;
    let (one, four) = (render(&sphere, &RenderOptions::default()), render(&four, &RenderOptions::default()));
    let differ = one
        .rgb
        .chunks(3)
        .zip(four.rgb.chunks(3))
        .filter(|(a, b)| a.iter().zip(*b).any(|(x, y)| x.abs_diff(*y) > 24))
        .count();
    assert!(differ < 200, "{differ} pixels differ by more than 24 levels with 4 samples");
    // explain's sum is the pixel, under Phong, Gouraud and 4 samples
    for (shading, samples) in [(Shading::Phong, 1), (Shading::Gouraud, 1), (Shading::Phong, 4)] {
        let mut s = lanes.clone();
        s.objects[0].options.shading = shading;
        s.output.samples = samples;
        let pixels: Vec<(u32, u32)> = (0..12).flat_map(|i| (0..9).map(move |j| (6 + i * 13, 4 + j * 13))).collect();
        let found = phong::explain::explain(&s, &RenderOptions::default(), &pixels).unwrap();
        let mut coloured = 0;
        for e in &found {
            if let Some(f) = &e.fragment {
                let c = f.vertex_colour.expect("the fragment's vertex colour");
                coloured += (c[0] > 0.05 && c[1] > 0.05 && c[2] > 0.05) as usize;
                if samples == 1 {
                    assert_eq!(f.computed_rgb8, e.rgb8, "{shading:?}");
                }
            }
        }
        assert!(coloured > 8, "{shading:?}: {coloured} fragments with all three colours");
    }
}

fn dir(name: &str) -> std::path::PathBuf {
    let d = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("vertex-colours").join(name);
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn ply_and_obj_colours_are_read_and_a_bare_mesh_draws_them() {
    let d = dir("files");
    let head = |ty: &str| {
        format!(
            "ply\nformat ascii 1.0\ncomment made by a test\nelement vertex 3\nproperty float x\nproperty float y\n\
             property float z\nproperty {ty} red\nproperty {ty} green\nproperty {ty} blue\nproperty {ty} alpha\n\
             element face 1\nproperty list uchar int vertex_indices\nend_header\n"
        )
    };
    let cases = [
        ("uchar", "0 0 0 255 0 51 255\n1 0 0 0 255 0 128\n0 1 0 0 0 255 0\n", [[1.0, 0.0, 0.2], [0.0, 1.0, 0.0]]),
        ("ushort", "0 0 0 65535 0 13107 1\n1 0 0 0 65535 0 1\n0 1 0 0 0 65535 1\n", [[1.0, 0.0, 0.2], [0.0, 1.0, 0.0]]),
        ("float", "0 0 0 1 0 0.2 1\n1 0 0 0 1 0 1\n0 1 0 0 0 1 1\n", [[1.0, 0.0, 0.2], [0.0, 1.0, 0.0]]),
    ];
    for (ty, body, want) in cases {
        let path = d.join(format!("{ty}.ply"));
        std::fs::write(&path, format!("{}{body}3 0 1 2\n", head(ty))).unwrap();
        let file = load::mesh(&path).unwrap_or_else(|e| panic!("{e}"));
        let c = &file.parts[0].mesh.colours;
        assert_eq!(c.len(), 3, "{ty}");
        for (got, want) in c.iter().zip(want) {
            assert!((*got - Vec3::from(want)).abs().max_element() < 1e-6, "{ty}: {got} vs {want:?}");
        }
    }
    let obj = d.join("coloured.obj");
    std::fs::write(&obj, "v 0 0 0 1 0 0\nv 1 0 0 0 1 0\nv 0 1 0 0 0 1\nf 1 2 3\n").unwrap();
    let file = load::mesh(&obj).unwrap();
    assert_eq!(file.parts[0].mesh.colours, vec![Vec3::X, Vec3::Y, Vec3::Z]);
    // a bare mesh file draws its colours on white; --no-vertex-colors is
    // the same file without them
    let scene = load::mesh_scene(&obj, 64, 48).unwrap();
    assert!(scene.objects[0].draws_colours());
    assert_eq!(scene.objects[0].material.diffuse, Vec3::ONE);
    let mut off = scene.clone();
    phong::scene::look::Look { vertex_colours: Some(false), ..Default::default() }.apply(&mut off, true);
    let plain = d.join("plain.obj");
    std::fs::write(&plain, "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").unwrap();
    let plain = load::mesh_scene(&plain, 64, 48).unwrap();
    assert_eq!(render(&off, &RenderOptions::default()).rgb, render(&plain, &RenderOptions::default()).rgb);
}
