//! A renderer keeps the last frame's vertex stage, setup and bins while
//! only lights, materials, textures or terms change (Phong and flat
//! shading read none of them there): after every kind of change, the frame
//! it draws is byte for byte a fresh renderer's, and it keeps the geometry
//! exactly when nothing the geometry reads changed.

use std::sync::Arc;

use glam::{DMat4, DVec3, Vec3};
use phong::lighting::{LightKind, ShadowMode};
use phong::{demo, Cull, RenderOptions, Renderer, Shading, Terms};

#[test]
fn a_kept_frame_is_a_fresh_frame_after_every_kind_of_change() {
    let mut scene = demo::scene(160, 96);
    let mut options = RenderOptions::default();
    let mut r = Renderer::default();
    let mut check = |scene: &phong::Scene, options: &RenderOptions, keeps: bool, what: &str| {
        let before = r.kept_geometry_frames;
        let kept = r.render(scene, options);
        let fresh = Renderer::default().render(scene, options);
        assert!(kept.rgb == fresh.rgb, "{what}: the kept frame differs from a fresh one");
        assert_eq!(r.kept_geometry_frames - before, keeps as usize, "{what}: kept the geometry or not");
    };
    check(&scene, &options, false, "the first frame");
    check(&scene, &options, true, "the same frame again");
    scene.lights[0].direction = Vec3::new(-0.5, 0.8, 0.3).normalize();
    check(&scene, &options, true, "a light turned");
    scene.objects[0].material.diffuse = Vec3::new(0.2, 0.7, 0.3);
    scene.objects[0].material.shininess = 5.0;
    check(&scene, &options, true, "a material edited");
    options.terms = Terms::only("specular").unwrap();
    check(&scene, &options, true, "the terms");
    options.terms = Terms::ALL;
    check(&scene, &options, true, "the terms back");
    for o in &mut scene.objects {
        o.texture = None;
    }
    check(&scene, &options, true, "the textures hidden");
    scene.lights[0].kind = LightKind::Point;
    scene.lights[0].position = Vec3::new(1.0, 2.0, 2.0);
    check(&scene, &options, true, "a point light (the fragments' w)");
    scene.lights[0].shadow.mode = ShadowMode::Pcf;
    check(&scene, &options, true, "a shadow");
    scene.camera.eye += DVec3::new(0.3, -0.1, 0.2);
    check(&scene, &options, false, "the camera moved");
    scene.objects[0].world = DMat4::from_rotation_y(0.4) * scene.objects[0].world;
    check(&scene, &options, false, "an object turned");
    let mesh = Arc::make_mut(&mut scene.objects[0].mesh);
    for p in &mut mesh.positions {
        *p *= 1.1;
    }
    check(&scene, &options, false, "a mesh changed in place");
    scene.objects[0].options.cull = Cull::Back;
    check(&scene, &options, false, "culling");
    scene.objects[0].options.shading = Shading::Gouraud;
    check(&scene, &options, false, "Gouraud: the vertex stage lights");
    scene.lights[0].diffuse = Vec3::new(0.5, 0.5, 1.0);
    check(&scene, &options, false, "Gouraud, a light changed");
    scene.objects[0].options.shading = Shading::Flat;
    check(&scene, &options, false, "flat");
    scene.lights[0].diffuse = Vec3::ONE;
    check(&scene, &options, true, "flat, a light changed");
    scene.objects[1].maps.opacity = Some(Arc::new(phong::texture::Opacity { factor: 0.5, alpha: None }));
    check(&scene, &options, false, "an object blended");
    scene.objects[1].material.diffuse = Vec3::new(0.9, 0.9, 0.1);
    check(&scene, &options, true, "a blended object's material");
    scene.output.samples = 4;
    check(&scene, &options, false, "multisampling");
    scene.output.width = 120;
    check(&scene, &options, false, "the size");
    options.shading = Some(Shading::Phong);
    check(&scene, &options, false, "--shading");
}
