//! Criterion benchmarks of the pipeline's stages and of whole frames, on a
//! generated scene (a sphere of about 200k triangles and a textured one),
//! so that a change to one stage shows its effect there.
//!
//! `cargo bench -p phong --bench stages`

use std::hint::black_box;
use std::sync::Arc;

use criterion::{criterion_group, criterion_main, Criterion};
use glam::{DMat4, DVec3, Vec3};
use phong::pipeline::bins::{Bins, TileScratch};
use phong::pipeline::clip::ClipPlanes;
use phong::pipeline::fragment::{shade_tile, FragmentUniforms, TileTarget};
use phong::pipeline::output::TileRows;
use phong::pipeline::raster::{self, TileFragments};
use phong::pipeline::setup::{Chunk, Triangles, MAX_COORD, TILE};
use phong::pipeline::vertex::{self, Uniforms};
use phong::scene::{Camera, Object, Output};
use phong::{demo, Light, Material, RenderOptions, Renderer, Scene};

const W: u32 = 1920;
const H: u32 = 1080;

fn scene(stacks: u32) -> Scene {
    let sphere = Object {
        mesh: Arc::new(demo::uv_sphere(stacks, stacks * 2)),
        world: DMat4::IDENTITY,
        material: Material::default(),
        texture: Some(Arc::new(demo::checker(1024, 16, [200, 120, 40], [240, 240, 230]))),
        options: Default::default(),
        maps: Default::default(),
        source: None,
        texture_source: None,
        material_name: None,
        part: None,
    };
    Scene {
        ground: None,
        notes: Vec::new(),
        output: Output::new(W, H, Vec3::splat(0.1)),
        camera: Camera {
            eye: DVec3::new(0.0, 0.5, 3.0),
            target: DVec3::ZERO,
            up: DVec3::Y,
            fov_y_deg: 45.0,
            near: 0.5,
            far: 10.0,
            intrinsics: None,
        },
        objects: vec![sphere],
        lights: vec![Light::directional(Vec3::new(1.0, 1.0, 1.0), Vec3::ONE, Vec3::ONE, Vec3::splat(0.2)).unwrap()],
    }
}

fn stages(c: &mut Criterion) {
    let scene = scene(320); // 204,800 triangles
    let object = &scene.objects[0];
    let view = scene.camera.view_matrix();
    let proj = scene.camera.projection_matrix(W, H);
    let uniforms = Uniforms::new(object.world, view, proj, scene.camera.eye);
    let planes = ClipPlanes::new(2.0 * MAX_COORD / W as f32 - 1.0, 2.0 * MAX_COORD / H as f32 - 1.0);

    // each stage's output is made once outside its bench too, so that the
    // later stages have their input when a filter skips the earlier benches
    let mut clip = Vec::new();
    vertex::run(&uniforms, &object.mesh, &mut clip);
    c.bench_function("vertex stage, 103k vertices", |b| b.iter(|| vertex::run(&uniforms, &object.mesh, &mut clip)));
    let mut projected = Vec::new();
    phong::pipeline::setup::project_vertices(&clip, &planes, W, H, &mut projected);
    c.bench_function("perspective divide, 103k vertices", |b| {
        b.iter(|| phong::pipeline::setup::project_vertices(&clip, &planes, W, H, &mut projected))
    });

    let setup = |out: &mut Triangles| {
        out.chunks.resize_with(1, Chunk::default);
        let chunk = &mut out.chunks[0];
        chunk.clear();
        for tri in object.mesh.triangles.iter().take(Triangles::CHUNK_CAPACITY / 2) {
            let p = tri.map(|i| &projected[i as usize]);
            phong::pipeline::setup::setup_projected(p, None, phong::pipeline::setup::Draw::default(), W, H, chunk);
        }
    };
    let mut triangles = Triangles::default();
    setup(&mut triangles);
    c.bench_function("triangle setup, 32k triangles", |b| b.iter(|| setup(&mut triangles)));
    let mut bins = Bins::default();
    let bin = |bins: &mut Bins| {
        bins.reset(W, H);
        for (id, t) in triangles.iter() {
            bins.insert(id, t);
        }
    };
    bin(&mut bins);
    c.bench_function("binning", |b| b.iter(|| bin(&mut bins)));

    // the tile with the most triangles (the set-up ones are the sphere's
    // first 32k)
    let (tx, ty) = (0..bins.tiles_y)
        .flat_map(|ty| (0..bins.tiles_x).map(move |tx| (tx, ty)))
        .max_by_key(|&(tx, ty)| bins.tile(tx, ty, &mut Default::default()).len())
        .unwrap_or((0, 0));
    let mut scratch = TileScratch::default();
    let ids = bins.tile(tx, ty, &mut scratch);
    let (ox, oy) = ((tx * TILE) as i32, (ty * TILE) as i32);
    let mut fragments = TileFragments::new();
    let isa = phong::simd::Isa::detect();
    c.bench_function("rasterize one 64x64 tile", |b| {
        b.iter(|| {
            fragments.clear();
            raster::resolve_tile(isa, &triangles, ids, ox, oy, &mut fragments)
        })
    });
    fragments.clear();
    raster::resolve_tile(isa, &triangles, ids, ox, oy, &mut fragments);
    let u =
        [FragmentUniforms::new(&object.material, object.texture.as_deref(), phong::Filter::Bilinear, &scene.lights)];
    let mut band = vec![0u8; TILE * TILE * 3];
    let target = TileTarget { ox: ox as usize, oy: oy as usize, tile_w: TILE, tile_h: TILE };
    c.bench_function("shade one 64x64 tile (textured)", |b| {
        b.iter(|| shade_tile(isa, &u, &triangles, &fragments, target, &mut TileRows::whole(&mut band, TILE, TILE)))
    });
    // the chapter's case in one pass: interpolation, shading and output
    // merge (the pass clears the tile's depth, so each round rasterizes
    // again; compare with "rasterize one 64x64 tile")
    #[cfg(target_arch = "x86_64")]
    if let Some(kernels) = phong::simd::x86_64::fused::kernels(isa, &u) {
        c.bench_function("rasterize + fused shade one 64x64 tile (textured)", |b| {
            b.iter(|| {
                fragments.clear();
                raster::rasterize(isa, &triangles, ids, ox, oy, &mut fragments);
                let mut rows = TileRows::whole(&mut band, TILE, TILE);
                phong::simd::x86_64::fused::shade_tile(
                    &kernels,
                    &triangles,
                    &mut fragments,
                    target,
                    [26; 3],
                    &mut rows,
                    true,
                )
            })
        });
    }
}

fn frames(c: &mut Criterion) {
    let mut g = c.benchmark_group("frame 1920x1080");
    g.sample_size(20);
    for stacks in [32, 320] {
        let scene = scene(stacks);
        let mut r = Renderer::default();
        let n = scene.objects[0].mesh.triangles.len();
        g.bench_function(format!("sphere, {n} triangles"), |b| {
            b.iter(|| black_box(r.render(&scene, &RenderOptions::default())))
        });
    }
    g.finish();
}

criterion_group!(benches, stages, frames);
criterion_main!(benches);
