//! Shadow maps against an f64 ray caster: a cube over a floor under a
//! directional, a spot and a point light. Each floor pixel is classified
//! lit or shadowed by casting the pixel's ray to the floor and from there a
//! ray to the light; a lit pixel must be the formula's colour, a shadowed
//! one the ambient term alone, within 3/255, leaving out pixels within 3
//! pixels of a shadow edge or of the cube.

mod common;

use common::{camera, pixel_ray, ray_triangle};
use glam::{DVec3, Vec2, Vec3};
use phong::lighting::{Shadow, ShadowMode};
use phong::pipeline::shadow::Blocks;
use phong::{Light, Material, Mesh, Renderer, Terms};

const W: u32 = 320;
const H: u32 = 240;

/// A box from `lo` to `hi`, a normal per face.
fn cuboid(lo: Vec3, hi: Vec3) -> Mesh {
    let mut m = Mesh::default();
    for axis in 0..3 {
        for side in [-1.0f32, 1.0] {
            let mut n = Vec3::ZERO;
            n[axis] = side;
            let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
            let base = m.positions.len() as u32;
            for (a, b) in [(0, 0), (1, 0), (1, 1), (0, 1)] {
                let mut p = Vec3::ZERO;
                p[axis] = if side > 0.0 { hi[axis] } else { lo[axis] };
                p[u] = if a == 0 { lo[u] } else { hi[u] };
                p[v] = if b == 0 { lo[v] } else { hi[v] };
                m.positions.push(p);
                m.normals.push(n);
            }
            let (t0, t1) = if side > 0.0 { ([0, 1, 2], [0, 2, 3]) } else { ([0, 2, 1], [0, 3, 2]) };
            m.triangles.push(t0.map(|i| base + i));
            m.triangles.push(t1.map(|i| base + i));
        }
    }
    m
}

/// The floor: y = 0, from −4 to 4 in x and z, facing +y.
fn floor() -> Mesh {
    Mesh {
        positions: vec![
            Vec3::new(-4.0, 0.0, -4.0),
            Vec3::new(-4.0, 0.0, 4.0),
            Vec3::new(4.0, 0.0, 4.0),
            Vec3::new(4.0, 0.0, -4.0),
        ],
        normals: vec![Vec3::Y; 4],
        texcoords: vec![Vec2::ZERO; 4],
        triangles: vec![[0, 1, 2], [0, 2, 3]],
        colours: Vec::new(),
    }
}

fn floor_material() -> Material {
    Material {
        diffuse: Vec3::new(0.8, 0.75, 0.7),
        specular: Vec3::splat(0.3),
        ambient: Vec3::splat(0.3),
        shininess: 16.0,
        ..Material::default()
    }
}

fn lights(mode: ShadowMode) -> [(&'static str, Light); 3] {
    let shadow = Shadow::new(mode);
    let directional = Light {
        shadow,
        ..Light::directional(Vec3::new(0.4, 1.0, 0.3), Vec3::ONE, Vec3::ONE, Vec3::splat(0.2)).unwrap()
    };
    let at = Vec3::new(0.8, 5.0, 0.6);
    let spot =
        Light { shadow, ..Light::spot(at, -at, 25.0, 35.0, Vec3::X, Vec3::ONE, Vec3::ONE, Vec3::splat(0.2)).unwrap() };
    let point =
        Light { shadow, ..Light::point(Vec3::new(0.6, 3.5, 0.4), Vec3::X, Vec3::ONE, Vec3::ONE, Vec3::splat(0.2)) };
    [("directional", directional), ("spot", spot), ("point", point)]
}

fn cube() -> Mesh {
    cuboid(Vec3::new(-0.5, 1.0, -0.5), Vec3::new(0.5, 2.0, 0.5))
}

fn scene(light: Light) -> phong::Scene {
    let cam = camera(DVec3::new(0.0, 7.0, 6.0), DVec3::ZERO, 45.0, 1.0, 30.0);
    let cube = common::object(cube(), Material::default());
    let floor = common::object(floor(), floor_material());
    common::scene(W, H, cam, vec![cube, floor], vec![light])
}

/// The nearest hit of the ray among `mesh`'s triangles: distance, and the
/// hit triangle's index and barycentrics (of its second and third corner).
fn hit_at(mesh: &Mesh, o: DVec3, d: DVec3) -> Option<(f64, usize, f64, f64)> {
    mesh.triangles
        .iter()
        .enumerate()
        .filter_map(|(k, t)| {
            let [a, b, c] = t.map(|i| mesh.positions[i as usize].as_dvec3());
            ray_triangle(o, d, a, b, c).filter(|h| h.0 > 1e-9).map(|(t, u, v)| (t, k, u, v))
        })
        .reduce(|a, b| if b.0 < a.0 { b } else { a })
}

fn hit(mesh: &Mesh, o: DVec3, d: DVec3) -> Option<f64> {
    hit_at(mesh, o, d).map(|h| h.0)
}

/// The chapter's v at a point of `mesh`'s triangle `k` (barycentrics u, v):
/// normalize(eye − corner) at the corners, interpolated (perspective-
/// correctly: linearly in world space), normalised.
fn chapter_v(mesh: &Mesh, k: usize, (u, v): (f64, f64), eye: DVec3) -> Vec3 {
    let [a, b, c] = mesh.triangles[k].map(|i| (eye - mesh.positions[i as usize].as_dvec3()).normalize());
    (a * (1.0 - u - v) + b * u + c * v).normalize().as_vec3()
}

#[derive(Clone, Copy, PartialEq, Debug)]
enum Class {
    Other,
    Lit(Vec3),
    Shadowed(Vec3),
}

/// Each pixel's class and the colour the formula gives it, by ray casting
/// in f64.
fn classify(scene: &phong::Scene, light: &Light) -> Vec<Class> {
    let (cube, floor) = (cube(), floor());
    let mut out = Vec::new();
    for y in 0..H {
        for x in 0..W {
            let (o, d) = pixel_ray(&scene.camera, W, H, x, y);
            let on_floor = hit_at(&floor, o, d);
            let on_cube = hit(&cube, o, d);
            let (t, k, uv) = match (on_floor, on_cube) {
                (Some(f), Some(c)) if c <= f.0 => {
                    out.push(Class::Other);
                    continue;
                }
                (Some(f), _) => (f.0, f.1, (f.2, f.3)),
                (None, _) => {
                    out.push(Class::Other);
                    continue;
                }
            };
            let p = o + d * t;
            let (to_light, reach) = match light.kind {
                phong::lighting::LightKind::Directional => (light.direction.as_dvec3(), f64::INFINITY),
                _ => {
                    let v = light.position.as_dvec3() - p;
                    (v.normalize(), v.length())
                }
            };
            let blocked = hit(&cube, p, to_light).is_some_and(|t| t < reach);
            let (n, v) = (Vec3::Y, chapter_v(&floor, k, uv, scene.camera.eye));
            let m = floor_material();
            let lit = phong::lighting::phong_one(n, v, p.as_vec3(), m.diffuse, &m, &[*light], Terms::ALL);
            let ambient = light.ambient * m.ambient;
            out.push(if blocked { Class::Shadowed(ambient) } else { Class::Lit(lit) });
        }
    }
    out
}

/// Whether some pixel within `r` of (x, y) has another kind of class.
fn near_an_edge(classes: &[Class], x: u32, y: u32, r: i64) -> bool {
    let kind = |c: &Class| std::mem::discriminant(c);
    let me = kind(&classes[(y * W + x) as usize]);
    for dy in -r..=r {
        for dx in -r..=r {
            let (xx, yy) = (x as i64 + dx, y as i64 + dy);
            if xx < 0 || yy < 0 || xx >= W as i64 || yy >= H as i64 {
                continue;
            }
            if kind(&classes[(yy as u32 * W + xx as u32) as usize]) != me {
                return true;
            }
        }
    }
    false
}

fn rgb8(c: Vec3) -> [i32; 3] {
    let q = |v: f32| (v.clamp(0.0, 1.0) * 255.0).round() as i32;
    [q(c.x), q(c.y), q(c.z)]
}

/// (pixels compared, of them shadowed, pixels that disagree).
fn compare(mode: ShadowMode, light: &Light) -> (usize, usize, usize) {
    let scene = scene(*light);
    let fb = Renderer::default().render(&scene, &phong::RenderOptions::default());
    let classes = classify(&scene, light);
    let (mut compared, mut shadowed, mut wrong) = (0, 0, 0);
    for y in 0..H {
        for x in 0..W {
            let class = classes[(y * W + x) as usize];
            let want = match class {
                Class::Other => continue,
                Class::Lit(c) => c,
                Class::Shadowed(c) => c,
            };
            if near_an_edge(&classes, x, y, 3) {
                continue;
            }
            compared += 1;
            shadowed += matches!(class, Class::Shadowed(_)) as usize;
            let got = fb.pixel(x, y).map(|c| c as i32);
            let want = rgb8(want);
            if (0..3).any(|i| (got[i] - want[i]).abs() > 3) {
                wrong += 1;
                if wrong <= 5 {
                    eprintln!("{mode:?} {:?} ({x}, {y}): got {got:?}, want {want:?} ({class:?})", light.kind);
                }
            }
        }
    }
    (compared, shadowed, wrong)
}

#[test]
fn hard_shadows_fall_where_an_f64_ray_cast_finds_the_cube() {
    for (name, light) in lights(ShadowMode::Hard) {
        let (compared, shadowed, wrong) = compare(ShadowMode::Hard, &light);
        eprintln!("{name}: {compared} floor pixels, {shadowed} in shadow, {wrong} disagree");
        assert!(shadowed > 300, "{name}: the shadow is on the floor ({shadowed} pixels)");
        assert!(wrong * 1000 <= compared * 2, "{name}: {wrong} of {compared} floor pixels disagree (> 0.2 %)");
    }
}

#[test]
fn pcf_away_from_the_edge_is_the_hard_shadow() {
    for (name, light) in lights(ShadowMode::Pcf) {
        let (compared, shadowed, wrong) = compare(ShadowMode::Pcf, &light);
        eprintln!("{name}: {compared} floor pixels, {shadowed} in shadow, {wrong} disagree");
        assert!(wrong * 1000 <= compared * 2, "{name}: {wrong} of {compared} floor pixels disagree (> 0.2 %)");
    }
}

/// A plane facing the light with nothing above it has no shadowed pixel
/// (no acne), from overhead to a grazing 80°.
#[test]
fn a_lone_plane_has_no_acne() {
    for deg in [0.0f32, 30.0, 60.0, 80.0] {
        for mode in [ShadowMode::Hard, ShadowMode::Pcf] {
            let dir = Vec3::new(deg.to_radians().sin(), deg.to_radians().cos(), 0.0);
            let light = Light {
                shadow: Shadow::new(mode),
                ..Light::directional(dir, Vec3::ONE, Vec3::ZERO, Vec3::ZERO).unwrap()
            };
            let cam = camera(DVec3::new(0.0, 6.0, 6.0), DVec3::ZERO, 45.0, 1.0, 30.0);
            let m = Material { specular: Vec3::ZERO, ambient: Vec3::ZERO, ..Material::default() };
            let plane = common::object(floor(), m);
            let s = common::scene(W, H, cam, vec![plane], vec![light]);
            let without = Light { shadow: Shadow::default(), ..light };
            let plain = common::scene(W, H, cam, s.objects.clone(), vec![without]);
            let a = Renderer::default().render(&s, &phong::RenderOptions::default());
            let b = Renderer::default().render(&plain, &phong::RenderOptions::default());
            assert!(a.rgb == b.rgb, "{mode:?} at {deg}°: the plane shadows itself");
        }
    }
}

/// Along a line on the floor from the middle of the cube's shadow out into
/// the light, PCF's share lit rises from 0 to 1 and never falls; hard
/// shadows jump once.
#[test]
fn pcf_softens_the_edge_monotonically() {
    for mode in [ShadowMode::Pcf, ShadowMode::Hard] {
        let light = lights(mode)[0].1;
        let scene = scene(light);
        let mut r = Renderer::default();
        r.render(&scene, &phong::RenderOptions::default());
        let maps = r.shadow_maps().expect("maps for a shadowing light");
        let map = maps.map(0).expect("slot 0");
        let mut last = -1.0f32;
        let mut between = 0;
        let steps = 2000;
        for i in 0..=steps {
            // the shadow's middle is near (−0.6, 0, −0.45); the light at x ≈ 1
            let x = -0.6 + 1.6 * i as f32 / steps as f32;
            let lit = map.lookup(&light, Vec3::new(x, 0.0, -0.45), Vec3::Y).lit;
            assert!(lit >= last, "{mode:?}: the share lit falls from {last} to {lit} at x = {x}");
            between += (lit > 0.0 && lit < 1.0) as usize;
            last = lit;
            if i == 0 {
                assert_eq!(lit, 0.0, "{mode:?}: the middle of the shadow");
            }
        }
        assert_eq!(last, 1.0, "{mode:?}: out in the light");
        match mode {
            ShadowMode::Pcf => assert!(between > 2, "PCF: a soft edge ({between} samples between 0 and 1)"),
            _ => assert_eq!(between, 0, "hard: no samples between 0 and 1"),
        }
    }
}

/// The shadow map is kept while only the camera moves, and made anew when
/// a light changes.
#[test]
fn the_maps_are_kept_while_only_the_camera_moves() {
    let light = lights(ShadowMode::Hard)[0].1;
    let mut scene = scene(light);
    let mut r = Renderer::default();
    r.render(&scene, &phong::RenderOptions::default());
    let first = r.shadow_maps().unwrap().map(0).unwrap().faces[0].linear.as_ptr();
    scene.camera.eye = DVec3::new(3.0, 5.0, 5.0);
    r.render(&scene, &phong::RenderOptions::default());
    assert_eq!(r.shadow_maps().unwrap().map(0).unwrap().faces[0].linear.as_ptr(), first, "kept");
    scene.lights[0].direction = Vec3::new(-0.4, 1.0, 0.3).normalize();
    r.render(&scene, &phong::RenderOptions::default());
    let again = &r.shadow_maps().unwrap().map(0).unwrap().faces[0];
    let fresh = {
        let mut f = Renderer::default();
        f.render(&scene, &phong::RenderOptions::default());
        f.shadow_maps().unwrap().map(0).unwrap().faces[0].linear.clone()
    };
    assert!(again.linear == fresh, "made anew for the new light");
}

/// A caster with an alpha mask draws its map through the depth pass's
/// varyings (the mask reads the texture coordinates), one without through
/// its coverage alone: a mask that keeps every fragment gives the same map
/// and frame, byte for byte, as no mask; one that keeps none, no shadow.
#[test]
fn the_depth_pass_with_and_without_an_alpha_test_draws_the_same_map() {
    let options = phong::RenderOptions::default();
    // (and a tile beside the cube that faces away from the lights: drawn
    // into the maps as a back face)
    let mut slab = floor();
    slab.positions.iter_mut().for_each(|p| *p = Vec3::new(1.8 + p.x * 0.1, 1.5, p.z * 0.1));
    slab.normals.fill(-Vec3::Y);
    slab.triangles = vec![[0, 2, 1], [0, 3, 2]];
    for (name, light) in lights(ShadowMode::Pcf) {
        let mut plain = scene(light);
        plain.objects.push(common::object(slab.clone(), Material::default()));
        let masked = |factor: f32| {
            let mut s = plain.clone();
            s.objects[0].maps.alpha =
                Some(std::sync::Arc::new(phong::texture::AlphaMask { cutoff: 0.5, factor, alpha: None }));
            s
        };
        let render = |s: &phong::Scene| {
            let mut r = Renderer::default();
            let frame = r.render(s, &options);
            let map = r.shadow_maps().unwrap().map(0).unwrap();
            let faces: Vec<Vec<f32>> = map.faces.iter().map(|f| f.linear.clone()).collect();
            (frame.rgb, faces)
        };
        let (frame, maps) = render(&plain);
        assert!(maps.iter().flatten().any(|d| d.is_finite()), "{name}: the cube casts a shadow");
        let (kept_frame, kept_maps) = render(&masked(1.0));
        assert!(kept_maps == maps, "{name}: a mask that keeps all, the map");
        assert!(kept_frame == frame, "{name}: a mask that keeps all, the frame");
        // one that keeps none: the cube's depths gone, the floor's left
        let (_, none) = render(&masked(0.25));
        let pairs = || maps.iter().flatten().zip(none.iter().flatten());
        assert!(pairs().all(|(d, e)| e >= d), "{name}: a mask that keeps none draws nothing nearer");
        assert!(pairs().any(|(d, e)| e > d), "{name}: a mask that keeps none leaves the cube out");
    }
}

/// `explain` reports each light's shadow test, and its sum is the pixel
/// rendered, shadowed or not, on every path (hard and PCF, each light kind).
#[test]
fn explain_reports_the_shadow_test_and_gives_the_rendered_pixel() {
    for mode in [ShadowMode::Hard, ShadowMode::Pcf] {
        for (name, light) in lights(mode) {
            let scene = scene(light);
            let fb = Renderer::default().render(&scene, &phong::RenderOptions::default());
            let pixels: Vec<(u32, u32)> =
                (0..H).step_by(5).flat_map(|y| (0..W).step_by(5).map(move |x| (x, y))).collect();
            let explained = phong::explain::explain(&scene, &phong::RenderOptions::default(), &pixels).unwrap();
            let (mut dark, mut lit) = (0, 0);
            for e in &explained {
                assert_eq!(e.rgb8, fb.pixel(e.x, e.y), "{name} {mode:?} ({}, {})", e.x, e.y);
                let Some(f) = &e.fragment else { continue };
                assert_eq!(f.computed_rgb8, e.rgb8, "{name} {mode:?} ({}, {}): explained", e.x, e.y);
                let s = f.lights[0].shadow.expect("the light's shadow test");
                assert_eq!(s.samples, if mode == ShadowMode::Pcf { 9 } else { 1 });
                assert_eq!(s.lit, s.lit_samples as f32 / s.samples as f32);
                dark += (s.lit == 0.0) as usize;
                lit += (s.lit == 1.0) as usize;
            }
            assert!(dark > 10 && lit > 100, "{name} {mode:?}: {dark} pixels in shadow, {lit} lit");
        }
    }
}

/// Maps redrawn into the buffers of the last frame's (as when a light
/// moves: only the tiles drawn now or before are written) are the maps a
/// fresh renderer makes, and so is the frame: for each kind of light, as
/// it moves so that the casters' footprint on the map changes.
#[test]
fn maps_redrawn_into_former_buffers_are_fresh_maps() {
    let options = phong::RenderOptions::default();
    for (name, mut light) in lights(ShadowMode::Pcf) {
        light.shadow.resolution = 300; // 5 × 5 tiles, the last ones part-empty
        let mut scene = scene(light);
        let mut kept = Renderer::default();
        let moves = [Vec3::new(0.4, 1.0, 0.3), Vec3::new(3.0, 0.4, 0.2), Vec3::new(-0.2, 1.0, -3.0), Vec3::Y];
        for (step, d) in moves.into_iter().enumerate() {
            let d = d.normalize();
            match name {
                "directional" => scene.lights[0].direction = d,
                _ => {
                    scene.lights[0].position = d * 5.0;
                    scene.lights[0].direction = -d;
                }
            }
            let frame = kept.render(&scene, &options);
            let mut fresh = Renderer::default();
            let want = fresh.render(&scene, &options);
            assert!(frame.rgb == want.rgb, "{name}, move {step}: the frame");
            let (a, b) = (kept.shadow_maps().unwrap().map(0).unwrap(), fresh.shadow_maps().unwrap().map(0).unwrap());
            assert_eq!(a.faces.len(), b.faces.len());
            for (k, (a, b)) in a.faces.iter().zip(&b.faces).enumerate() {
                assert!(a.linear == b.linear, "{name}, move {step}, face {k}: linear depths");
                assert!(
                    a.blocks.least == b.blocks.least && a.blocks.greatest == b.blocks.greatest,
                    "{name}, {step}, {k}"
                );
                assert!(a.blocks.texels == b.blocks.texels, "{name}, move {step}, face {k}: texels");
                assert_eq!(a.drawn, b.drawn, "{name}, move {step}, face {k}: tiles drawn");
                // (and both are the blocks of their depths: made band by
                // band, the rows at the bands' seams after)
                assert_blocks_of_depths(a, 300, &format!("{name}, move {step}, face {k}"));
            }
            // (some tiles drawn, some not: the case this holds)
            if step == 1 {
                assert!(a.faces.iter().any(|f| f.drawn.contains(&false) && f.drawn.contains(&true)), "{name}");
            }
        }
    }
}

/// The blocks' least and greatest are those of their texels and the texels
/// around them, bit for bit, found here in plain loops over the map's depths.
fn assert_blocks_of_depths(face: &phong::pipeline::shadow::Face, size: usize, what: &str) {
    let (b, stride) = (&face.blocks, size + 2);
    for by in 0..b.across {
        for bx in 0..b.across {
            let (mut lo, mut hi) = (f32::INFINITY, f32::NEG_INFINITY);
            for row in by * Blocks::SIDE..(by * Blocks::SIDE + Blocks::SIDE + 2).min(stride) {
                for col in bx * Blocks::SIDE..(bx * Blocks::SIDE + Blocks::SIDE + 2).min(stride) {
                    (lo, hi) = (lo.min(face.linear[row * stride + col]), hi.max(face.linear[row * stride + col]));
                }
            }
            let k = by * b.across + bx;
            assert!(b.least[k] == lo && b.greatest[k] == hi, "{what}: block ({bx}, {by})");
        }
    }
}

/// Each texel's bound is at most the least depth PCF reads around it (so
/// "at most the bound" means all nine pass), and above its block's least
/// somewhere (so it settles more than the block does), and most texels'
/// bounds are near that least (within a few steps, where the block's
/// range allows): on each kind of light's map, at a size that is not a
/// multiple of the blocks'.
#[test]
fn texel_bounds_are_lower_bounds_of_pcf_neighbourhoods() {
    for (name, mut light) in lights(ShadowMode::Pcf) {
        light.shadow.resolution = 301;
        let scene = scene(light);
        let mut r = Renderer::default();
        r.render(&scene, &phong::RenderOptions::default());
        let map = r.shadow_maps().unwrap().map(0).unwrap();
        let (size, stride) = (map.size as usize, map.size as usize + 2);
        for (k, face) in map.faces.iter().enumerate() {
            let b = &face.blocks;
            assert_eq!(b.texels.len(), b.across * b.across * Blocks::TEXELS + 3, "{name}, face {k}");
            let (mut above, mut near, mut finite) = (0, 0, 0);
            for v in 0..size {
                for u in 0..size {
                    let block = (v / Blocks::SIDE) * b.across + u / Blocks::SIDE;
                    let q = b.texels[Blocks::texel_index(b.across, u, v)];
                    let bound = Blocks::bound(b.least[block], q, b.step);
                    let k9 = (v + 1) * stride + u + 1;
                    let least9 = [k9 - stride, k9, k9 + stride]
                        .iter()
                        .flat_map(|&row| &face.linear[row - 1..=row + 1])
                        .fold(f32::INFINITY, |a, &d| a.min(d));
                    assert!(bound <= least9, "{name}, face {k}, texel ({u}, {v}): {bound} > {least9}");
                    above += (bound > b.least[block]) as usize;
                    // (q as high as it goes: 254 steps above the least at most)
                    if least9.is_finite() && b.least[block].is_finite() {
                        finite += 1;
                        let reach = Blocks::bound(b.least[block], 254, b.step).min(least9);
                        near += (reach - bound <= 2.0 * b.step) as usize;
                    }
                }
            }
            if face.linear.iter().any(|d| d.is_finite()) {
                assert!(above > 0, "{name}, face {k}: no texel above its block's least");
                assert!(near == finite, "{name}, face {k}: {near} of {finite} texels' bounds within 2 steps");
            }
        }
    }
}
