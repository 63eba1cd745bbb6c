//! The GPU backend against the CPU backend, on scenes made here: a lit
//! sphere, a textured plane, many coloured lights, every `--terms` subset.
//! Both backends compute the chapter's formula; they differ where
//! rasterization rules and float order do (edge pixels, the last bit of a
//! sum). Tolerance: PSNR ≥ 50 dB, and at least 99.5 % of pixels within 2
//! levels of 255.
//!
//! Where no adapter exists the tests say `skip:` and pass, unless
//! `PHONG_GPU_TESTS=require` (set by .ci/run, which installs Mesa's
//! software Vulkan, lavapipe): then a missing adapter fails them.

use std::sync::Arc;

use glam::{DMat4, DVec3, Vec3};
use phong::scene::{Camera, Object, Output};
use phong::{Light, Material, RenderOptions, Scene, Terms};
use phong_gpu::Gpu;

fn gpu() -> Option<Gpu> {
    std::env::set_var("XDG_RUNTIME_DIR", std::env::temp_dir());
    match Gpu::new() {
        Ok(g) => Some(g),
        Err(e) if std::env::var("PHONG_GPU_TESTS").is_ok_and(|v| v == "require") => panic!("{e}"),
        Err(e) => {
            eprintln!("skip: {e}");
            None
        }
    }
}

/// PSNR in dB and the share of pixels within 2 levels, of two RGB8 images.
fn compare(a: &[u8], b: &[u8]) -> (f64, f64) {
    assert_eq!(a.len(), b.len());
    let se: f64 = a.iter().zip(b).map(|(&x, &y)| (x as f64 - y as f64).powi(2)).sum();
    let mse = se / a.len() as f64;
    let psnr = if mse == 0.0 { f64::INFINITY } else { 10.0 * (255.0f64.powi(2) / mse).log10() };
    let close =
        a.chunks(3).zip(b.chunks(3)).filter(|(p, q)| p.iter().zip(*q).all(|(x, y)| x.abs_diff(*y) <= 2)).count();
    (psnr, close as f64 / (a.len() / 3) as f64)
}

fn scene(objects: Vec<Object>, lights: Vec<Light>) -> Scene {
    let camera = Camera {
        eye: DVec3::new(0.5, 1.0, 3.5),
        target: DVec3::ZERO,
        up: DVec3::Y,
        fov_y_deg: 45.0,
        near: 0.1,
        far: 20.0,
        intrinsics: None,
    };
    Scene { output: Output::new(320, 240, Vec3::splat(0.1)), camera, objects, lights, notes: Vec::new(), ground: None }
}

fn light(d: Vec3, c: Vec3) -> Light {
    Light::directional(d, c, c, c * 0.1).expect("a direction")
}

fn sphere() -> Object {
    let material = Material { diffuse: Vec3::new(0.8, 0.3, 0.2), shininess: 24.0, ..Material::default() };
    Object::new(Arc::new(phong::demo::uv_sphere(48, 96)), DMat4::IDENTITY, material, None)
}

/// A plane with a checkered texture repeated 3 × 3 times.
fn textured_plane() -> Object {
    let mut rgba = Vec::new();
    for y in 0..8 {
        for x in 0..8 {
            let on = (x + y) % 2 == 0;
            rgba.extend_from_slice(&if on { [230, 200, 40, 255] } else { [30, 60, 200, 255] });
        }
    }
    let texture = phong::texture::Texture::from_rgba8_top_down(8, 8, &rgba).expect("8 × 8");
    let mesh = phong::Mesh {
        positions: vec![
            Vec3::new(-2.0, -1.0, -2.0),
            Vec3::new(2.0, -1.0, -2.0),
            Vec3::new(2.0, -1.0, 2.0),
            Vec3::new(-2.0, -1.0, 2.0),
        ],
        normals: vec![Vec3::Y; 4],
        texcoords: vec![
            glam::Vec2::new(0.0, 3.0),
            glam::Vec2::new(3.0, 3.0),
            glam::Vec2::new(3.0, 0.0),
            glam::Vec2::ZERO,
        ],
        triangles: vec![[0, 2, 1], [0, 3, 2]],
        ..phong::Mesh::default()
    };
    Object::new(Arc::new(mesh), DMat4::IDENTITY, Material::default(), Some(Arc::new(texture)))
}

fn check(gpu: &mut Gpu, s: &Scene, options: &RenderOptions, what: &str) {
    let cpu = phong::render(s, options);
    let on_gpu = gpu.render(s, options).unwrap_or_else(|e| panic!("{what}: {e}"));
    let (psnr, close) = compare(&cpu.rgb, &on_gpu.rgb);
    eprintln!("{what}: {psnr:.1} dB, {:.3} % within 2 levels ({})", close * 100.0, gpu.adapter());
    assert!(psnr >= 50.0 && close >= 0.995, "{what}: {psnr:.1} dB, {:.3} % within 2", close * 100.0);
}

#[test]
fn the_gpu_draws_the_cpus_images_of_a_sphere_a_textured_plane_and_many_lights() {
    let Some(mut gpu) = gpu() else { return };
    let one = vec![light(Vec3::new(0.4, 0.7, 0.6), Vec3::ONE)];
    check(&mut gpu, &scene(vec![sphere()], one.clone()), &RenderOptions::default(), "sphere");
    check(&mut gpu, &scene(vec![textured_plane(), sphere()], one), &RenderOptions::default(), "textured plane");
    let many: Vec<Light> = (0..7)
        .map(|i| {
            let a = i as f32 * 0.9;
            light(Vec3::new(a.cos(), 0.6, a.sin()), Vec3::new(0.3 + 0.1 * i as f32, 0.5, 0.9 - 0.1 * i as f32) * 0.5)
        })
        .collect();
    check(&mut gpu, &scene(vec![textured_plane(), sphere()], many), &RenderOptions::default(), "7 lights");
}

#[test]
fn every_terms_subset_matches_and_a_frame_changes_only_uniforms() {
    let Some(mut gpu) = gpu() else { return };
    let mut s = scene(vec![sphere(), textured_plane()], vec![light(Vec3::new(-0.3, 0.8, 0.5), Vec3::ONE)]);
    s.objects[0].material.emissive = Vec3::new(0.1, 0.0, 0.2);
    for bits in 0..16u32 {
        let names: Vec<&str> =
            Terms::NAMES.iter().enumerate().filter(|(i, _)| bits & (1 << i) != 0).map(|(_, n)| *n).collect();
        let terms = if names.is_empty() { Terms::ALL } else { Terms::parse_list(&names.join(",")).expect("names") };
        check(&mut gpu, &s, &RenderOptions { terms, ..Default::default() }, &format!("--terms {}", names.join(",")));
    }
    // sixteen frames, one upload: the two meshes and the texture; and a
    // bind group per object, the frames writing only their uniforms
    assert_eq!(gpu.uploaded(), (2, 1));
    assert_eq!(gpu.bind_groups_made(), 2);
    // a filter binds another sampler: the textured plane's group is made again
    check(&mut gpu, &s, &RenderOptions { filter: phong::Filter::Nearest, ..Default::default() }, "nearest");
    assert_eq!(gpu.bind_groups_made(), 4);
}

#[test]
fn lights_specular_models_culling_two_sided_filters_msaa_and_shading_modes_match() {
    let Some(mut gpu) = gpu() else { return };
    let lights = vec![
        light(Vec3::new(0.4, 0.7, 0.6), Vec3::splat(0.5)),
        Light::point(
            Vec3::new(1.2, 1.0, 1.5),
            Vec3::new(1.0, 0.1, 0.05),
            Vec3::new(0.9, 0.6, 0.3),
            Vec3::ONE,
            Vec3::splat(0.05),
        ),
        Light::spot(
            Vec3::new(-1.0, 2.0, 1.0),
            Vec3::new(0.5, -1.0, -0.5),
            12.0,
            25.0,
            Vec3::new(1.0, 0.0, 0.02),
            Vec3::new(0.2, 0.5, 1.0),
            Vec3::ONE,
            Vec3::ZERO,
        )
        .expect("a spot"),
    ];
    let base = scene(vec![textured_plane(), sphere()], lights);
    check(&mut gpu, &base, &RenderOptions::default(), "point and spot lights");
    let mut blinn = base.clone();
    blinn.objects[1].material.specular_model = phong::lighting::SpecularModel::BlinnPhong;
    blinn.objects[1].material.gate_specular = true;
    check(&mut gpu, &blinn, &RenderOptions::default(), "Blinn-Phong and the gate");
    // the plane seen from below: culled, or lit as its front
    let mut below = base.clone();
    below.camera.eye = DVec3::new(0.3, -2.5, 3.0);
    for cull in [phong::Cull::Back, phong::Cull::Front] {
        let mut s = below.clone();
        s.objects[0].options.cull = cull;
        check(&mut gpu, &s, &RenderOptions::default(), &format!("cull {cull:?}"));
    }
    below.objects[0].options.two_sided = true;
    check(&mut gpu, &below, &RenderOptions::default(), "two-sided");
    check(&mut gpu, &base, &RenderOptions { filter: phong::Filter::Nearest, ..Default::default() }, "nearest");
    let mut four = base.clone();
    four.output.samples = 4;
    check(&mut gpu, &four, &RenderOptions::default(), "4 samples");
    for shading in [phong::Shading::Flat, phong::Shading::Gouraud] {
        let options = RenderOptions { shading: Some(shading), ..Default::default() };
        check(&mut gpu, &base, &options, &format!("{shading:?} shading"));
    }
    // trilinear on a plane whose texture repeats 60 times: minified
    let mut far = base.clone();
    let plane = Arc::make_mut(&mut far.objects[0].mesh);
    plane.texcoords.iter_mut().for_each(|t| *t *= 20.0);
    let trilinear = RenderOptions { filter: phong::Filter::Trilinear, ..Default::default() };
    let (mipped, level_0) = (phong::render(&far, &trilinear), phong::render(&far, &RenderOptions::default()));
    let (apart, _) = compare(&mipped.rgb, &level_0.rgb);
    assert!(apart < 40.0, "the plane is minified: trilinear and bilinear differ ({apart:.1} dB)");
    check(&mut gpu, &far, &trilinear, "trilinear");
    // maps minified too, each at its own level of detail: a 32 × 32 map
    // (four times the diffuse texture's size) of fine stripes, the normal
    // map on the plane and a specular map on a plane without a texture
    let stripes = |a: [u8; 3], b: [u8; 3]| {
        let rgba: Vec<u8> = (0..32 * 32)
            .flat_map(|i| if i % 2 == 0 { [a[0], a[1], a[2], 255] } else { [b[0], b[1], b[2], 255] })
            .collect();
        Arc::new(phong::texture::Texture::from_rgba8_top_down(32, 32, &rgba).expect("32 × 32"))
    };
    let mut mapped = far.clone();
    mapped.objects[0].material.specular = Vec3::ONE;
    mapped.objects[0].maps.normal = Some(stripes([220, 128, 200], [40, 128, 200]));
    mapped.objects[0].maps.emissive = Some(stripes([255, 255, 255], [0, 0, 0]));
    mapped.objects[0].material.emissive = Vec3::new(0.3, 0.1, 0.0);
    let mut bare = mapped.objects[0].clone();
    bare.texture = None;
    bare.maps.normal = None;
    bare.maps.specular = Some(stripes([255, 255, 255], [0, 0, 0]));
    bare.world = DMat4::from_translation(DVec3::new(0.0, 0.0, -4.0));
    mapped.objects.push(bare);
    let levels = |s: &Scene| phong::render(s, &trilinear);
    let (mipped, level_0) = (levels(&mapped), phong::render(&mapped, &RenderOptions::default()));
    assert!(compare(&mipped.rgb, &level_0.rgb).0 < 40.0, "the maps are minified");
    check(&mut gpu, &mapped, &trilinear, "trilinear maps");
    far.output.transform.colour = phong::options::ColourSpace::Srgb;
    check(&mut gpu, &far, &trilinear, "trilinear, sRGB");
    mapped.output.transform.colour = phong::options::ColourSpace::Srgb;
    check(&mut gpu, &mapped, &trilinear, "trilinear maps, sRGB");
}

#[test]
fn vertex_colours_and_the_output_transforms_match() {
    let Some(mut gpu) = gpu() else { return };
    let mut ball = sphere();
    let mesh = Arc::make_mut(&mut ball.mesh);
    mesh.colours = mesh.positions.iter().map(|p| (*p + Vec3::ONE) * 0.5).collect();
    ball.options.vertex_colours = true;
    ball.material.diffuse = Vec3::ONE;
    let base = scene(vec![textured_plane(), ball], vec![light(Vec3::new(0.4, 0.7, 0.6), Vec3::ONE)]);
    check(&mut gpu, &base, &RenderOptions::default(), "vertex colours");
    use phong::options::{ColourSpace, ToneMap};
    for (colour, exposure, tone_map) in [
        (ColourSpace::Srgb, 1.0, ToneMap::None),
        (ColourSpace::Srgb, 1.7, ToneMap::Reinhard),
        (ColourSpace::Linear, 2.5, ToneMap::Aces),
    ] {
        let mut s = base.clone();
        s.output.transform = phong::options::OutputTransform { colour, exposure, tone_map };
        check(&mut gpu, &s, &RenderOptions::default(), &format!("{colour:?}, exposure {exposure}, {tone_map:?}"));
    }
    // specular and emissive maps on the plane: stripes of grey and of glow
    let stripes = |a: [u8; 3], b: [u8; 3]| {
        let rgba: Vec<u8> = (0..64)
            .flat_map(|i| if (i / 2) % 2 == 0 { [a[0], a[1], a[2], 255] } else { [b[0], b[1], b[2], 255] })
            .collect();
        Arc::new(phong::texture::Texture::from_rgba8_top_down(8, 8, &rgba).expect("8 × 8"))
    };
    let mut mapped = base.clone();
    let plane = &mut mapped.objects[0];
    plane.material.specular = Vec3::ONE;
    plane.material.emissive = Vec3::new(0.4, 0.3, 0.1);
    plane.maps.specular = Some(stripes([255, 255, 255], [40, 40, 40]));
    plane.maps.emissive = Some(stripes([0, 0, 0], [255, 128, 0]));
    check(&mut gpu, &mapped, &RenderOptions::default(), "specular and emissive maps");
    mapped.output.transform.colour = ColourSpace::Srgb;
    check(&mut gpu, &mapped, &RenderOptions::default(), "specular and emissive maps, sRGB");
    // a normal map of tilted stripes on the plane
    let mut bumpy = base.clone();
    bumpy.objects[0].maps.normal = Some(stripes([200, 128, 230], [70, 150, 230]));
    let (flat_plane, bumped) =
        (phong::render(&base, &RenderOptions::default()), phong::render(&bumpy, &RenderOptions::default()));
    assert!(compare(&flat_plane.rgb, &bumped.rgb).0 < 40.0, "the normal map shows");
    check(&mut gpu, &bumpy, &RenderOptions::default(), "normal map");
    // an alpha mask: the plane's dark stripes discarded, with 1 and 4 samples
    let mut cut = base.clone();
    let alpha = stripes([255, 255, 255], [0, 0, 0]);
    cut.objects[0].maps.alpha =
        Some(Arc::new(phong::texture::AlphaMask { cutoff: 0.5, factor: 1.0, alpha: Some(alpha) }));
    assert!(compare(&flat_plane.rgb, &phong::render(&cut, &RenderOptions::default()).rgb).0 < 40.0, "the mask cuts");
    check(&mut gpu, &cut, &RenderOptions::default(), "alpha mask");
    cut.output.samples = 4;
    check(&mut gpu, &cut, &RenderOptions::default(), "alpha mask, 4 samples");
}

#[test]
fn a_transparent_background_has_the_cpus_alpha() {
    let Some(mut gpu) = gpu() else { return };
    let mut s = scene(vec![sphere()], vec![light(Vec3::new(0.4, 0.7, 0.6), Vec3::ONE)]);
    for samples in [1, 4] {
        s.output.samples = samples;
        let cpu = phong::Renderer::default().render_rgba(&s, &RenderOptions::default());
        let on_gpu = gpu.render_rgba(&s, &RenderOptions::default()).expect("a frame");
        let alpha = |rgba: &[u8]| rgba.chunks(4).map(|p| p[3]).collect::<Vec<u8>>();
        let (a, b) = (alpha(&cpu), alpha(&on_gpu));
        let partly = a.iter().filter(|&&x| x != 0 && x != 255).count();
        let differ = a.iter().zip(&b).filter(|(x, y)| x != y).count();
        let rgb = |rgba: &[u8]| rgba.chunks(4).flat_map(|p| [p[0], p[1], p[2]]).collect::<Vec<u8>>();
        let (psnr, close) = compare(&rgb(&cpu), &rgb(&on_gpu));
        eprintln!(
            "transparent, {samples} samples: {differ} alpha values differ ({partly} partly covered), {psnr:.1} dB"
        );
        // the edges' coverage is the rasterization rule's: one pixel in a thousand may differ
        assert!(differ * 1000 <= a.len() && (samples == 1 || partly > 100), "{differ} of {} differ", a.len());
        assert!(psnr >= 50.0 && close >= 0.995, "{psnr:.1} dB, {:.3} % within 2", close * 100.0);
    }
}

#[test]
fn shadows_of_every_light_kind_hard_and_pcf_match() {
    let Some(mut gpu) = gpu() else { return };
    use phong::lighting::ShadowMode;
    let spot = Light::spot(
        Vec3::new(-1.0, 2.5, 1.0),
        Vec3::new(0.4, -1.0, -0.4),
        20.0,
        35.0,
        Vec3::new(1.0, 0.0, 0.02),
        Vec3::new(0.9, 0.8, 0.6),
        Vec3::ONE,
        Vec3::ZERO,
    )
    .expect("a spot");
    let point = Light::point(Vec3::new(1.0, 1.6, 0.8), Vec3::new(1.0, 0.1, 0.05), Vec3::ONE, Vec3::ONE, Vec3::ZERO);
    for (what, lights) in [
        ("directional", vec![light(Vec3::new(0.4, 0.9, 0.3), Vec3::ONE)]),
        ("spot", vec![spot]),
        ("point (a cube of six faces)", vec![point]),
        ("two lights", vec![light(Vec3::new(-0.5, 0.8, 0.2), Vec3::splat(0.6)), spot]),
    ] {
        let mut s = scene(vec![textured_plane(), sphere()], lights);
        let unshadowed = phong::render(&s, &RenderOptions::default());
        for mode in [ShadowMode::Hard, ShadowMode::Pcf] {
            s.lights.iter_mut().for_each(|l| l.shadow.mode = mode);
            let shadowed = phong::render(&s, &RenderOptions::default());
            assert!(compare(&unshadowed.rgb, &shadowed.rgb).0 < 40.0, "{what}: the shadow shows");
            check(&mut gpu, &s, &RenderOptions::default(), &format!("{what}, {mode:?} shadows"));
        }
        let gouraud = RenderOptions { shading: Some(phong::Shading::Gouraud), ..Default::default() };
        check(&mut gpu, &s, &gouraud, &format!("{what}, PCF shadows, Gouraud"));
        // the camera moves: the maps are kept; the sphere moves: drawn anew
        let drawn = gpu.shadow_map_frames();
        s.camera.eye = DVec3::new(-1.0, 1.5, 3.0);
        check(&mut gpu, &s, &RenderOptions::default(), &format!("{what}, the camera moved"));
        assert_eq!(gpu.shadow_map_frames(), drawn, "{what}: the maps are kept while only the camera moves");
        s.objects[1].world = DMat4::from_translation(DVec3::new(0.4, 0.2, 0.0));
        check(&mut gpu, &s, &RenderOptions::default(), &format!("{what}, the sphere moved"));
        assert_eq!(gpu.shadow_map_frames(), drawn + 1, "{what}: a caster moved");
    }
}

#[test]
fn what_the_adapter_cannot_draw_is_refused_by_name() {
    let Some(mut gpu) = gpu() else { return };
    let mut s = scene(vec![sphere()], vec![light(Vec3::Y, Vec3::ONE)]);
    // as GL: the fewest samples the adapter has of at least those asked
    let n = gpu.samples_for(2).expect("2 samples or more");
    assert!(n >= 2 && gpu.samples_for(1) == Some(1));
    let frame = |gpu: &mut Gpu, s: &mut Scene, samples| {
        s.output.samples = samples;
        gpu.render(s, &RenderOptions::default()).expect("a frame")
    };
    assert!(frame(&mut gpu, &mut s, 2) == frame(&mut gpu, &mut s, n), "2 samples draw as {n}");
    s.output.samples = 64;
    let e = gpu.render(&s, &RenderOptions::default()).expect_err("64 samples");
    assert!(e.to_string().starts_with("samples = 64 on this adapter (it draws [1"), "{e}");
    s.output.samples = 1;
    s.lights[0].shadow.mode = phong::lighting::ShadowMode::Hard;
    s.lights[0].shadow.resolution = 1 << 20;
    let e = gpu.render(&s, &RenderOptions::default()).expect_err("too large a map");
    assert!(e.to_string().starts_with("light 0: shadow resolution 1048576 on this adapter (its textures are at most "));
    assert!(e
        .to_string()
        .ends_with(") is not supported by --backend gpu yet: expected the chapter's model (use --backend cpu)"));
    // a texture wider than any adapter's textures
    s.lights[0].shadow.mode = phong::lighting::ShadowMode::None;
    let mut plane = textured_plane();
    let wide = vec![200u8; 65536 * 4];
    plane.texture = Some(Arc::new(phong::texture::Texture::from_rgba8_top_down(65536, 1, &wide).expect("65536 × 1")));
    s.objects.push(plane);
    let e = gpu.render(&s, &RenderOptions::default()).expect_err("too wide a texture");
    assert!(e.to_string().starts_with("object 1: a 65536×1 texture on this adapter (its textures are at most "), "{e}");
}

#[test]
fn shininess_0_is_gls_step_on_both() {
    // lit from the side: r·v ≤ 0 over much of the sphere, where
    // max(r·v, 0)⁰ = pow(0, 0) is 0 on llvmpipe's GL, and 1 elsewhere
    let Some(mut gpu) = gpu() else { return };
    let mut s = scene(vec![sphere(), textured_plane()], vec![light(Vec3::new(1.0, 0.2, -0.5), Vec3::ONE)]);
    s.objects.iter_mut().for_each(|o| o.material.shininess = 0.0);
    check(&mut gpu, &s, &RenderOptions::default(), "shininess 0");
    // both sides of the step are in the image: pixels with the specular
    // and pixels without
    let all = phong::render(&s, &RenderOptions::default());
    let terms = Terms { specular: false, ..Terms::ALL };
    let no_specular = phong::render(&s, &RenderOptions { terms, ..Default::default() });
    let lit = all.rgb.chunks(3).zip(no_specular.rgb.chunks(3)).filter(|(a, b)| a != b).count();
    let background = &all.rgb[..3]; // the top-left corner
    let covered = all.rgb.chunks(3).filter(|p| p != &background).count();
    assert!(lit > 2000 && covered - lit > 2000, "{lit} of {covered} covered pixels with the specular");
}

#[test]
fn normals_without_direction_light_nothing_on_both() {
    // a zero, a NaN and an infinite vertex normal on textured planes (GL:
    // NaN over each such vertex's triangles, ambient and emissive only;
    // the plane's other triangle lit), a sphere squashed flat by a singular
    // world matrix (no normal matrix: every normal without direction), and
    // a lit sphere
    let Some(mut gpu) = gpu() else { return };
    let poisoned = |vertex: usize, normal: Vec3, at: DVec3| {
        let mut plane = textured_plane();
        let mut mesh = (*plane.mesh).clone();
        mesh.normals[vertex] = normal;
        plane.mesh = Arc::new(mesh);
        plane.world = DMat4::from_translation(at);
        plane
    };
    let mut squashed = sphere();
    squashed.world = DMat4::from_translation(DVec3::new(-1.5, 0.0, 0.0)) * DMat4::from_scale(DVec3::new(1.0, 0.0, 1.0));
    let objects = vec![
        poisoned(1, Vec3::ZERO, DVec3::ZERO),
        poisoned(3, Vec3::NAN, DVec3::new(0.0, 0.5, -3.0)),
        poisoned(1, Vec3::new(f32::INFINITY, 1.0, 0.0), DVec3::new(0.0, 1.0, -6.0)),
        squashed,
        sphere(),
    ];
    let mut s = scene(objects, vec![light(Vec3::new(0.3, 1.0, 0.4), Vec3::ONE)]);
    s.objects.iter_mut().for_each(|o| o.material.emissive = Vec3::new(0.0, 0.0, 0.2));
    for shading in [phong::Shading::Phong, phong::Shading::Gouraud, phong::Shading::Flat] {
        let options = RenderOptions { shading: Some(shading), ..Default::default() };
        check(&mut gpu, &s, &options, &format!("normals without direction, {shading:?}"));
    }
    s.output.samples = 4;
    check(&mut gpu, &s, &RenderOptions::default(), "normals without direction, 4 samples");
}

#[test]
fn an_error_wgpu_reports_is_one_line_and_the_next_frame_draws_again() {
    let Some(mut gpu) = gpu() else { return };
    let s = scene(vec![sphere()], vec![light(Vec3::Y, Vec3::ONE)]);
    let before = gpu.render(&s, &RenderOptions::default()).expect("a frame");
    gpu.provoke_device_error();
    let e = gpu.render(&s, &RenderOptions::default()).expect_err("the frame wgpu refused");
    assert!(matches!(e, phong_gpu::GpuError::Device(_)), "{e:?}");
    let line = e.to_string();
    assert!(line.starts_with("the GPU refused the frame: ") && !line.contains('\n'), "{line}");
    let after = gpu.render(&s, &RenderOptions::default()).expect("the frame after");
    assert!(before.rgb == after.rgb, "the frame after the error draws the same image");
}

#[test]
fn the_extensions_together_match_in_every_combination() {
    let Some(mut gpu) = gpu() else { return };
    use phong::lighting::{ShadowMode, SpecularModel};
    let point = Light::point(Vec3::new(1.0, 1.8, 1.2), Vec3::new(1.0, 0.1, 0.05), Vec3::ONE, Vec3::ONE, Vec3::ZERO);
    let spot = Light::spot(
        Vec3::new(-1.0, 2.5, 1.0),
        Vec3::new(0.4, -1.0, -0.4),
        20.0,
        35.0,
        Vec3::new(1.0, 0.0, 0.02),
        Vec3::new(0.9, 0.8, 0.6),
        Vec3::ONE,
        Vec3::ZERO,
    )
    .expect("a spot");
    let directional = light(Vec3::new(0.4, 0.9, 0.3), Vec3::splat(0.8));
    let light_sets = [vec![directional], vec![point], vec![spot], vec![directional, point]];
    let mut n = 0;
    for (l, lights) in light_sets.iter().enumerate() {
        for shading in [phong::Shading::Phong, phong::Shading::Gouraud, phong::Shading::Flat] {
            for extra in ["none", "blinn and the gate", "two-sided"] {
                for shadow in [ShadowMode::None, ShadowMode::Pcf] {
                    let mut s = scene(vec![textured_plane(), sphere()], lights.clone());
                    s.output = Output::new(160, 120, Vec3::splat(0.1));
                    s.output.samples = if n % 2 == 0 { 1 } else { 4 };
                    s.lights.iter_mut().for_each(|l| l.shadow.mode = shadow);
                    for o in &mut s.objects {
                        match extra {
                            "blinn and the gate" => {
                                o.material.specular_model = SpecularModel::BlinnPhong;
                                o.material.gate_specular = true;
                            }
                            "two-sided" => o.options.two_sided = true,
                            _ => {}
                        }
                    }
                    let options = RenderOptions { shading: Some(shading), ..Default::default() };
                    let what = format!("lights {l}, {shading:?}, {extra}, {shadow:?}, {} samples", s.output.samples);
                    check(&mut gpu, &s, &options, &what);
                    n += 1;
                }
            }
        }
    }
    assert_eq!(n, 72);
}

#[test]
fn blended_surfaces_match_in_either_order_with_a_transparent_background() {
    let Some(mut gpu) = gpu() else { return };
    // a glass sphere in front of the textured plane, another behind it
    let glass = |x: f64, z: f64, a: f32, tint: Vec3| {
        let mut o = sphere();
        o.world = DMat4::from_translation(DVec3::new(x, 0.0, z)) * DMat4::from_scale(DVec3::splat(0.7));
        o.material.diffuse = tint;
        o.maps.opacity = Some(Arc::new(phong::texture::Opacity { factor: a, alpha: None }));
        o
    };
    let (front, back) =
        (glass(0.3, 0.8, 0.5, Vec3::new(0.2, 0.5, 0.9)), glass(-0.5, -0.6, 0.25, Vec3::new(0.9, 0.6, 0.1)));
    let lights = vec![light(Vec3::new(0.4, 0.7, 0.6), Vec3::ONE)];
    for objects in [vec![front.clone(), textured_plane(), back.clone()], vec![back, textured_plane(), front]] {
        let mut s = scene(objects, lights.clone());
        check(&mut gpu, &s, &RenderOptions::default(), "blended spheres");
        s.output.samples = 4;
        let cpu = phong::Renderer::default().render_rgba(&s, &RenderOptions::default());
        let on_gpu = gpu.render_rgba(&s, &RenderOptions::default()).expect("a frame");
        let alpha = |rgba: &[u8]| rgba.chunks(4).map(|p| p[3]).collect::<Vec<u8>>();
        let (a, b) = (alpha(&cpu), alpha(&on_gpu));
        let far = a.iter().zip(&b).filter(|(x, y)| x.abs_diff(**y) > 2).count();
        // (the CPU blends multisampled frames at the pixels' centres: edges differ)
        assert!(far * 100 <= a.len(), "{far} of {} alpha values differ by more than 2", a.len());
    }
}
