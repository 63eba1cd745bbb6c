//! The built-in demo scene, made in code so the program needs no file: a
//! checkered sphere inside a glowing striped ring, lit so that each of the
//! four terms shows (`phong terms` on it gives the chapter's figure).

use std::f32::consts::PI;
use std::sync::Arc;

use glam::{DMat4, DVec3, Vec2, Vec3};

use crate::lighting::{Light, Material};
use crate::mesh::Mesh;
use crate::scene::{Camera, Object, Output, Scene};
use crate::texture::Texture;

/// A unit sphere of `stacks` × `slices` quads, with exact normals and
/// texture coordinates (u around, v from the south pole up).
pub fn uv_sphere(stacks: u32, slices: u32) -> Mesh {
    let mut m = Mesh::default();
    for i in 0..=stacks {
        let theta = PI * i as f32 / stacks as f32; // from the north pole
        for j in 0..=slices {
            let phi = 2.0 * PI * j as f32 / slices as f32;
            let p = Vec3::new(theta.sin() * phi.sin(), theta.cos(), theta.sin() * phi.cos());
            m.positions.push(p);
            m.normals.push(p);
            m.texcoords.push(Vec2::new(j as f32 / slices as f32, 1.0 - i as f32 / stacks as f32));
        }
    }
    let row = slices + 1;
    for i in 0..stacks {
        for j in 0..slices {
            let (a, b, c, d) = (i * row + j, (i + 1) * row + j, (i + 1) * row + j + 1, i * row + j + 1);
            m.triangles.push([a, b, c]);
            m.triangles.push([a, c, d]);
        }
    }
    m
}

/// A torus around the y axis: ring radius `big`, tube radius `small`.
pub fn torus(big: f32, small: f32, around: u32, tube: u32) -> Mesh {
    let mut m = Mesh::default();
    for i in 0..=around {
        let u = 2.0 * PI * i as f32 / around as f32;
        for j in 0..=tube {
            let v = 2.0 * PI * j as f32 / tube as f32;
            let n = Vec3::new(v.cos() * u.cos(), v.sin(), -v.cos() * u.sin());
            let centre = Vec3::new(u.cos(), 0.0, -u.sin()) * big;
            m.positions.push(centre + n * small);
            m.normals.push(n);
            m.texcoords.push(Vec2::new(i as f32 / around as f32 * 8.0, j as f32 / tube as f32));
        }
    }
    let row = tube + 1;
    for i in 0..around {
        for j in 0..tube {
            let (a, b, c, d) = (i * row + j, (i + 1) * row + j, (i + 1) * row + j + 1, i * row + j + 1);
            m.triangles.push([a, b, c]);
            m.triangles.push([a, c, d]);
        }
    }
    m
}

/// A `size`² texture of `n` × `n` checks in two colours.
pub fn checker(size: u32, n: u32, a: [u8; 3], b: [u8; 3]) -> Texture {
    let mut rgba = Vec::with_capacity((size * size * 4) as usize);
    for y in 0..size {
        for x in 0..size {
            let c = if (x * n / size + y * n / size).is_multiple_of(2) { a } else { b };
            rgba.extend_from_slice(&[c[0], c[1], c[2], 255]);
        }
    }
    Texture::from_rgba8_top_down(size, size, &rgba).unwrap_or_else(|| Texture::solid(a))
}

/// The demo scene at `width` × `height`.
pub fn scene(width: u32, height: u32) -> Scene {
    let sphere = Object {
        mesh: Arc::new(uv_sphere(64, 128)),
        world: DMat4::IDENTITY,
        material: Material {
            specular: Vec3::splat(0.6),
            ambient: Vec3::splat(0.3),
            shininess: 40.0,
            ..Material::default()
        },
        texture: Some(Arc::new(checker(256, 8, [230, 140, 40], [245, 235, 215]))),
        options: Default::default(),
        maps: Default::default(),
        source: Some("demo: sphere".into()),
        texture_source: None,
        material_name: None,
        part: None,
    };
    let ring = Object {
        mesh: Arc::new(torus(1.55, 0.18, 128, 32)),
        world: DMat4::from_rotation_x(0.45) * DMat4::from_rotation_z(-0.25),
        material: Material {
            specular: Vec3::splat(0.8),
            ambient: Vec3::splat(0.3),
            emissive: Vec3::new(0.0, 0.12, 0.2),
            shininess: 80.0,
            ..Material::default()
        },
        texture: Some(Arc::new(checker(64, 2, [40, 90, 200], [200, 210, 230]))),
        options: Default::default(),
        maps: Default::default(),
        source: Some("demo: ring".into()),
        texture_source: None,
        material_name: None,
        part: None,
    };
    Scene {
        ground: None,
        notes: Vec::new(),
        output: Output::new(width, height, Vec3::new(0.08, 0.08, 0.1)),
        camera: Camera {
            eye: DVec3::new(0.0, 1.1, 5.2),
            target: DVec3::new(0.0, -0.05, 0.0),
            up: DVec3::Y,
            fov_y_deg: 40.0,
            near: 1.0,
            far: 20.0,
            intrinsics: None,
        },
        objects: vec![sphere, ring],
        lights: vec![Light {
            direction: Vec3::new(0.55, 0.65, 0.52).normalize(),
            diffuse: Vec3::splat(1.0),
            specular: Vec3::splat(1.0),
            ambient: Vec3::splat(0.25),
            ..Light::default()
        }],
    }
}
