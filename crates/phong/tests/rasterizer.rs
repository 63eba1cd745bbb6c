//! The rasterizer: exact coverage of shared edges, clipping at the near
//! plane and behind the eye, depth order, perspective-correct interpolation.
//! References are computed in f64 by casting a ray through each pixel
//! centre.

mod common;

use std::sync::Arc;

use common::*;
use glam::{DVec3, Vec2, Vec3, Vec4};
use phong::options::Cull;
use phong::pipeline::bins::{Bins, TileScratch};
use phong::pipeline::raster::{interpolate_tile, rasterize_tile, FragmentSink};
use phong::pipeline::setup::{setup_polygon, Chunk, Draw, Triangles, TILE};
use phong::pipeline::vertex::ClipVertex;
use phong::{render, Filter, Mesh, RenderOptions, Terms, Texture};

/// How many times each pixel is covered by `tris` (window coordinates,
/// row 0 at the top), through the renderer's own setup, bins and tiles.
fn coverage(tris: &[[Vec2; 3]], w: u32, h: u32) -> Vec<u32> {
    let mut set_up = Chunk::default();
    assert!(tris.len() < Triangles::CHUNK_CAPACITY);
    for t in tris {
        let poly = t.map(|p| ClipVertex {
            position: Vec4::new(2.0 * p.x / w as f32 - 1.0, 1.0 - 2.0 * p.y / h as f32, 0.0, 1.0),
            ..Default::default()
        });
        setup_polygon(
            &poly,
            None,
            Draw { call: 0, cull: Cull::None, multisample: false, colours: false, coverage_only: false },
            w,
            h,
            &mut set_up,
        );
    }
    let set_up = Triangles { chunks: vec![set_up] };
    let mut bins = Bins::default();
    bins.reset(w, h);
    for (id, t) in set_up.iter() {
        bins.insert(id, t);
    }
    struct Count {
        count: Vec<u32>,
        ox: usize,
        oy: usize,
        w: usize,
    }
    impl FragmentSink for Count {
        fn fragment(&mut self, k: usize, _: u32, _: f32, _: [f32; 2]) {
            let (x, y) = (self.ox + k % TILE, self.oy + k / TILE);
            self.count[y * self.w + x] += 1;
        }
    }
    let mut sink = Count { count: vec![0u32; (w * h) as usize], ox: 0, oy: 0, w: w as usize };
    for ty in 0..bins.tiles_y {
        for tx in 0..bins.tiles_x {
            (sink.ox, sink.oy) = (tx * TILE, ty * TILE);
            rasterize_tile(
                &set_up,
                bins.tile(tx, ty, &mut Default::default()),
                sink.ox as i32,
                sink.oy as i32,
                &mut sink,
            );
        }
    }
    sink.count
}

/// A deterministic pseudo-random sequence in [0, 1).
struct Lcg(u64);
impl Lcg {
    fn next(&mut self) -> f32 {
        self.0 = self.0.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (self.0 >> 40) as f32 / (1u64 << 24) as f32
    }
}

#[test]
fn a_jittered_mesh_covers_every_pixel_exactly_once() {
    let (w, h) = (200u32, 150u32);
    let (x0, y0, step) = (10.3f32, 7.7f32, 12.0f32);
    let n = 14;
    let mut rng = Lcg(7);
    let mut grid = vec![vec![Vec2::ZERO; n + 1]; n + 1];
    for (j, row) in grid.iter_mut().enumerate() {
        for (i, p) in row.iter_mut().enumerate() {
            *p = Vec2::new(x0 + i as f32 * step, y0 + j as f32 * step * 0.9);
            if i > 0 && i < n && j > 0 && j < n {
                // interior vertices: jittered, every third exactly on a pixel
                // centre so that edges run through sample points
                let jit = Vec2::new(rng.next() - 0.5, rng.next() - 0.5) * step * 0.6;
                *p += jit;
                if (i + j) % 3 == 0 {
                    *p = p.floor() + 0.5;
                }
                if j % 4 == 2 {
                    // a whole row on one line of sample points: horizontal
                    // shared edges through pixel centres
                    p.y = (y0 + j as f32 * step * 0.9).floor() + 0.5;
                }
                *p = (*p * 256.0).round() / 256.0;
            }
        }
    }
    let mut tris = Vec::new();
    for j in 0..n {
        for i in 0..n {
            let (a, b, c, d) = (grid[j][i], grid[j][i + 1], grid[j + 1][i + 1], grid[j + 1][i]);
            if (i + j) % 2 == 0 {
                tris.push([a, b, c]);
                tris.push([a, c, d]);
            } else {
                tris.push([a, b, d]);
                tris.push([b, c, d]); // clockwise and counter-clockwise mixed
            }
        }
    }
    let count = coverage(&tris, w, h);
    let (x1, y1) = (x0 + n as f32 * step, y0 + n as f32 * step * 0.9);
    let mut inside = 0;
    for y in 0..h {
        for x in 0..w {
            let (cx, cy) = (x as f32 + 0.5, y as f32 + 0.5);
            let c = count[(y * w + x) as usize];
            if cx > x0 && cx < x1 && cy > y0 && cy < y1 {
                assert_eq!(c, 1, "pixel ({x}, {y}) inside covered {c} times");
                inside += 1;
            } else {
                assert_eq!(c, 0, "pixel ({x}, {y}) outside covered");
            }
        }
    }
    assert!(inside > 20000);
}

#[test]
fn a_fan_around_a_pixel_centre_covers_each_pixel_once() {
    let (w, h) = (128u32, 128u32);
    let centre = Vec2::new(60.5, 61.5); // exactly a sample point
    let k = 37;
    let ring: Vec<Vec2> = (0..k)
        .map(|i| {
            let a = i as f32 / k as f32 * std::f32::consts::TAU;
            ((centre + Vec2::new(a.cos(), a.sin()) * 45.0) * 256.0).round() / 256.0
        })
        .collect();
    let tris: Vec<[Vec2; 3]> = (0..k).map(|i| [centre, ring[i], ring[(i + 1) % k]]).collect();
    let count = coverage(&tris, w, h);
    for y in 0..h {
        for x in 0..w {
            let p = Vec2::new(x as f32 + 0.5, y as f32 + 0.5);
            // signed distance to each outer edge (the ring runs counter-clockwise in y-up terms)
            let inside = (0..k).all(|i| {
                let (a, b) = (ring[i], ring[(i + 1) % k]);
                let e = b - a;
                (e.x * (p.y - a.y) - e.y * (p.x - a.x)) / e.length() > 1e-3
            });
            let c = count[(y * w + x) as usize];
            if inside {
                assert_eq!(c, 1, "pixel ({x}, {y}) covered {c} times");
            } else {
                assert!(c <= 1, "pixel ({x}, {y}) covered {c} times");
            }
        }
    }
    assert_eq!(count[(61 * w + 60) as usize], 1, "the shared vertex's pixel is drawn once");
}

/// Large triangles, each edge short enough for the 32-bit lanes of the
/// blocks it crosses but all three together not (the coefficients of a
/// screen-sized triangle): a fan of four over a 1400×800 image, from a
/// centre off the pixel grid, covers every pixel exactly once.
#[test]
fn screen_sized_triangles_cover_each_pixel_once() {
    let (w, h) = (1400u32, 800u32);
    let centre = Vec2::new(701.37, 398.81);
    let near = [Vec2::new(-2.3, -1.7), Vec2::new(1402.6, -2.1), Vec2::new(1401.9, 802.4), Vec2::new(-1.2, 801.8)];
    // and corners far out in the guard band: edges too long for the lanes
    let far = [
        Vec2::new(-9000.3, -7000.7),
        Vec2::new(10000.6, -6000.1),
        Vec2::new(9001.9, 8002.4),
        Vec2::new(-8001.2, 9001.8),
    ];
    for corners in [near, far] {
        let tris: Vec<[Vec2; 3]> = (0..4).map(|i| [centre, corners[i], corners[(i + 1) % 4]]).collect();
        let count = coverage(&tris, w, h);
        let wrong = count.iter().filter(|&&c| c != 1).count();
        assert_eq!(wrong, 0, "{wrong} pixels not covered exactly once");
    }
}

/// A 256² texture whose red channel is the texel column and green the row
/// from the bottom: bilinear sampling then gives red = s·256 − 0.5 exactly.
fn gradient() -> Arc<Texture> {
    let mut rgba = Vec::new();
    for row in 0..256u32 {
        for col in 0..256u32 {
            rgba.extend_from_slice(&[col as u8, (255 - row) as u8, 0, 255]);
        }
    }
    Arc::new(Texture::from_rgba8_top_down(256, 256, &rgba).unwrap())
}

/// Renders one textured triangle (normals toward the light, so the image is
/// m_d itself) and checks every pixel against the f64 ray cast: coverage
/// where the hit lies between the near and far planes, and the texture
/// coordinate interpolated perspective-correctly. Returns the covered count.
fn check_against_ray_cast(p: [DVec3; 3], uv: [Vec2; 3], cam: phong::scene::Camera, w: u32, h: u32) -> usize {
    let mesh = Mesh {
        positions: p.iter().map(|v| v.as_vec3()).collect(),
        normals: vec![Vec3::Z; 3],
        texcoords: uv.to_vec(),
        triangles: vec![[0, 1, 2]],
        colours: Vec::new(),
    };
    let mut obj = object(mesh, phong::Material::default());
    obj.texture = Some(gradient());
    let scene = scene(w, h, cam, vec![obj], vec![white_light(Vec3::Z)]);
    let options = RenderOptions { terms: Terms::only("diffuse").unwrap(), filter: Filter::Bilinear, shading: None };
    let fb = render(&scene, &options);
    let (mut covered, mut coverage_mismatch, mut worst) = (0, 0, 0.0f64);
    for y in 0..h {
        for x in 0..w {
            let (o, d) = pixel_ray(&cam, w, h, x, y);
            let hit = ray_triangle(o, d, p[0], p[1], p[2]).filter(|&(t, _, _)| {
                let depth = view_depth(&cam, o + d * t);
                t > 0.0 && depth >= cam.near && depth <= cam.far
            });
            let got = fb.pixel(x, y);
            let drawn = got != [0, 0, 0];
            match hit {
                Some((_, b, c)) if drawn => {
                    covered += 1;
                    let a = 1.0 - b - c;
                    let s = a * uv[0].x as f64 + b * uv[1].x as f64 + c * uv[2].x as f64;
                    let t = a * uv[0].y as f64 + b * uv[1].y as f64 + c * uv[2].y as f64;
                    let want = [(s * 256.0 - 0.5), (t * 256.0 - 0.5)];
                    for k in 0..2 {
                        worst = worst.max((got[k] as f64 - want[k]).abs());
                    }
                }
                None if !drawn => {}
                _ => coverage_mismatch += 1,
            }
        }
    }
    // Pixel centres within 1/256 pixel of an edge may go either way after
    // snapping; a handful at most.
    assert!(coverage_mismatch <= 6, "{coverage_mismatch} pixels differ in coverage");
    assert!(worst <= 1.5, "texture coordinate off by {worst} texels");
    covered
}

#[test]
fn a_triangle_crossing_the_near_plane_is_cut_there() {
    let cam = camera(DVec3::ZERO, DVec3::new(0.0, 0.0, -1.0), 60.0, 0.5, 50.0);
    // the apex sits between the eye and the near plane
    let p = [DVec3::new(-2.0, -1.0, -3.0), DVec3::new(2.0, -1.2, -3.5), DVec3::new(0.2, 0.3, -0.2)];
    let uv = [Vec2::new(0.1, 0.1), Vec2::new(0.9, 0.15), Vec2::new(0.5, 0.9)];
    let n = check_against_ray_cast(p, uv, cam, 160, 120);
    assert!(n > 3000, "{n}");
}

#[test]
fn a_triangle_partly_behind_the_eye_renders_its_visible_part() {
    let cam = camera(DVec3::ZERO, DVec3::new(0.0, 0.0, -1.0), 60.0, 0.5, 50.0);
    // the apex is behind the camera (z > 0); a divide by w there would
    // fold the triangle through infinity
    let p = [DVec3::new(-2.0, -1.0, -3.0), DVec3::new(2.0, -1.2, -3.5), DVec3::new(0.3, 1.0, 2.0)];
    let uv = [Vec2::new(0.1, 0.1), Vec2::new(0.9, 0.15), Vec2::new(0.5, 0.9)];
    let n = check_against_ray_cast(p, uv, cam, 160, 120);
    assert!(n > 3000, "{n}");
}

#[test]
fn texture_coordinates_are_perspective_correct_at_a_grazing_angle() {
    // a long floor seen almost edge-on: affine interpolation would be off by
    // tens of texels here
    let cam = camera(DVec3::new(0.0, 0.3, 0.0), DVec3::new(0.0, 0.0, -10.0), 50.0, 0.1, 100.0);
    let p = [DVec3::new(-3.0, 0.0, -0.5), DVec3::new(3.0, 0.0, -0.5), DVec3::new(0.0, 0.0, -60.0)];
    let uv = [Vec2::new(0.05, 0.05), Vec2::new(0.95, 0.05), Vec2::new(0.5, 0.95)];
    let n = check_against_ray_cast(p, uv, cam, 200, 100);
    assert!(n > 1500, "{n}");
}

#[test]
fn depth_order_does_not_depend_on_draw_order() {
    let cam = camera(DVec3::new(0.0, 0.0, 3.0), DVec3::ZERO, 45.0, 0.1, 10.0);
    // two triangles that pierce each other
    let a = [Vec3::new(-1.0, -0.8, -0.5), Vec3::new(1.0, -0.6, 0.5), Vec3::new(0.0, 0.9, 0.0)];
    let b = [Vec3::new(-1.0, 0.7, 0.6), Vec3::new(1.1, 0.5, -0.6), Vec3::new(0.1, -0.9, 0.05)];
    let tri = |p: [Vec3; 3]| Mesh {
        positions: p.to_vec(),
        normals: vec![Vec3::Z; 3],
        texcoords: vec![],
        triangles: vec![[0, 1, 2]],
        colours: Vec::new(),
    };
    let red = object(tri(a), flat(Vec3::new(1.0, 0.0, 0.0)));
    let blue = object(tri(b), flat(Vec3::new(0.0, 0.0, 1.0)));
    let light = vec![white_light(Vec3::Z)];
    let ab = render(&scene(160, 120, cam, vec![red.clone(), blue.clone()], light.clone()), &RenderOptions::default());
    let ba = render(&scene(160, 120, cam, vec![blue, red], light), &RenderOptions::default());
    assert_eq!(ab, ba);
    let reds = ab.rgb.chunks(3).filter(|p| p == &[255, 0, 0]).count();
    let blues = ab.rgb.chunks(3).filter(|p| p == &[0, 0, 255]).count();
    assert!(reds > 500 && blues > 500, "both must show: {reds} red, {blues} blue");
}

#[test]
fn the_simd_rasterizer_matches_the_portable_one_bit_for_bit() {
    let (w, h) = (200u32, 130u32);
    let mut rng = Lcg(99);
    let mut chunk = Chunk::default();
    for i in 0..400 {
        // small triangles and a few large ones, overlapping at random depths
        let size = if i % 40 == 0 { 150.0 } else { 12.0 };
        let c = Vec2::new(rng.next() * w as f32, rng.next() * h as f32);
        // every other triangle flat: one normal at its three vertices
        let face = Vec3::new(rng.next(), rng.next(), rng.next());
        let poly: Vec<ClipVertex> = (0..3)
            .map(|_| {
                let p = c + Vec2::new(rng.next() - 0.5, rng.next() - 0.5) * size;
                let wc = 1.0 + rng.next() * 3.0; // perspective: w varies
                ClipVertex {
                    position: Vec4::new(
                        (2.0 * p.x / w as f32 - 1.0) * wc,
                        (1.0 - 2.0 * p.y / h as f32) * wc,
                        (rng.next() * 1.6 - 0.8) * wc,
                        wc,
                    ),
                    varyings: phong::pipeline::vertex::Varyings {
                        normal: if i % 2 == 0 { face } else { Vec3::new(rng.next(), rng.next(), rng.next()) },
                        view: Vec3::new(rng.next(), rng.next(), rng.next()),
                        uv: Vec2::new(rng.next(), rng.next()),
                        colour: glam::Vec3::ZERO,
                    },
                }
            })
            .collect();
        let flat = (i % 2 == 0).then_some(face);
        setup_polygon(
            &poly,
            flat,
            Draw { call: i % 3, cull: Cull::None, multisample: false, colours: false, coverage_only: false },
            w,
            h,
            &mut chunk,
        );
    }
    let covered = simd_matches_portable(Triangles { chunks: vec![chunk] }, w, h);
    assert!(covered > 5000, "{covered}");
}

/// A normal that is the same at a triangle's three vertices is that normal
/// at each of its pixels, bit for bit, however w varies over it (the
/// perspective-correct formula gives it exactly; interpolating it in
/// floating point would not). Others are interpolated as before.
#[test]
fn a_flat_normal_reaches_every_pixel_unchanged() {
    use phong::pipeline::raster::{resolve_tile, TileFragments};
    let (w, h) = (130u32, 100u32);
    let face = Vec3::new(0.3, -0.7, 0.1);
    let vertex = |x: f32, y: f32, wc: f32, normal: Vec3| ClipVertex {
        position: Vec4::new((2.0 * x / w as f32 - 1.0) * wc, (1.0 - 2.0 * y / h as f32) * wc, 0.3 * wc, wc),
        varyings: phong::pipeline::vertex::Varyings {
            normal,
            view: Vec3::Y,
            uv: Vec2::new(x, y),
            colour: glam::Vec3::ZERO,
        },
    };
    let mut chunk = Chunk::default();
    let draw = Draw { call: 0, cull: Cull::None, multisample: false, colours: false, coverage_only: false };
    // a flat triangle over the left of the image, strong perspective
    let flat = [vertex(-5.0, -5.0, 1.0, face), vertex(70.0, -5.0, 4.0, face), vertex(-5.0, 105.0, 2.5, face)];
    setup_polygon(&flat, Some(face), draw, w, h, &mut chunk);
    // and one whose normals differ by an ulp at one vertex: interpolated
    let nudged = Vec3::new(f32::from_bits(face.x.to_bits() + 1), face.y, face.z);
    let smooth = [vertex(125.0, 95.0, 1.0, face), vertex(71.0, 95.0, 4.0, face), vertex(125.0, 0.0, 2.5, nudged)];
    setup_polygon(&smooth, None, draw, w, h, &mut chunk);
    let triangles = Triangles { chunks: vec![chunk] };
    let mut bins = Bins::default();
    bins.reset(w, h);
    for (id, t) in triangles.iter() {
        bins.insert(id, t);
    }
    let mut f = TileFragments::new();
    let (mut exact, mut interpolated) = (0, 0);
    for ty in 0..bins.tiles_y {
        for tx in 0..bins.tiles_x {
            f.clear();
            resolve_tile(
                simd_isa(),
                &triangles,
                bins.tile(tx, ty, &mut Default::default()),
                (tx * TILE) as i32,
                (ty * TILE) as i32,
                &mut f,
            );
            for k in 0..TILE * TILE {
                if f.depth[k] < 1.0 {
                    let n = [0, 1, 2].map(|j| f.varyings[j][k].to_bits());
                    if f.triangle[k] == 0 {
                        assert_eq!(n, face.to_array().map(f32::to_bits), "pixel {k} of tile {tx},{ty}");
                        exact += 1;
                    } else if n != face.to_array().map(f32::to_bits) {
                        interpolated += 1;
                    }
                }
            }
        }
    }
    assert!(exact > 2000, "{exact}");
    // interpolation in floating point rounds: most pixels are not exact
    assert!(interpolated > 1000, "{interpolated}");
}

/// The SIMD rasterizer leaves out triangles (and blocks of large ones)
/// that lie behind what a tile already holds: here a near wall drawn
/// first, then triangles behind it, in front of it and crossing it, some
/// within a few ulps of its depth. The result must be what testing every
/// fragment gives.
#[test]
fn triangles_left_out_behind_nearer_ones_change_nothing() {
    let (w, h) = (200u32, 130u32);
    let mut rng = Lcg(7);
    let mut chunk = Chunk::default();
    let draw =
        |i: u32| Draw { call: i % 3, cull: Cull::None, multisample: false, colours: false, coverage_only: false };
    let vertex = |x: f32, y: f32, z: f32, wc: f32| ClipVertex {
        position: Vec4::new((2.0 * x / w as f32 - 1.0) * wc, (1.0 - 2.0 * y / h as f32) * wc, z * wc, wc),
        varyings: phong::pipeline::vertex::Varyings {
            normal: Vec3::X,
            view: Vec3::Y,
            uv: Vec2::new(x, y),
            colour: glam::Vec3::ZERO,
        },
    };
    // the wall: normalized depth 0.2 everywhere, with perspective
    let wall = 0.2f32;
    let corners = [
        (-1.0, -1.0, 1.0),
        (w as f32 + 1.0, -1.0, 2.0),
        (w as f32 + 1.0, h as f32 + 1.0, 3.0),
        (-1.0, h as f32 + 1.0, 2.0),
    ];
    let quad: Vec<ClipVertex> = corners.iter().map(|&(x, y, wc)| vertex(x, y, wall, wc)).collect();
    setup_polygon(&quad, None, draw(0), w, h, &mut chunk);
    for i in 1..400u32 {
        let size = if i % 25 == 0 { 160.0 } else { 14.0 };
        let c = Vec2::new(rng.next() * w as f32, rng.next() * h as f32);
        // behind or in front by a few ulps up to 10⁻³, or crossing the wall
        let offset = [-1e-3, -2e-5, -1e-6, -1e-7, 0.0, 1e-7, 1e-6, 2e-5, 1e-3][i as usize % 9];
        let tilt = if i % 7 == 0 { 0.01 } else { 0.0 };
        let poly: Vec<ClipVertex> = (0..3)
            .map(|_| {
                let p = c + Vec2::new(rng.next() - 0.5, rng.next() - 0.5) * size;
                vertex(p.x, p.y, wall + offset + tilt * (rng.next() - 0.5), 1.0 + rng.next() * 3.0)
            })
            .collect();
        setup_polygon(&poly, None, draw(i), w, h, &mut chunk);
    }
    let covered = simd_matches_portable(Triangles { chunks: vec![chunk] }, w, h);
    assert_eq!(covered, (w * h) as usize);
}

/// The rasterizer takes a tile's front faces before its back faces; the
/// pixels are still GL's, drawn in order: of fragments at the same depth,
/// the first drawn's, whichever way each triangle faces. Here every
/// triangle lies at one depth (exactly: constant depth interpolates to
/// itself), overlapping, half of them facing away, in shuffled order,
/// but for some on the far plane, whose fragments (at depth 1.0) no pixel
/// keeps, whatever id a pixel's buffer was left with.
#[test]
fn of_equally_near_fragments_the_first_drawn_wins_whichever_way_it_faces() {
    use phong::pipeline::raster::{resolve_tile, TileFragments};
    let (w, h) = (190u32, 140u32);
    let mut rng = Lcg(21);
    let mut chunk = Chunk::default();
    for i in 0..300u32 {
        let size = if i % 30 == 0 { 170.0 } else { 20.0 };
        let c = Vec2::new(rng.next() * w as f32, rng.next() * h as f32);
        let poly: Vec<ClipVertex> = (0..3)
            .map(|_| {
                let p = c + Vec2::new(rng.next() - 0.5, rng.next() - 0.5) * size;
                // (w a power of two: z/w is then 0.3 exactly)
                let wc = [1.0, 2.0, 4.0][(rng.next() * 3.0) as usize];
                ClipVertex {
                    position: Vec4::new(
                        (2.0 * p.x / w as f32 - 1.0) * wc,
                        (1.0 - 2.0 * p.y / h as f32) * wc,
                        // (and some on the far plane: depth 1.0, never kept)
                        if i % 10 == 5 { wc } else { 0.3 * wc },
                        wc,
                    ),
                    ..Default::default()
                }
            })
            .collect();
        setup_polygon(
            &poly,
            None,
            Draw { call: 0, cull: Cull::None, multisample: false, colours: false, coverage_only: false },
            w,
            h,
            &mut chunk,
        );
    }
    let triangles = Triangles { chunks: vec![chunk] };
    let backs = triangles.iter().filter(|(_, t)| t.back).count();
    assert!(backs > 100 && backs < triangles.len() - 100, "{backs} of {} face away", triangles.len());
    let mut bins = Bins::default();
    bins.reset(w, h);
    for (id, t) in triangles.iter() {
        bins.insert(id, t);
    }
    /// The least id among each pixel's fragments nearer than the clear
    /// depth: the first drawn.
    struct First([u32; TILE * TILE]);
    impl FragmentSink for First {
        fn fragment(&mut self, k: usize, id: u32, z: f32, _: [f32; 2]) {
            if z < 1.0 {
                self.0[k] = self.0[k].min(id);
            }
        }
    }
    let (mut fast, mut portable) = (TileFragments::new(), TileFragments::new());
    let mut ties = 0;
    for ty in 0..bins.tiles_y {
        for tx in 0..bins.tiles_x {
            let (ox, oy) = ((tx * TILE) as i32, (ty * TILE) as i32);
            let mut scratch = TileScratch::default();
            let ids = bins.tile(tx, ty, &mut scratch);
            let mut first = First([u32::MAX; TILE * TILE]);
            rasterize_tile(&triangles, ids, ox, oy, &mut first);
            fast.clear();
            portable.clear();
            // (where no fragment is, the id is whatever was left: here the
            // largest, which any fragment at depth 1.0 would precede)
            fast.triangle.fill(u32::MAX);
            portable.triangle.fill(u32::MAX);
            resolve_tile(simd_isa(), &triangles, ids, ox, oy, &mut fast);
            rasterize_tile(&triangles, ids, ox, oy, portable.as_mut());
            for k in 0..TILE * TILE {
                let expected = (first.0[k] != u32::MAX).then_some(first.0[k]);
                for (name, f) in [("SIMD", &fast), ("portable", &portable)] {
                    let got = (f.depth[k] < 1.0).then_some(f.triangle[k]);
                    assert_eq!(got, expected, "{name}, tile {tx},{ty}, pixel {k}");
                }
                // a pixel where the winner faces away and a later front
                // face ties it
                if let Some(id) = expected {
                    ties += triangles.coverage(id).back as usize;
                }
            }
        }
    }
    assert!(ties > 1000, "{ties}");
}

/// Rasterizes every tile with the SIMD rasterizer and the portable one and
/// asserts the same bits; returns the covered pixels.
fn simd_matches_portable(triangles: Triangles, w: u32, h: u32) -> usize {
    use phong::pipeline::raster::{resolve_tile, TileFragments};
    let mut bins = Bins::default();
    bins.reset(w, h);
    for (id, t) in triangles.iter() {
        bins.insert(id, t);
    }
    let (mut fast, mut portable) = (TileFragments::new(), TileFragments::new());
    let mut covered = 0;
    for ty in 0..bins.tiles_y {
        for tx in 0..bins.tiles_x {
            let (ox, oy) = ((tx * TILE) as i32, (ty * TILE) as i32);
            fast.clear();
            portable.clear();
            resolve_tile(simd_isa(), &triangles, bins.tile(tx, ty, &mut Default::default()), ox, oy, &mut fast);
            rasterize_tile(&triangles, bins.tile(tx, ty, &mut Default::default()), ox, oy, portable.as_mut());
            interpolate_tile(&triangles, &mut portable);
            assert_eq!(fast.depth.map(f32::to_bits), portable.depth.map(f32::to_bits), "depth, tile {tx},{ty}");
            for k in 0..TILE * TILE {
                if portable.depth[k] < 1.0 {
                    covered += 1;
                    assert_eq!(fast.draw[k], portable.draw[k]);
                    for j in 0..8 {
                        assert_eq!(
                            fast.varyings[j][k].to_bits(),
                            portable.varyings[j][k].to_bits(),
                            "varying {j} at {k}"
                        );
                    }
                }
            }
        }
    }
    covered
}

/// The instruction set the SIMD side of a comparison runs on: AVX2 where
/// the CPU has it; elsewhere the portable lanes, said on stderr (the
/// comparison then holds the portable rasterizer to itself).
fn simd_isa() -> phong::simd::Isa {
    let isa = phong::simd::Isa::detect();
    if matches!(isa, phong::simd::Isa::Portable) {
        eprintln!("skip: no AVX2 on this CPU: the SIMD side of this comparison is the portable code");
    }
    isa
}

/// The bins give each tile its front faces and its back faces apart, each
/// in draw order, and together every triangle whose box touches the tile:
/// over several setup chunks, with triangles too large to be binned tile
/// by tile among them (the lists that are merged).
#[test]
fn bins_keep_each_tiles_front_and_back_faces_apart_in_draw_order() {
    let (w, h) = (700u32, 500u32);
    let mut rng = Lcg(5);
    let mut chunks = vec![Chunk::default(), Chunk::default(), Chunk::default()];
    for i in 0..900 {
        let size = if i % 25 == 0 { 650.0 } else { 40.0 };
        let c = Vec2::new(rng.next() * w as f32, rng.next() * h as f32);
        let poly: Vec<ClipVertex> = (0..3)
            .map(|_| {
                let p = c + Vec2::new(rng.next() - 0.5, rng.next() - 0.5) * size;
                ClipVertex {
                    position: Vec4::new(2.0 * p.x / w as f32 - 1.0, 1.0 - 2.0 * p.y / h as f32, 0.5, 1.0),
                    ..Default::default()
                }
            })
            .collect();
        setup_polygon(
            &poly,
            None,
            Draw { call: 0, cull: Cull::None, multisample: false, colours: false, coverage_only: false },
            w,
            h,
            &mut chunks[i % 3],
        );
    }
    let triangles = Triangles { chunks };
    let mut bins = Bins::default();
    bins.reset(w, h);
    bins.insert_all(&triangles);
    let (mut fronts, mut backs, mut large) = (0, 0, 0);
    for (_, t) in triangles.iter() {
        let b = t.bbox().map(|c| c as usize / TILE);
        large += ((b[2] - b[0] + 1) * (b[3] - b[1] + 1) > phong::pipeline::bins::MAX_BINNED_TILES) as usize;
    }
    assert!(large > 10, "{large} large triangles");
    for ty in 0..bins.tiles_y {
        for tx in 0..bins.tiles_x {
            // every triangle over the tile, in draw order (ids grow in it)
            let mut over: Vec<(u32, bool)> = triangles
                .iter()
                .filter(|(_, t)| {
                    let b = t.bbox().map(|c| c as usize / TILE);
                    (b[0]..=b[2]).contains(&tx) && (b[1]..=b[3]).contains(&ty)
                })
                .map(|(id, t)| (id, t.back))
                .collect();
            over.sort_by_key(|&(id, _)| id);
            let mut scratch = TileScratch::default();
            let ids = bins.tile(tx, ty, &mut scratch);
            let front: Vec<u32> = over.iter().filter(|(_, b)| !b).map(|&(id, _)| id).collect();
            let back: Vec<u32> = over.iter().filter(|(_, b)| *b).map(|&(id, _)| id).collect();
            assert_eq!(ids.front, front, "front faces, tile {tx},{ty}");
            assert_eq!(ids.back_ids().collect::<Vec<_>>(), back, "back faces, tile {tx},{ty}");
            // each back face with its box and least depth
            for b in ids.back {
                let t = triangles.coverage(b.id);
                assert_eq!((b.bbox(), b.least.to_bits()), (t.bbox(), t.least_depth().to_bits()), "{b:?}");
            }
            let all: Vec<u32> = over.iter().map(|&(id, _)| id).collect();
            assert_eq!(ids.in_draw_order().collect::<Vec<_>>(), all, "draw order, tile {tx},{ty}");
            (fronts, backs) = (fronts + front.len(), backs + back.len());
        }
    }
    assert!(fronts > 1000 && backs > 1000, "{fronts} front and {backs} back entries");
}
