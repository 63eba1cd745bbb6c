#![no_main]
//! The renderer on arbitrary triangles: the bytes are read as f32 (NaN,
//! infinities, huge and tiny values all occur) for a camera and a mesh;
//! the fused pass is held to the general path's bytes.

use std::sync::Arc;

use glam::{DVec3, Vec2, Vec3};
use phong::{Material, Mesh, RenderOptions};

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    let floats: Vec<f32> = data.chunks_exact(4).map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]])).collect();
    if floats.len() < 8 + 9 {
        return;
    }
    let (head, rest) = floats.split_at(8);
    let n = rest.len() / 8; // position, normal, uv per vertex
    let mut mesh = Mesh::default();
    for v in rest.chunks_exact(8) {
        mesh.positions.push(Vec3::new(v[0], v[1], v[2]));
        mesh.normals.push(Vec3::new(v[3], v[4], v[5]));
        mesh.texcoords.push(Vec2::new(v[6], v[7]));
    }
    // triangles from the low bits of the data, so indices are in range
    mesh.triangles = data.chunks(3).take(64).map(|c| [0, 1, 2].map(|k| c.get(k).copied().unwrap_or(0) as u32 % n as u32)).collect();
    let material = Material { shininess: head[7], ..Material::default() };
    let object = phong::scene::Object {
        mesh: Arc::new(mesh),
        world: glam::DMat4::IDENTITY,
        material,
        texture: Some(Arc::new(phong::demo::checker(8, 2, [255, 0, 0], [0, 0, 255]))),
        options: Default::default(),
        maps: Default::default(),
        source: None,
        texture_source: None,
        material_name: None,
        part: None,
    };
    let mut scene = phong::scene::Scene::framing(vec![object], DVec3::Y, 24, 16);
    scene.camera.eye = DVec3::new(head[0] as f64, head[1] as f64, head[2] as f64);
    scene.lights[0].direction = Vec3::new(head[3], head[4], head[5]);
    if head[6].is_finite() && head[6] > 0.0 {
        scene.camera.near = (head[6] as f64).min(scene.camera.far * 0.5);
    }
    // the fused pass and the stages one by one give the same bytes
    let fused = phong::render(&scene, &RenderOptions::default());
    let mut general = phong::Renderer::default();
    general.general_path_only = true;
    let general = general.render(&scene, &RenderOptions::default());
    assert!(fused.rgb == general.rgb, "the fused pass and the general path differ");
});
