//! The fragment stage's test: a whole tile, SIMD included, against the
//! one-fragment shader (with and without shadow maps).

use super::*;
use crate::pipeline::output::to_rgb8;
use crate::pipeline::shadow::{Face, LightMap, ShadowMaps};
use glam::{Vec2, Vec3};

/// An orthographic map looking down −z from z = 10 over the tile test's
/// fragments (z from 1 to 3), for each shadowing light, with random
/// depths about theirs and some texels empty.
fn random_shadow_maps(lights: &[Light], rnd: &mut impl FnMut() -> f32) -> ShadowMaps {
    let size = 32u32;
    let (near, far) = (1.0f32, 20.0f32);
    let proj = glam::Mat4::orthographic_rh_gl(-3.0, 3.0, -3.0, 3.0, near, far);
    let view = glam::Mat4::look_at_rh(Vec3::new(0.0, 0.0, 10.0), Vec3::ZERO, Vec3::Y);
    let maps = lights
        .iter()
        .enumerate()
        .filter(|(_, l)| l.shadow.is_on())
        .map(|(light, l)| {
            let depth = (0..size * size)
                .map(|k| {
                    if k % 11 == 0 {
                        return 1.0;
                    }
                    // d_s from 6.5 to 9.5, the fragments' d from 7 to 9
                    let d = 8.0 + 1.5 * rnd();
                    (d - near) / (far - near)
                })
                .collect();
            let face = Face {
                view_proj: proj * view,
                origin: Vec3::new(0.0, 0.0, 10.0),
                axis: Vec3::NEG_Z,
                orthographic: true,
                near,
                far,
                texel: 6.0 / size as f32,
                depth,
                linear: Vec::new(),
                blocks: Default::default(),
                drawn: Vec::new(),
                camera: Default::default(),
            };
            LightMap { light, mode: l.shadow.mode, bias: l.shadow.bias, size, faces: vec![face] }
        })
        .collect();
    ShadowMaps::from_maps(maps)
}

/// The whole fragment stage of a tile, SIMD included, against the
/// one-fragment shader: the same bytes at every pixel.
#[test]
fn a_shaded_tile_matches_the_scalar_shader() {
    let chapter = Material { shininess: 20.0, emissive: Vec3::new(0.05, 0.0, 0.1), ..Material::default() };
    let blinn_gated = Material { specular_model: lighting::SpecularModel::BlinnPhong, gate_specular: true, ..chapter };
    let directional = [
        Light::directional(Vec3::new(0.3, 1.0, 0.7), Vec3::ONE, Vec3::ONE, Vec3::splat(0.2)).unwrap(),
        Light::directional(Vec3::new(-1.0, 0.1, 0.4), Vec3::splat(0.4), Vec3::splat(0.6), Vec3::ZERO).unwrap(),
    ];
    // beyond the chapter: a point and a spot light among directional ones
    let mixed = [
        directional[0],
        Light::point(Vec3::new(0.5, 2.0, 1.0), Vec3::new(0.5, 0.2, 0.3), Vec3::ONE, Vec3::splat(0.8), Vec3::splat(0.1)),
        Light::spot(
            Vec3::new(-1.0, 1.5, 2.0),
            Vec3::new(0.4, -0.5, -0.8),
            10.0,
            35.0,
            Vec3::X,
            Vec3::new(0.3, 0.6, 1.0),
            Vec3::ONE,
            Vec3::ZERO,
        )
        .unwrap(),
        directional[1],
    ];
    let rays = PixelRays {
        eye: Vec3::new(0.2, 0.5, 4.0),
        origin: Vec3::new(-0.6, 0.4, -1.0),
        dx: Vec3::X * 0.02,
        dy: Vec3::Y * -0.02,
    };
    let texture = crate::demo::checker(64, 4, [200, 30, 90], [20, 220, 140]);
    let mut seed = 7u32;
    let mut rnd = || {
        seed = seed.wrapping_mul(1664525).wrapping_add(1013904223);
        (seed >> 8) as f32 / (1 << 24) as f32 * 2.0 - 1.0
    };
    let mut f = TileFragments::new();
    f.want_w = true;
    for k in 0..TILE * TILE {
        // some pixels empty, two draw calls (some fragments back-facing),
        // raw interpolated vectors
        f.depth[k] = if k % 7 == 3 { 1.0 } else { 0.5 };
        f.draw[k] = (k % 5 == 0) as u32 | if k % 3 == 0 { crate::pipeline::setup::BACK_FACING } else { 0 };
        for j in 0..6 {
            f.varyings[j][k] = rnd();
        }
        f.varyings[6][k] = rnd() * 3.0;
        f.varyings[7][k] = rnd() * 3.0;
        f.w[k] = 2.0 + rnd();
    }
    // shadows from the first and third light, read from maps of random
    // depths around the fragments' (hard, then PCF)
    let mut shadowed = mixed;
    shadowed[0].shadow = lighting::Shadow::new(lighting::ShadowMode::Hard);
    shadowed[2].shadow = lighting::Shadow::new(lighting::ShadowMode::Pcf);
    let maps = random_shadow_maps(&shadowed, &mut rnd);
    let model = Model::new(&chapter, &shadowed, Terms::ALL);
    let (mut dark, mut lit) = (0, 0);
    for k in 0..TILE * TILE {
        let p = rays.position((k % TILE) as f32, (k / TILE) as f32, f.w[k]);
        let share = maps.lit(&model, p, Vec3::Z);
        dark += (share[0] == 0.0) as usize;
        lit += (share[0] == 1.0) as usize;
    }
    assert!(dark > 500 && lit > 500, "the maps shadow some fragments ({dark}) and not others ({lit})");
    let cases: [(&Material, &[Light], bool); 6] = [
        (&chapter, &directional, false),
        (&chapter, &mixed, false),
        (&blinn_gated, &mixed, true),
        (&blinn_gated, &directional, false),
        (&chapter, &shadowed, false),
        (&blinn_gated, &shadowed, true),
    ];
    for (material, lights, two_sided) in cases {
        for filter in [Filter::Bilinear, Filter::Nearest] {
            let base = FragmentUniforms {
                two_sided,
                rays,
                shadows: Some(&maps),
                ..FragmentUniforms::new(material, Some(&texture), filter, lights)
            };
            let u = [base.clone(), FragmentUniforms { texture: None, ..base }];
            let (tile_w, tile_h) = (TILE - 3, TILE - 1); // a tile cut by the image's edge
            let target = TileTarget { ox: 0, oy: 0, tile_w, tile_h };
            let mut band = vec![0u8; tile_w * tile_h * 3];
            let none = Triangles::default();
            let isa = Isa::detect();
            if matches!(isa, Isa::Portable) && filter == Filter::Bilinear && two_sided {
                eprintln!("skip: no AVX2 on this CPU: the SIMD side is the portable lanes");
            }
            shade_tile(isa, &u, &none, &f, target, &mut TileRows::whole(&mut band, tile_w, tile_h));
            // the portable lanes, as a CPU without AVX2 runs them
            let mut portable = vec![0u8; tile_w * tile_h * 3];
            let mut rows = TileRows::whole(&mut portable, tile_w, tile_h);
            shade_tile_lanes(Isa::Portable, &u, &none, &f, target, &mut rows);
            assert!(band == portable, "{filter:?}: the AVX2 and portable paths differ");
            for y in 0..tile_h {
                for x in 0..tile_w {
                    let k = y * TILE + x;
                    let got = &band[(y * tile_w + x) * 3..][..3];
                    if f.depth[k] >= 1.0 {
                        assert_eq!(got, [0, 0, 0], "({x}, {y}) has no fragment");
                        continue;
                    }
                    let v = |j: usize| f.varyings[j][k];
                    let varyings = Varyings {
                        normal: Vec3::new(v(0), v(1), v(2)),
                        view: Vec3::new(v(3), v(4), v(5)),
                        uv: Vec2::new(v(6), v(7)),
                        colour: Vec3::ZERO,
                    };
                    let at = At {
                        position: rays.position(x as f32, y as f32, f.w[k]),
                        back_facing: is_back_facing(f.draw[k]),
                        ..At::default()
                    };
                    let draw = draw_call(f.draw[k]) as usize;
                    let want = to_rgb8(shade_fragment(&u[draw], &varyings, &at));
                    assert_eq!(got, want, "({x}, {y}), {filter:?}, {} lights, two-sided {two_sided}", lights.len());
                }
            }
        }
    }
}
