//! The fused pass (interpolation, fragment shader and output merge in one
//! loop, for the chapter's case) against the general path, stage by stage:
//! the same bytes, for every case the fused pass takes.

mod common;

use std::sync::Arc;

use glam::{DMat4, DVec3, Vec3};
use phong::lighting::Terms;
use phong::options::Filter;
use phong::pipeline::{RenderOptions, Renderer};
use phong::{demo, Light, Material, Mesh, Scene};

fn both(scene: &Scene, options: &RenderOptions) -> (Vec<u8>, Vec<u8>) {
    if matches!(phong::simd::Isa::detect(), phong::simd::Isa::Portable) {
        eprintln!(
            "skip: no AVX2 or SIMD128 here (or PHONG_PORTABLE): no fused pass to compare, both sides are the general path"
        );
    }
    let fused = Renderer::default().render(scene, options).rgb;
    let mut general = Renderer::default();
    general.general_path_only = true;
    let general = general.render(scene, options).rgb;
    (fused, general)
}

fn assert_same(scene: &Scene, options: &RenderOptions, what: &str) {
    let (fused, general) = both(scene, options);
    let differ = fused.chunks(3).zip(general.chunks(3)).filter(|(a, b)| a != b).count();
    assert_eq!(differ, 0, "{what}: {differ} pixels differ");
    // and something was drawn
    let background = &general[..3];
    assert!(general.chunks(3).filter(|p| p != &background).count() > 100, "{what}: nothing drawn");
}

/// A soup of random triangles of every size, overlapping, some crossing
/// the image's edges and the near plane.
fn soup(count: usize, seed: u32) -> Mesh {
    let mut s = seed;
    let mut rnd = move || {
        s = s.wrapping_mul(1664525).wrapping_add(1013904223);
        (s >> 8) as f32 / (1 << 24) as f32 * 2.0 - 1.0
    };
    let mut mesh = Mesh::default();
    for t in 0..count {
        let centre = Vec3::new(rnd() * 1.6, rnd() * 1.2, rnd() * 1.5);
        let size = if t % 7 == 0 { 1.5 } else { 0.15 };
        // every third triangle flat: one normal at its three vertices
        let face = Vec3::new(rnd(), rnd(), rnd() + 1.5);
        for _ in 0..3 {
            mesh.positions.push(centre + Vec3::new(rnd(), rnd(), rnd()) * size);
            mesh.normals.push(if t % 3 == 0 { face } else { Vec3::new(rnd(), rnd(), rnd() + 1.5) });
            mesh.texcoords.push(glam::Vec2::new(rnd() * 3.0, rnd() * 3.0));
        }
        let i = 3 * t as u32;
        mesh.triangles.push([i, i + 1, i + 2]);
    }
    mesh
}

#[test]
fn the_demo_renders_the_same_through_both_paths() {
    // (the last tile column 11, 5 and 6 pixels wide: rows copied to the
    // image as whole 16 bytes and a last 16, or fewer than 16 bytes)
    for (w, h) in [(320, 240), (203, 117), (197, 61), (198, 33)] {
        assert_same(&demo::scene(w, h), &RenderOptions::default(), &format!("demo {w}x{h}"));
    }
    // images of one row, an odd number of rows, fewer than eight columns
    // (the fused pass walks two rows and eight columns at a time)
    for (w, h) in [(1, 1), (5, 3), (9, 1), (7, 65), (66, 2), (130, 67)] {
        let (fused, general) = both(&demo::scene(w, h), &RenderOptions::default());
        assert!(fused == general, "demo {w}x{h}");
    }
}

#[test]
fn every_case_the_fused_pass_takes_matches_the_general_path() {
    // a power-of-two texture (the samplers' integer blend) and not (the
    // float blend)
    let textures = [64, 48].map(|size| Arc::new(demo::checker(size, 8, [200, 40, 90], [30, 210, 140])));
    let lights = [
        Light::directional(Vec3::new(0.3, 0.8, 0.6), Vec3::ONE, Vec3::ONE, Vec3::splat(0.2)).unwrap(),
        // coloured, and no ambient (the fused pass leaves out a zero term
        // and factors of 1)
        Light::directional(Vec3::new(-0.7, 0.2, 0.4), Vec3::new(0.3, 0.4, 0.9), Vec3::splat(0.5), Vec3::ZERO).unwrap(),
    ];
    for (case, (filter, textured, shininess, light_count)) in [
        (Filter::Bilinear, true, 32.0, 1),
        (Filter::Nearest, true, 24.0, 2),
        (Filter::Bilinear, false, 20.5, 2), // sh not a whole number: exp2 and log2
        (Filter::Bilinear, true, 200.0, 1), // a whole number past the squarings
        (Filter::Bilinear, true, 16.0, 1),  // the texture not a power of two
    ]
    .into_iter()
    .enumerate()
    {
        // two draw calls, so that groups of eight pixels hold both
        let objects = (0..2)
            .map(|o| {
                let material = Material {
                    diffuse: Vec3::new(0.8, 0.5, 0.3),
                    specular: Vec3::splat(0.6),
                    ambient: Vec3::new(0.2, 0.3, 0.4),
                    emissive: Vec3::new(0.05 * o as f32, 0.0, 0.1),
                    shininess,
                    ..Material::default()
                };
                let mut ob = common::object(soup(400, 7 + o + case as u32), material);
                ob.world = DMat4::from_rotation_y(0.3 * o as f64);
                ob.texture = textured.then(|| textures[case / 4].clone());
                ob.options.filter = Some(filter);
                ob
            })
            .collect();
        let camera = common::camera(DVec3::new(0.2, 0.3, 3.5), DVec3::ZERO, 45.0, 1.5, 8.0);
        let scene = common::scene(251, 167, camera, objects, lights[..light_count].to_vec());
        assert_same(&scene, &RenderOptions::default(), &format!("case {case}"));
        // each term alone, as the per-term pictures draw them
        for (t, name) in Terms::NAMES.iter().enumerate() {
            let terms = Terms { diffuse: t == 0, specular: t == 1, ambient: t == 2, emissive: t == 3 };
            let options = RenderOptions { terms, ..RenderOptions::default() };
            let (fused, general) = both(&scene, &options);
            assert!(fused == general, "case {case}, {name} alone");
        }
    }
}

/// A cube from −1 to 1 with one normal per face (each corner repeated per
/// face, as a flat-shaded mesh or an STL file has it), the `i`th corner of
/// each face at texture coordinate `uv(i)`.
fn flat_cube(uv: impl Fn(usize) -> glam::Vec2) -> Mesh {
    let mut mesh = Mesh::default();
    for axis in 0..3 {
        for sign in [-1.0f32, 1.0] {
            let mut n = Vec3::ZERO;
            n[axis] = sign;
            let (u, v) = (Vec3::new(n.y, n.z, n.x), Vec3::new(n.z, n.x, n.y));
            let first = mesh.positions.len() as u32;
            for (i, (a, b)) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)].into_iter().enumerate() {
                mesh.positions.push(n + u * a + v * b);
                mesh.normals.push(n);
                mesh.texcoords.push(uv(i));
            }
            mesh.triangles.push([first, first + 1, first + 2]);
            mesh.triangles.push([first, first + 2, first + 3]);
        }
    }
    mesh
}

/// A cube with one normal per face (each corner repeated per face, as a
/// flat-shaded mesh or an STL file has it), seen at an angle, textured:
/// large flat triangles, whose groups the fused pass shades in pairs.
#[test]
fn a_cube_with_flat_faces_renders_the_same_through_both_paths() {
    let mesh = flat_cube(|i| glam::Vec2::new(i as f32 * 0.37, (i % 2) as f32 * 0.61));
    let texture = Arc::new(demo::checker(64, 8, [200, 40, 90], [30, 210, 140]));
    let material = Material { specular: Vec3::splat(0.4), shininess: 32.0, ..Material::default() };
    let mut cube = common::object(mesh, material);
    cube.texture = Some(texture);
    let camera = common::camera(DVec3::new(2.1, 1.7, 3.2), DVec3::ZERO, 45.0, 1.0, 10.0);
    let light = Light::directional(Vec3::new(0.5, 0.8, 0.3), Vec3::ONE, Vec3::ONE, Vec3::splat(0.2)).unwrap();
    let scene = common::scene(300, 200, camera, vec![cube], vec![light]);
    assert_same(&scene, &RenderOptions::default(), "cube");
}

/// The scene the `render` fuzz target builds from its bytes (as f32: a
/// camera and light, then vertices), here from inputs it found.
fn fuzz_scene(data: &[u8]) -> Option<Scene> {
    use glam::Vec2;
    let floats: Vec<f32> = data.chunks_exact(4).map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]])).collect();
    if floats.len() < 8 + 9 {
        return None;
    }
    let (head, rest) = floats.split_at(8);
    let n = rest.len() / 8;
    let mut mesh = Mesh::default();
    for v in rest.chunks_exact(8) {
        mesh.positions.push(Vec3::new(v[0], v[1], v[2]));
        mesh.normals.push(Vec3::new(v[3], v[4], v[5]));
        mesh.texcoords.push(Vec2::new(v[6], v[7]));
    }
    mesh.triangles =
        data.chunks(3).take(64).map(|c| [0, 1, 2].map(|k| c.get(k).copied().unwrap_or(0) as u32 % n as u32)).collect();
    let material = Material { shininess: head[7], ..Material::default() };
    let mut object = common::object(mesh, material);
    object.texture = Some(Arc::new(demo::checker(8, 2, [255, 0, 0], [0, 0, 255])));
    let mut scene = Scene::framing(vec![object], DVec3::Y, 24, 16);
    scene.camera.eye = DVec3::new(head[0] as f64, head[1] as f64, head[2] as f64);
    scene.lights[0].direction = Vec3::new(head[3], head[4], head[5]);
    if head[6].is_finite() && head[6] > 0.0 {
        scene.camera.near = (head[6] as f64).min(scene.camera.far * 0.5);
    }
    Some(scene)
}

#[test]
fn inputs_the_fuzzer_found_render_the_same_through_both_paths() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fused-regressions");
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        let scene = fuzz_scene(&std::fs::read(&path).unwrap()).unwrap();
        let (fused, general) = both(&scene, &RenderOptions::default());
        for (i, (a, b)) in fused.chunks(3).zip(general.chunks(3)).enumerate() {
            assert_eq!(a, b, "{}: pixel {i}", path.display());
        }
    }
}

/// A quad on y = `y`, `r` on a side from the centre: a floor that receives
/// shadows (and casts none), reaching past the casters' map.
fn floor(y: f32, r: f32) -> phong::scene::Object {
    let mut mesh = Mesh::default();
    for (x, z) in [(-r, -r), (-r, r), (r, r), (r, -r)] {
        mesh.positions.push(Vec3::new(x, y, z));
        mesh.normals.push(Vec3::Y);
        mesh.texcoords.push(glam::Vec2::new(x, z));
    }
    mesh.triangles = vec![[0, 1, 2], [0, 2, 3]];
    let mut floor = common::object(mesh, Material { specular: Vec3::splat(0.3), ..Material::default() });
    floor.options.casts_shadows = false;
    floor
}

/// Shadows inside the fused pass (the world position from each pixel's
/// ray, the test with gathers) against the general path's lane loops:
/// hard and PCF, one and two shadowing lights, small maps (100 texels: a
/// last block of texels part empty; much of the
/// floor outside them) and the default, flat and smooth triangles, a
/// texture or none, each term alone.
#[test]
fn shadowed_draw_calls_match_the_general_path() {
    use phong::lighting::{Shadow, ShadowMode};
    // a power-of-two texture (the samplers' integer blend) and not (the
    // float blend)
    let textures = [64, 48].map(|size| Arc::new(demo::checker(size, 8, [200, 40, 90], [30, 210, 140])));
    let light = |d: Vec3, mode: ShadowMode, resolution: u32| Light {
        shadow: Shadow { resolution, ..Shadow::new(mode) },
        ..Light::directional(d, Vec3::ONE, Vec3::splat(0.8), Vec3::splat(0.15)).unwrap()
    };
    let cases = [
        (vec![light(Vec3::new(0.3, 0.9, 0.4), ShadowMode::Pcf, 2048)], true),
        (vec![light(Vec3::new(-0.4, 0.8, 0.2), ShadowMode::Hard, 64)], false),
        (
            vec![
                light(Vec3::new(0.3, 0.9, 0.4), ShadowMode::Hard, 512),
                // a light that casts none between two that do
                Light::directional(Vec3::new(0.0, 0.3, 1.0), Vec3::splat(0.3), Vec3::ZERO, Vec3::ZERO).unwrap(),
                light(Vec3::new(-0.5, 0.7, -0.3), ShadowMode::Pcf, 100),
            ],
            true,
        ),
    ];
    for (case, (lights, textured)) in cases.into_iter().enumerate() {
        let mut objects: Vec<_> = (0..2)
            .map(|o| {
                let material = Material { specular: Vec3::splat(0.5), shininess: 24.0, ..Material::default() };
                let mut ob = common::object(soup(300, 11 + o + case as u32), material);
                ob.world = DMat4::from_translation(DVec3::new(0.0, 0.8, 0.0)) * DMat4::from_rotation_y(0.4 * o as f64);
                ob.texture = textured.then(|| textures[case / 4].clone());
                ob
            })
            .collect();
        objects.push(floor(-1.2, 6.0));
        let camera = common::camera(DVec3::new(0.5, 3.0, 5.5), DVec3::new(0.0, -0.3, 0.0), 50.0, 1.0, 20.0);
        let scene = common::scene(263, 171, camera, objects, lights);
        assert_same(&scene, &RenderOptions::default(), &format!("shadowed case {case}"));
        for (t, name) in Terms::NAMES.iter().enumerate() {
            let terms = Terms { diffuse: t == 0, specular: t == 1, ambient: t == 2, emissive: t == 3 };
            let (fused, general) = both(&scene, &RenderOptions { terms, ..RenderOptions::default() });
            assert!(fused == general, "shadowed case {case}, {name} alone");
        }
        // and some of the floor is in shadow: the test is not always lit
        let unshadowed: Vec<Light> = scene.lights.iter().map(|l| Light { shadow: Shadow::default(), ..*l }).collect();
        let lit = Scene { lights: unshadowed, ..scene.clone() };
        let (a, b) = (both(&scene, &RenderOptions::default()).0, both(&lit, &RenderOptions::default()).0);
        // (a pixel's channels summed wide: three bytes overflow a u8)
        let sum = |c: &[u8]| c.iter().map(|&b| u32::from(b)).sum::<u32>();
        let darker = a.chunks(3).zip(b.chunks(3)).filter(|(s, l)| sum(s) < sum(l)).count();
        assert!(darker > 500, "shadowed case {case}: {darker} pixels in shadow");
    }
}

/// The flat cube's pairs of groups, shadowed onto a floor and onto itself.
#[test]
fn a_shadowed_flat_cube_renders_the_same_through_both_paths() {
    use phong::lighting::{Shadow, ShadowMode};
    let mesh = flat_cube(|_| glam::Vec2::ZERO);
    for mode in [ShadowMode::Hard, ShadowMode::Pcf] {
        let cube = common::object(mesh.clone(), Material { specular: Vec3::splat(0.4), ..Material::default() });
        let camera = common::camera(DVec3::new(3.1, 2.7, 4.2), DVec3::ZERO, 45.0, 1.0, 20.0);
        let light = Light {
            shadow: Shadow::new(mode),
            ..Light::directional(Vec3::new(0.5, 0.8, 0.3), Vec3::ONE, Vec3::ONE, Vec3::splat(0.2)).unwrap()
        };
        let scene = common::scene(300, 200, camera, vec![cube, floor(-1.0, 5.0)], vec![light]);
        assert_same(&scene, &RenderOptions::default(), &format!("shadowed cube, {mode:?}"));
    }
}

/// Where no fragment can fall inside a map, the fused pass leaves the
/// shadow test out ([`phong::pipeline::shadow::Reach`]): for a caster far
/// to one side of a wide floor, its reach is a part of the image, holds
/// every pixel the shadow darkens, and the image is the general path's.
#[test]
fn the_shadow_test_is_left_out_beyond_the_maps_reach() {
    use phong::lighting::{Shadow, ShadowMode};
    let light = Light {
        shadow: Shadow::new(ShadowMode::Pcf),
        ..Light::directional(Vec3::new(0.2, 1.0, 0.1), Vec3::ONE, Vec3::ONE, Vec3::splat(0.2)).unwrap()
    };
    let mut caster = common::object(soup(200, 5), Material::default());
    caster.world = DMat4::from_translation(DVec3::new(-3.0, 0.5, 0.0)) * DMat4::from_scale(DVec3::splat(0.5));
    let camera = common::camera(DVec3::new(0.0, 6.0, 7.0), DVec3::new(0.0, -1.0, 0.0), 60.0, 1.0, 30.0);
    let scene = common::scene(320, 240, camera, vec![caster, floor(-1.0, 8.0)], vec![light]);
    assert_same(&scene, &RenderOptions::default(), "a caster to one side");
    let mut r = Renderer::default();
    let shadowed = r.render(&scene, &RenderOptions::default()).rgb;
    let v = scene.camera.projection_matrix(320, 240) * scene.camera.view_matrix();
    let reach = r.shadow_maps().expect("maps").reach(&scene, &mut phong::mesh::KnownBounds::default(), v, 320, 240);
    let [lx, ly, hx, hy] = reach.0.expect("a rectangle, not the whole image");
    assert!(lx > 0.0 || ly > 0.0 || hx < 320.0 || hy < 240.0, "the reach {:?} is the whole image", reach.0);
    let unlit = Scene { lights: vec![Light { shadow: Shadow::default(), ..scene.lights[0] }], ..scene.clone() };
    let lit = Renderer::default().render(&unlit, &RenderOptions::default()).rgb;
    let mut darker = 0;
    for (k, (s, l)) in shadowed.chunks(3).zip(lit.chunks(3)).enumerate() {
        if s != l {
            darker += 1;
            let (x, y) = (k % 320, k / 320);
            assert!(reach.meets(x, y, x + 1, y + 1), "pixel ({x}, {y}) is shadowed outside the reach {:?}", reach.0);
        }
    }
    assert!(darker > 100, "{darker} pixels shadowed");
}
