//! Beyond the chapter: point and spot lights, Blinn-Phong, the specular
//! gate, Gouraud and flat shading, culling and two-sided lighting, each
//! against what it must compute (in f64 where there is a formula).

mod common;

use common::*;
use glam::{DVec3, Vec3};
use phong::lighting::{self, SpecularModel};
use phong::options::Cull;
use phong::options::Shading;
use phong::{render, Light, Material, Mesh, RenderOptions, Scene, Terms};

/// A square of side 2 in the plane y = 0, normal +y, in a grid of
/// `n` × `n` quads (two triangles each), counter-clockwise seen from above.
fn floor(n: u32) -> Mesh {
    let mut m = Mesh::default();
    for j in 0..=n {
        for i in 0..=n {
            m.positions.push(Vec3::new(-1.0 + 2.0 * i as f32 / n as f32, 0.0, -1.0 + 2.0 * j as f32 / n as f32));
            m.normals.push(Vec3::Y);
        }
    }
    for j in 0..n {
        for i in 0..n {
            let k = j * (n + 1) + i;
            m.triangles.push([k, k + n + 1, k + 1]);
            m.triangles.push([k + 1, k + n + 1, k + n + 2]);
        }
    }
    m
}

/// Diffuse only, m_d = 1: a pixel's value is the light's diffuse term.
fn matte() -> Material {
    Material { diffuse: Vec3::ONE, specular: Vec3::ZERO, ambient: Vec3::ZERO, ..Material::default() }
}

/// The floor seen from above, lit by `light`.
fn floor_scene(light: Light) -> Scene {
    let cam = camera(DVec3::new(0.0, 3.0, 0.001), DVec3::ZERO, 50.0, 0.5, 10.0);
    scene(96, 96, cam, vec![object(floor(1), matte())], vec![light])
}

/// For each pixel whose ray hits the floor: the world point and the 8-bit
/// red value rendered there.
fn floor_samples(s: &Scene) -> Vec<(DVec3, u8)> {
    let fb = render(s, &RenderOptions::default());
    let mut out = Vec::new();
    for y in 0..s.output.height {
        for x in 0..s.output.width {
            let (o, d) = pixel_ray(&s.camera, s.output.width, s.output.height, x, y);
            let t = -o.y / d.y;
            let p = o + d * t;
            // not too near the square's edges, where coverage decides
            if t > 0.0 && p.x.abs() < 0.95 && p.z.abs() < 0.95 {
                out.push((p, fb.pixel(x, y)[0]));
            }
        }
    }
    out
}

fn unorm(c: f64) -> f64 {
    c.clamp(0.0, 1.0) * 255.0
}

#[test]
fn point_light_falloff_matches_f64_at_every_distance() {
    let pos = DVec3::new(0.3, 0.5, -0.2);
    let (c, l, q) = (0.25, 0.5, 2.0);
    let light = Light::point(pos.as_vec3(), Vec3::new(c, l, q), Vec3::ONE, Vec3::ZERO, Vec3::ZERO);
    let samples = floor_samples(&floor_scene(light));
    assert!(samples.len() > 4000, "{} samples", samples.len());
    let mut worst: f64 = 0.0;
    for (p, got) in samples {
        let to = pos - p;
        let d = to.length();
        let want = (to / d).y.max(0.0) / (c as f64 + l as f64 * d + q as f64 * d * d);
        worst = worst.max((got as f64 - unorm(want)).abs());
    }
    // 8-bit rounding (0.5) and the fast normalise and position in f32
    assert!(worst <= 1.0, "worst error {worst}/255");
}

#[test]
fn a_spot_is_full_inside_its_inner_cone_dark_outside_its_outer_and_smooth_between() {
    let pos = DVec3::new(0.0, 1.0, 0.0);
    let axis = DVec3::new(0.2, -1.0, 0.1).normalize();
    let (inner, outer) = (15.0f64, 30.0f64);
    let light = Light::spot(
        pos.as_vec3(),
        axis.as_vec3(),
        inner as f32,
        outer as f32,
        Vec3::X,
        Vec3::ONE,
        Vec3::ZERO,
        Vec3::ZERO,
    )
    .unwrap();
    let (mut inside, mut outside, mut between) = (0, 0, 0);
    for (p, got) in floor_samples(&floor_scene(light)) {
        let l = (pos - p).normalize();
        let cos = (-l).dot(axis);
        let (ci, co) = (inner.to_radians().cos(), outer.to_radians().cos());
        let cone = if cos <= co {
            outside += 1;
            0.0
        } else if cos >= ci {
            inside += 1;
            1.0
        } else {
            between += 1;
            let t = (cos - co) / (ci - co);
            t * t * (3.0 - 2.0 * t)
        };
        let want = unorm(l.y.max(0.0) * cone);
        assert!((got as f64 - want).abs() <= 1.0, "at {p}: got {got}, want {want:.2} (cos θ = {cos:.5})");
    }
    assert!(inside > 100 && outside > 100 && between > 100, "{inside} {outside} {between}");
}

#[test]
fn blinn_phong_specular_matches_f64() {
    let n = DVec3::new(0.1, 0.9, 0.3).normalize();
    let v = DVec3::new(-0.4, 0.7, 0.6).normalize();
    let l = DVec3::new(0.5, 0.6, -0.2).normalize();
    let sh = 27.0;
    let m = Material { specular: Vec3::new(0.9, 0.6, 0.3), specular_model: SpecularModel::BlinnPhong, ..matte() };
    let light = Light::directional(l.as_vec3(), Vec3::ZERO, Vec3::new(1.0, 0.8, 0.5), Vec3::ZERO).unwrap();
    let m = Material { shininess: sh as f32, diffuse: Vec3::ZERO, ..m };
    let got = lighting::phong_one(n.as_vec3(), v.as_vec3(), Vec3::ZERO, Vec3::ZERO, &m, &[light], Terms::ALL);
    let h = (l + v).normalize();
    let k = n.dot(h).max(0.0).powf(sh);
    let want = DVec3::new(0.9, 0.48, 0.15) * k;
    // the fast normalise and pow are good to ~10⁻⁴ here, far below 1/255
    assert!((got.as_dvec3() - want).abs().max_element() < 1e-4, "{got} vs {want}");
    // and it is not the Phong term
    let phong_term = (2.0 * n * n.dot(l) - l).dot(v).max(0.0).powf(sh);
    assert!((k - phong_term).abs() > 0.01, "{k} {phong_term}");
}

#[test]
fn the_gate_drops_highlights_of_lights_behind_the_surface_only() {
    // light behind the surface (n·l < 0) with r toward the viewer: the
    // chapter's formula gives a highlight, the gate removes it
    let n = Vec3::Z;
    let l = Vec3::new(0.0, 0.6, -0.8);
    let r: Vec3 = lighting::reflect(phong::simd::Scalar, n.into(), l.into(), n.dot(l)).into();
    let light = Light::directional(l, Vec3::ONE, Vec3::ONE, Vec3::ZERO).unwrap();
    let m = Material { ambient: Vec3::ZERO, specular: Vec3::ONE, shininess: 8.0, ..Material::default() };
    let open = lighting::phong_one(n, r, Vec3::ZERO, m.diffuse, &m, &[light], Terms::ALL);
    assert!(open.x > 0.9, "{open}");
    let gated = Material { gate_specular: true, ..m };
    assert_eq!(lighting::phong_one(n, r, Vec3::ZERO, m.diffuse, &gated, &[light], Terms::ALL), Vec3::ZERO);
    // a light in front is gated through
    let front = Light::directional(Vec3::new(0.0, 0.6, 0.8), Vec3::ONE, Vec3::ONE, Vec3::ZERO).unwrap();
    let r: Vec3 =
        lighting::reflect(phong::simd::Scalar, n.into(), front.direction.into(), n.dot(front.direction)).into();
    assert_eq!(
        lighting::phong_one(n, r, Vec3::ZERO, m.diffuse, &gated, &[front], Terms::ALL),
        lighting::phong_one(n, r, Vec3::ZERO, m.diffuse, &m, &[front], Terms::ALL)
    );
}

fn with_shading(s: &Scene, shading: Shading) -> phong::Framebuffer {
    render(s, &RenderOptions { shading: Some(shading), ..RenderOptions::default() })
}

#[test]
fn gouraud_equals_phong_on_a_flat_lit_plane_and_differs_on_a_coarse_sphere() {
    // diffuse and ambient only: constant over a plane, so per vertex = per pixel
    let light =
        Light::directional(Vec3::new(0.3, 1.0, 0.2), Vec3::new(0.9, 0.7, 0.5), Vec3::ZERO, Vec3::splat(0.2)).unwrap();
    let mut s = floor_scene(light);
    s.objects[0].material = Material { specular: Vec3::ZERO, ambient: Vec3::splat(0.5), ..Material::default() };
    s.objects[0].mesh = std::sync::Arc::new(floor(4));
    let (p, g) = (with_shading(&s, Shading::Phong), with_shading(&s, Shading::Gouraud));
    let max_diff = p.rgb.iter().zip(&g.rgb).map(|(a, b)| a.abs_diff(*b)).max().unwrap();
    assert!(max_diff <= 1, "plane: Gouraud and Phong differ by {max_diff}");
    // a coarse sphere with a highlight: per-vertex lighting misses it
    let cam = camera(DVec3::new(0.0, 0.0, 3.0), DVec3::ZERO, 40.0, 0.5, 10.0);
    let m = Material { shininess: 60.0, specular: Vec3::ONE, ..Material::default() };
    let s =
        scene(96, 96, cam, vec![object(phong::demo::uv_sphere(8, 16), m)], vec![white_light(Vec3::new(0.2, 0.3, 1.0))]);
    let (p, g) = (with_shading(&s, Shading::Phong), with_shading(&s, Shading::Gouraud));
    let max_diff = p.rgb.iter().zip(&g.rgb).map(|(a, b)| a.abs_diff(*b)).max().unwrap();
    assert!(max_diff > 40, "sphere: Gouraud and Phong differ by only {max_diff}");
}

#[test]
fn flat_shading_gives_each_triangle_one_colour_under_a_directional_light() {
    let cam = camera(DVec3::new(0.0, 0.0, 3.0), DVec3::ZERO, 40.0, 0.5, 10.0);
    let m = Material { specular: Vec3::ZERO, ..Material::default() };
    let s = scene(
        120,
        120,
        cam,
        vec![object(phong::demo::uv_sphere(6, 12), m)],
        vec![white_light(Vec3::new(0.4, 0.5, 1.0))],
    );
    let fb = with_shading(&s, Shading::Flat);
    // facets: few distinct colours (one per visible triangle, at most 72),
    // against a smooth gradient with Phong
    let distinct = |fb: &phong::Framebuffer| {
        let mut set: Vec<[u8; 3]> = fb.rgb.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect();
        set.sort();
        set.dedup();
        set.len()
    };
    let (flat, smooth) = (distinct(&fb), distinct(&with_shading(&s, Shading::Phong)));
    assert!(flat <= 72 + 1, "flat shading shows {flat} colours");
    assert!(smooth > 3 * flat, "phong shows {smooth} colours, flat {flat}");
}

#[test]
fn culling_removes_exactly_the_back_faces_of_a_closed_mesh() {
    use phong::pipeline::setup::{project_vertices, setup_projected, Chunk, Draw};
    use phong::pipeline::vertex::{run, Uniforms};
    let c = camera(DVec3::new(0.5, 0.8, 3.0), DVec3::ZERO, 40.0, 0.5, 10.0);
    let (w, h) = (200u32, 150u32);
    let sphere = phong::demo::uv_sphere(12, 24);
    let u = Uniforms::new(glam::DMat4::IDENTITY, c.view_matrix(), c.projection_matrix(w, h), c.eye);
    let mut clip = Vec::new();
    run(&u, &sphere, &mut clip);
    let planes = phong::pipeline::clip::ClipPlanes::new(100.0, 100.0);
    let mut projected = Vec::new();
    project_vertices(&clip, &planes, w, h, &mut projected);
    let kept = |cull: Cull, tri: &[u32; 3]| {
        let mut out = Chunk::default();
        setup_projected(
            tri.map(|i| &projected[i as usize]),
            None,
            Draw { call: 0, cull, multisample: false, colours: false, coverage_only: false },
            w,
            h,
            &mut out,
        );
        !out.is_empty()
    };
    let (mut front, mut back) = (0, 0);
    for tri in &sphere.triangles {
        let [a, b, cc] = tri.map(|i| sphere.positions[i as usize].as_dvec3());
        let normal = (b - a).cross(cc - a);
        if normal.length() < 1e-9 || !kept(Cull::None, tri) {
            continue; // no area, or no pixel centre: never drawn
        }
        // front facing in f64: the face normal toward the eye
        let facing = normal.dot(c.eye - a) > 0.0;
        assert_eq!(kept(Cull::Back, tri), facing, "cull back, triangle {tri:?}");
        assert_eq!(kept(Cull::Front, tri), !facing, "cull front, triangle {tri:?}");
        if facing {
            front += 1
        } else {
            back += 1
        }
    }
    assert!(front > 100 && back > 50, "{front} front, {back} back");
    // and in a render, culling back faces of a closed mesh changes nothing
    let m = Material::default();
    let mut s = scene(w, h, c, vec![object(sphere, m)], vec![white_light(Vec3::new(0.2, 1.0, 0.4))]);
    let all = render(&s, &RenderOptions::default());
    s.objects[0].options.cull = Cull::Back;
    assert!(render(&s, &RenderOptions::default()) == all);
    s.objects[0].options.cull = Cull::Front;
    assert!(render(&s, &RenderOptions::default()) != all);
}

#[test]
fn two_sided_lighting_lights_a_back_face_as_its_front() {
    // the floor seen from below, the light below too
    let light = Light::directional(Vec3::new(0.2, -1.0, 0.1), Vec3::ONE, Vec3::ZERO, Vec3::ZERO).unwrap();
    let cam = camera(DVec3::new(0.0, -3.0, 0.001), DVec3::ZERO, 50.0, 0.5, 10.0);
    let mut s = scene(64, 64, cam, vec![object(floor(1), matte())], vec![light]);
    let one_sided = render(&s, &RenderOptions::default());
    assert!(one_sided.rgb.iter().all(|&c| c == 0), "n faces away: no diffuse");
    s.objects[0].options.two_sided = true;
    let two_sided = render(&s, &RenderOptions::default());
    // the same as the front face lit from above, mirrored
    let front = render(
        &scene(
            64,
            64,
            camera(DVec3::new(0.0, 3.0, 0.001), DVec3::ZERO, 50.0, 0.5, 10.0),
            vec![object(floor(1), matte())],
            vec![Light::directional(Vec3::new(0.2, 1.0, 0.1), Vec3::ONE, Vec3::ZERO, Vec3::ZERO).unwrap()],
        ),
        &RenderOptions::default(),
    );
    let centre = |fb: &phong::Framebuffer| fb.pixel(32, 32)[0];
    assert!(centre(&two_sided) > 200, "{}", centre(&two_sided));
    assert_eq!(centre(&two_sided), centre(&front));
}

/// A floor receding to the horizon under a fine checkerboard, `w` × `h`.
fn checker_floor(w: u32, h: u32, filter: phong::Filter) -> Scene {
    let mut m = floor(1);
    m.texcoords = m.positions.iter().map(|p| glam::Vec2::new(p.x + 1.0, p.z + 1.0) * 8.0).collect();
    let cam = camera(DVec3::new(0.0, 0.25, 1.0), DVec3::new(0.0, 0.1, -1.0), 60.0, 0.05, 10.0);
    // lit from straight above with s_d = 1 and nothing else: each pixel shows m_d
    let mut o = object(m, Material { specular: Vec3::ZERO, ambient: Vec3::ZERO, ..Material::default() });
    o.texture = Some(std::sync::Arc::new(phong::demo::checker(128, 32, [255, 255, 255], [0, 0, 0])));
    o.options.filter = Some(filter);
    let light = Light::directional(Vec3::Y, Vec3::ONE, Vec3::ZERO, Vec3::ZERO).unwrap();
    scene(w, h, cam, vec![o], vec![light])
}

/// A `k`-times supersampled image's red channel box-filtered down to
/// `w` × `h`, row by row: the reference the anti-aliasing tests compare with.
fn box_filtered(big: &phong::Framebuffer, w: u32, h: u32, k: u32) -> Vec<f64> {
    (0..w * h)
        .map(|i| {
            let (x, y) = (i % w, i / w);
            let mut sum = 0.0;
            for j in 0..k {
                for q in 0..k {
                    sum += big.pixel(x * k + q, y * k + j)[0] as f64;
                }
            }
            sum / (k * k) as f64
        })
        .collect()
}

#[test]
fn trilinear_is_closer_than_bilinear_to_a_supersampled_reference() {
    let (w, h) = (160u32, 120u32);
    const K: u32 = 4; // 4 × 4 = 16 samples a pixel
    let big = render(&checker_floor(w * K, h * K, phong::Filter::Bilinear), &RenderOptions::default());
    let reference = box_filtered(&big, w, h, K);
    let rms = |filter| {
        let fb = render(&checker_floor(w, h, filter), &RenderOptions::default());
        let sq: f64 = (0..h)
            .flat_map(|y| (0..w).map(move |x| (x, y)))
            .zip(&reference)
            .map(|((x, y), r)| (fb.pixel(x, y)[0] as f64 - r).powi(2))
            .sum();
        (sq / (w * h) as f64).sqrt()
    };
    let (bilinear, trilinear) = (rms(phong::Filter::Bilinear), rms(phong::Filter::Trilinear));
    eprintln!("rms error against the 16x reference: trilinear {trilinear:.2}, bilinear {bilinear:.2}");
    assert!(trilinear < 0.7 * bilinear, "rms error: trilinear {trilinear:.2}, bilinear {bilinear:.2}");
}

#[test]
fn srgb_output_round_trips_a_flat_texture() {
    let cam = camera(DVec3::new(0.0, 3.0, 0.001), DVec3::ZERO, 40.0, 0.5, 10.0);
    let light = Light::directional(Vec3::Y, Vec3::ONE, Vec3::ZERO, Vec3::ZERO).unwrap();
    for k in (0..=255u8).step_by(5) {
        let mut m = floor(1);
        m.texcoords = vec![glam::Vec2::ZERO; m.positions.len()];
        let mut o = object(m, Material { specular: Vec3::ZERO, ambient: Vec3::ZERO, ..Material::default() });
        o.texture = Some(std::sync::Arc::new(phong::Texture::solid([k, k / 2, 255 - k])));
        let mut s = scene(16, 16, cam, vec![o], vec![light]);
        s.output.transform.colour = phong::options::ColourSpace::Srgb;
        let fb = render(&s, &RenderOptions::default());
        let got = fb.pixel(8, 8);
        let want = [k, k / 2, 255 - k];
        for c in 0..3 {
            assert!(got[c].abs_diff(want[c]) <= 1, "texel {want:?} came out {got:?}");
        }
        // and in linear light the shading saw the decoded value: at half
        // the light, the output is not half the texel
        if k == 200 {
            s.lights[0].diffuse = Vec3::splat(0.5);
            let half = render(&s, &RenderOptions::default()).pixel(8, 8)[0];
            let linear_half =
                (phong::colour::srgb_encode(0.5 * phong::colour::srgb_decode(200.0 / 255.0)) * 255.0).round() as u8;
            assert!(half.abs_diff(linear_half) <= 1 && half > 110, "{half} vs {linear_half}");
        }
    }
}

/// A flat white fan of thin wedges on black: edges at every angle.
fn wedges(w: u32, h: u32, samples: u32) -> Scene {
    let mut m = Mesh::default();
    m.positions.push(Vec3::ZERO);
    m.normals.push(Vec3::Z);
    let n = 24;
    for i in 0..=2 * n {
        let a = i as f32 / (2 * n) as f32 * std::f32::consts::TAU;
        m.positions.push(Vec3::new(a.cos(), a.sin(), 0.0) * 0.95);
        m.normals.push(Vec3::Z);
    }
    for i in 0..n {
        // every other wedge
        m.triangles.push([0, 2 * i + 1, 2 * i + 2]);
    }
    let cam = camera(DVec3::new(0.0, 0.0, 2.6), DVec3::ZERO, 45.0, 0.5, 10.0);
    let mut s = scene(w, h, cam, vec![object(m, flat(Vec3::ONE))], vec![white_light(Vec3::Z)]);
    s.output.samples = samples;
    s
}

#[test]
fn four_samples_halve_the_edge_error_against_a_64x_reference_and_leave_interiors_alone() {
    let (w, h) = (96u32, 96u32);
    const K: u32 = 8; // 8 × 8 = 64 samples a pixel
    let big = render(&wedges(w * K, h * K, 1), &RenderOptions::default());
    let reference = box_filtered(&big, w, h, K);
    let one = render(&wedges(w, h, 1), &RenderOptions::default());
    let error = |fb: &phong::Framebuffer| {
        // over the edge pixels: those the reference shows partly covered
        let (mut sq, mut n) = (0.0, 0);
        for (i, &r) in reference.iter().enumerate() {
            if r > 0.0 && r < 255.0 {
                sq += (fb.pixel(i as u32 % w, i as u32 / w)[0] as f64 - r).powi(2);
                n += 1;
            }
        }
        (sq / n as f64).sqrt()
    };
    let e1 = error(&one);
    for (samples, factor) in [(2, 0.8), (4, 0.55), (8, 0.45)] {
        let fb = render(&wedges(w, h, samples), &RenderOptions::default());
        let e = error(&fb);
        eprintln!("edge rms error against 64 samples: 1 sample {e1:.1}, {samples} samples {e:.1}");
        assert!(e < factor * e1, "{samples} samples: edge error {e:.1} vs {e1:.1} with one");
        // smoother, not blurrier: pixels wholly inside or outside are unchanged
        for (i, &r) in reference.iter().enumerate() {
            if r == 0.0 || r == 255.0 {
                let (x, y) = (i as u32 % w, i as u32 / w);
                assert_eq!(fb.pixel(x, y), one.pixel(x, y), "pixel ({x}, {y}) away from any edge changed");
            }
        }
    }
}

#[test]
fn specular_and_emissive_maps_scale_m_s_and_give_m_e() {
    use std::sync::Arc;
    let light = Light::directional(Vec3::new(0.1, 1.0, 0.3), Vec3::splat(0.6), Vec3::ONE, Vec3::splat(0.1)).unwrap();
    let textured = |material: Material| {
        let mut s = floor_scene(light);
        let mut m = floor(2);
        m.texcoords = m.positions.iter().map(|p| glam::Vec2::new(p.x, p.z)).collect();
        s.objects[0] = object(m, material);
        s
    };
    let shiny = Material { specular: Vec3::ONE, shininess: 4.0, ..Material::default() };
    let plain = render(&textured(shiny), &RenderOptions::default());
    // a white specular map changes nothing; a black one removes the highlight
    let mut s = textured(shiny);
    s.objects[0].maps.specular = Some(Arc::new(phong::Texture::solid([255, 255, 255])));
    assert!(render(&s, &RenderOptions::default()) == plain, "a white specular map changed the image");
    s.objects[0].maps.specular = Some(Arc::new(phong::Texture::solid([0, 0, 0])));
    let dull = render(&textured(Material { specular: Vec3::ZERO, ..shiny }), &RenderOptions::default());
    assert!(render(&s, &RenderOptions::default()) == dull, "a black specular map left a highlight");
    assert!(plain != dull);
    // an emissive map on an emissive-only material shows the map
    let mut s = textured(flat(Vec3::ONE));
    s.objects[0].maps.emissive = Some(Arc::new(phong::Texture::solid([10, 200, 30])));
    let fb = render(&s, &RenderOptions::default());
    assert_eq!(fb.pixel(48, 48), [10, 200, 30]);
}

#[test]
fn a_map_filtered_trilinearly_reads_its_own_level_of_detail() {
    use std::sync::Arc;
    // an emissive map of one-texel black and white columns, 64 × 64,
    // repeated 8 times across the floor seen from above (no diffuse
    // texture): about 5 texels a pixel, λ ≈ 2.4; from level 1 on, every
    // texel is the columns' mean, 128
    let light = Light::directional(Vec3::Y, Vec3::ZERO, Vec3::ZERO, Vec3::ZERO).unwrap();
    let mut s = floor_scene(light);
    let mut m = floor(2);
    m.texcoords = m.positions.iter().map(|p| glam::Vec2::new(p.x, p.z) * 4.0).collect();
    s.objects[0] = object(m, flat(Vec3::ONE));
    let rgba: Vec<u8> = (0..64 * 64).flat_map(|i| if i % 2 == 0 { [255; 4] } else { [0, 0, 0, 255] }).collect();
    s.objects[0].maps.emissive = Some(Arc::new(phong::Texture::from_rgba8_top_down(64, 64, &rgba).unwrap()));
    let trilinear = render(&s, &RenderOptions { filter: phong::Filter::Trilinear, ..Default::default() });
    let bilinear = render(&s, &RenderOptions::default());
    let (mut worst, mut aliased) = (0, 0);
    for y in 24..72 {
        for x in 24..72 {
            worst = worst.max((trilinear.pixel(x, y)[0] as i32 - 128).abs());
            aliased = aliased.max((bilinear.pixel(x, y)[0] as i32 - 128).abs());
        }
    }
    assert!(aliased > 40, "the map is minified: level 0 aliases ({aliased})");
    assert!(worst <= 2, "trilinear reads the map's own levels: {worst} levels from the mean");
}

#[test]
fn a_flat_normal_map_changes_nothing_and_a_tilted_one_turns_n_along_the_tangent() {
    use std::sync::Arc;
    // the floor from above, u along +x, v along +z; light from +x or −x
    let scene_lit_from = |x: f32, map: Option<[u8; 3]>| {
        let light = Light::directional(Vec3::new(x, 1.0, 0.0), Vec3::ONE, Vec3::ZERO, Vec3::ZERO).unwrap();
        let mut s = floor_scene(light);
        let mut m = floor(2);
        m.texcoords = m.positions.iter().map(|p| glam::Vec2::new(p.x, p.z)).collect();
        s.objects[0] = object(m, Material { specular: Vec3::splat(0.3), ..matte() });
        s.objects[0].maps.normal = map.map(|c| Arc::new(phong::Texture::solid(c)));
        s
    };
    for x in [1.0, -1.0] {
        let plain = render(&scene_lit_from(x, None), &RenderOptions::default());
        let flat_map = render(&scene_lit_from(x, Some([128, 128, 255])), &RenderOptions::default());
        assert!(flat_map == plain, "a flat normal map changed the image");
        // tilted toward +u (+x): brighter under a light from +x, darker from −x
        let tilted = render(&scene_lit_from(x, Some([200, 128, 220])), &RenderOptions::default());
        let (a, b) = (tilted.pixel(48, 48)[0] as i32, plain.pixel(48, 48)[0] as i32);
        if x > 0.0 {
            assert!(a > b + 20, "light from +x: {a} vs {b}");
        } else {
            assert!(a < b - 20, "light from −x: {a} vs {b}");
        }
    }
}

#[test]
fn the_simd_fragment_path_gives_the_scalar_shaders_bytes_for_every_option() {
    use std::sync::Arc;
    // A white specular map multiplies m_s by exactly 1 but sends a draw
    // call down the scalar path: the two renders must agree byte for byte.
    let point =
        Light::point(Vec3::new(0.3, 0.8, 0.4), Vec3::new(0.5, 0.5, 1.0), Vec3::ONE, Vec3::ONE, Vec3::splat(0.1));
    let sun = Light::directional(Vec3::new(-0.4, 1.0, 0.2), Vec3::splat(0.5), Vec3::splat(0.5), Vec3::ZERO).unwrap();
    for (filter, srgb, model, gate, two_sided) in [
        (phong::Filter::Trilinear, false, SpecularModel::Phong, false, false),
        (phong::Filter::Bilinear, true, SpecularModel::BlinnPhong, true, true),
        (phong::Filter::Trilinear, true, SpecularModel::Phong, false, true),
        (phong::Filter::Nearest, false, SpecularModel::BlinnPhong, false, false),
    ] {
        let mut s = checker_floor(120, 90, filter);
        s.lights = vec![point, sun];
        s.objects[0].material = Material {
            specular: Vec3::splat(0.7),
            shininess: 12.0,
            specular_model: model,
            gate_specular: gate,
            ..s.objects[0].material
        };
        s.objects[0].options.two_sided = two_sided;
        if srgb {
            s.output.transform.colour = phong::options::ColourSpace::Srgb;
        }
        let simd = render(&s, &RenderOptions::default());
        s.objects[0].maps.specular = Some(Arc::new(phong::Texture::solid([255, 255, 255])));
        let scalar = render(&s, &RenderOptions::default());
        assert!(
            simd == scalar,
            "{filter:?}, srgb {srgb}, {model:?}, gate {gate}, two-sided {two_sided}: the paths differ"
        );
    }
}

/// Mesa's 4-sample positions (llvmpipe's `lp_sample_pos_4x`), from a
/// pixel's lower-left corner in GL's window coordinates, y up.
const GL_SAMPLES_4X: [(f64, f64); 4] = [(0.375, 0.125), (0.875, 0.375), (0.125, 0.625), (0.625, 0.875)];

#[test]
fn four_samples_lie_where_gl_puts_them_in_its_y_up_window() {
    // a 16 × 16 image of the square [-1, 1]² (90° at distance 1), one
    // pixel 1/8 wide; pixel (8, 8) has its centre at (1/16, −1/16)
    let (w, h) = (16u32, 16u32);
    let px = 2.0 / w as f32;
    let centre = glam::Vec2::new(-1.0 + 8.5 * px, 1.0 - 8.5 * px);
    let cam = camera(DVec3::new(0.0, 0.0, 1.0), DVec3::ZERO, 90.0, 0.1, 10.0);
    // a right-angled corner at `corner` (in pixels from the centre, y up),
    // opening right and `up` or down
    let corner_scene = |corner: (f32, f32), up: bool| {
        let c = centre + glam::Vec2::new(corner.0, corner.1) * px;
        let dy = if up { 3.0 * px } else { -3.0 * px };
        let m = Mesh {
            positions: vec![
                c.extend(0.0),
                (c + glam::Vec2::new(3.0 * px, 0.0)).extend(0.0),
                Vec3::new(c.x, c.y + dy, 0.0),
            ],
            normals: vec![Vec3::Z; 3],
            triangles: vec![if up { [0, 1, 2] } else { [0, 2, 1] }],
            ..Mesh::default()
        };
        let mut s = scene(w, h, cam, vec![object(m, flat(Vec3::ONE))], vec![white_light(Vec3::Z)]);
        s.output.samples = 4;
        s
    };
    for corner in [(0.0, 0.0), (0.1875, 0.0), (-0.25, 0.25), (0.0, -0.25), (-0.4, 0.05)] {
        for up in [true, false] {
            // the samples of GL's pattern inside the corner's quarter plane
            let inside = GL_SAMPLES_4X
                .iter()
                .filter(|&&(sx, sy)| {
                    let (dx, dy) = (sx - 0.5 - corner.0 as f64, sy - 0.5 - corner.1 as f64);
                    dx > 0.0 && if up { dy > 0.0 } else { dy < 0.0 }
                })
                .count() as u32;
            let s = corner_scene(corner, up);
            let mut r = phong::Renderer::default();
            r.render(&s, &RenderOptions::default());
            let alpha = r.coverage(&s, &RenderOptions::default())[(8 * w + 8) as usize] as u32;
            assert_eq!(
                alpha,
                (inside * 255 + 2) / 4,
                "corner {corner:?} opening right and {}",
                if up { "up" } else { "down" }
            );
        }
    }
}

#[test]
fn gouraud_interpolates_a_point_lights_vertex_colours_across_a_face_of_one_normal() {
    // the floor's two triangles share one normal; a point light near one
    // corner lights its vertices differently, and Gouraud must blend them
    // (a face of equal normals was once taken as flat: one vertex's D)
    let light = Light::point(Vec3::new(0.9, 0.3, 0.9), Vec3::new(1.0, 0.0, 2.0), Vec3::ONE, Vec3::ZERO, Vec3::ZERO);
    let mut s = floor_scene(light);
    s.objects[0].options.shading = Shading::Gouraud;
    let fb = render(&s, &RenderOptions::default());
    let reds: std::collections::BTreeSet<u8> = fb.rgb.chunks(3).map(|p| p[0]).filter(|&r| r > 0).collect();
    assert!(reds.len() > 50, "{} distinct levels across the floor", reds.len());
}
