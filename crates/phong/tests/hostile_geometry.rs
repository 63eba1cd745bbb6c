//! Arbitrary geometry (NaN, infinities, huge and tiny coordinates,
//! degenerate triangles, triangles behind the eye, texture coordinates of
//! any size) renders without a panic, to the same bytes with one thread or
//! two, and is not all garbage: a finite scene still shows.

mod common;

use std::sync::Arc;

use common::*;
use glam::{DVec3, Vec2, Vec3};
use phong::{render, Mesh, RenderOptions, Scene};
use proptest::prelude::*;

/// A coordinate: mostly ordinary, sometimes extreme.
fn coordinate() -> impl Strategy<Value = f32> {
    prop_oneof![
        8 => -3.0f32..3.0,
        1 => prop::sample::select(vec![f32::NAN, f32::INFINITY, f32::NEG_INFINITY, 1e30, -1e30, 1e-30, 0.0, f32::MAX, f32::MIN]),
        1 => -1e6f32..1e6,
    ]
}

fn vec3() -> impl Strategy<Value = Vec3> {
    (coordinate(), coordinate(), coordinate()).prop_map(|(x, y, z)| Vec3::new(x, y, z))
}

fn mesh() -> impl Strategy<Value = Mesh> {
    (3usize..30).prop_flat_map(|n| {
        (
            prop::collection::vec(vec3(), n),
            prop::collection::vec(vec3(), n),
            prop::collection::vec((coordinate(), coordinate()).prop_map(|(u, v)| Vec2::new(u * 100.0, v)), n),
            prop::collection::vec(prop::array::uniform3(0u32..n as u32), 1..40),
        )
            .prop_map(|(positions, normals, texcoords, triangles)| Mesh {
                positions,
                normals,
                texcoords,
                triangles,
                colours: Vec::new(),
            })
    })
}

fn scene(mesh: Mesh, textured: bool) -> Scene {
    let mut obj = object(mesh, phong::Material { shininess: 0.0, ..phong::Material::default() });
    if textured {
        obj.texture = Some(Arc::new(phong::demo::checker(16, 2, [255, 0, 0], [0, 0, 255])));
    }
    let cam = camera(DVec3::new(0.3, 0.2, 4.0), DVec3::ZERO, 50.0, 0.1, 20.0);
    let mut s = common::scene(61, 47, cam, vec![obj], vec![white_light(Vec3::new(0.2, 1.0, 0.5))]);
    s.output.background = Vec3::new(0.1, 0.2, 0.3);
    s
}

fn with_threads<T: Send>(n: usize, f: impl FnOnce() -> T + Send) -> T {
    rayon::ThreadPoolBuilder::new().num_threads(n).build().unwrap().install(f)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 200, ..ProptestConfig::default() })]

    #[test]
    fn any_geometry_renders_the_same_on_one_thread_or_two(mesh in mesh(), textured in any::<bool>()) {
        let s = scene(mesh, textured);
        let one = with_threads(1, || render(&s, &RenderOptions::default()));
        let two = with_threads(2, || render(&s, &RenderOptions::default()));
        prop_assert_eq!(one.rgb.len(), 61 * 47 * 3);
        prop_assert!(one == two);
    }
}

#[test]
fn a_finite_triangle_among_hostile_ones_still_shows() {
    let positions = vec![
        Vec3::new(-1.0, -1.0, 0.0),
        Vec3::new(1.0, -1.0, 0.0),
        Vec3::new(0.0, 1.0, 0.0),
        Vec3::new(f32::NAN, 0.0, 0.0),
        Vec3::new(1e30, -1e30, 1e30),
        Vec3::new(0.0, 0.0, 10.0), // behind the eye
    ];
    let mesh = Mesh {
        normals: vec![Vec3::Z, Vec3::ZERO, Vec3::new(f32::NAN, 1.0, 0.0), Vec3::Z, Vec3::Z, Vec3::Z],
        texcoords: vec![Vec2::splat(1e9); 6],
        triangles: vec![[3, 4, 5], [0, 1, 2], [0, 3, 4], [5, 4, 0], [1, 1, 1]],
        positions,
        colours: Vec::new(),
    };
    let fb = render(&scene(mesh, true), &RenderOptions::default());
    let background = [26u8, 51, 76];
    let drawn = fb.rgb.chunks(3).filter(|p| *p != background).count();
    assert!(drawn > 300, "the finite triangle must be drawn: {drawn} pixels");
}

/// A fan of one triangle's copies (a legal OBJ face: corners 1 2 3 1 2 3 …)
/// renders as the triangle alone, in both passes (its front and its back
/// faces) and with multisampling: the copies, each losing every GL_LESS tie,
/// are left out at setup; `explain` still lists them as fragments that lost.
#[test]
fn copies_of_one_triangle_render_as_the_triangle_and_explain_lists_them() {
    let positions = vec![Vec3::new(-1.0, -1.0, 0.0), Vec3::new(1.0, -1.0, 0.0), Vec3::new(0.0, 1.0, 0.2)];
    let normals = vec![Vec3::Z; 3];
    let one = Mesh {
        positions: positions.clone(),
        normals: normals.clone(),
        texcoords: Vec::new(),
        triangles: vec![[0, 1, 2]],
        colours: Vec::new(),
    };
    // the fan's triangles: (1 2 3) (1 3 1) (1 1 2) (1 2 3) …, and a back face's copies
    let mut triangles = Vec::new();
    for _ in 0..300 {
        triangles.extend([[0, 1, 2], [0, 2, 0], [0, 0, 1]]);
    }
    let fan = Mesh { positions, normals, texcoords: Vec::new(), triangles: triangles.clone(), colours: Vec::new() };
    let reversed: Vec<[u32; 3]> = triangles.iter().map(|t| [t[0], t[2], t[1]]).collect();
    let back = Mesh { triangles: reversed.clone(), ..fan.clone() };
    let back_one = Mesh { triangles: vec![[0, 2, 1]], ..one.clone() };
    for samples in [1, 4] {
        for (a, b) in [(&one, &fan), (&back_one, &back)] {
            let scene = |m: &Mesh| {
                let mut s = Scene::framing(vec![object(m.clone(), phong::Material::default())], DVec3::Y, 64, 48);
                s.output.samples = samples;
                s
            };
            assert_eq!(render(&scene(a), &RenderOptions::default()), render(&scene(b), &RenderOptions::default()));
        }
    }
    let scene = Scene::framing(vec![object(fan, phong::Material::default())], DVec3::Y, 64, 48);
    let e = phong::explain::explain(&scene, &RenderOptions::default(), &[(32, 24)]).unwrap();
    assert_eq!(e[0].others.len(), 299, "every copy but the winner, listed as lost");
}

#[test]
fn layer_upon_layer_of_hidden_triangles_is_refused_by_the_fragments_limit() {
    // the square [-1, 1]² at distance 1 under a 90° field of view fills
    // the image's height
    let square = Mesh {
        positions: vec![
            Vec3::new(-1.0, -1.0, 0.0),
            Vec3::new(1.0, -1.0, 0.0),
            Vec3::new(1.0, 1.0, 0.0),
            Vec3::new(-1.0, 1.0, 0.0),
        ],
        normals: vec![Vec3::Z; 4],
        triangles: vec![[0, 1, 2], [0, 2, 3]],
        ..Mesh::default()
    };
    let cam = camera(DVec3::new(0.0, 0.0, 1.0), DVec3::ZERO, 90.0, 0.1, 10.0);
    let one = common::scene(64, 48, cam, vec![object(square.clone(), flat(Vec3::ONE))], vec![white_light(Vec3::Z)]);
    let covered = phong::pipeline::limits::covered_pixels(&one);
    // (the 4:3 image is 48 pixels high: the square covers 48 × 48, once)
    assert!(covered.abs_diff(48 * 48) <= 2, "{covered}");
    // the square 5,000 times over itself, in two alternating halves (which
    // the repeat check does not catch): refused, naming the limit
    let tri = square.triangles.clone();
    let layers = Mesh { triangles: (0..5000).flat_map(|_| tri.clone()).collect(), ..square };
    let mut many = one.clone();
    many.objects[0].mesh = Arc::new(layers);
    let limits = phong::Limits { fragments: 1_000_000, ..phong::Limits::default() };
    let e = phong::pipeline::limits::check_limits(&limits, &many, std::path::Path::new("layers.obj")).unwrap_err();
    assert_eq!(
        e.to_string(),
        "layers.obj: 11520000 pixels covered by the triangles, summed: expected at most 1000000 (raise with --limit fragments=N)"
    );
    assert!(phong::pipeline::limits::check_limits(&limits, &one, std::path::Path::new("one.obj")).is_ok());
}
