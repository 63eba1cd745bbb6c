//! The viewer's state without a window: what a drag, a pan, the wheel, a
//! reset and a click do to it.

use glam::DVec3;
use phong::view::{Orbit, View, ORBIT_DEG_PER_PIXEL, ZOOM_PER_STEP};
use phong::{demo, RenderOptions};

fn horizontal_angle_deg(a: DVec3, b: DVec3, up: DVec3) -> f64 {
    let flat = |v: DVec3| (v - up * v.dot(up)).normalize();
    flat(a).dot(flat(b)).clamp(-1.0, 1.0).acos().to_degrees()
}

#[test]
fn a_drag_of_n_pixels_orbits_by_the_stated_angle() {
    let scene = demo::scene(160, 90);
    let mut view = View::new(scene, RenderOptions::default());
    let before = view.camera();
    view.orbit(50.0, 0.0);
    let after = view.camera();
    let up = view.orbit.up;
    let turned = horizontal_angle_deg(before.eye - before.target, after.eye - after.target, up);
    assert!((turned - 50.0 * ORBIT_DEG_PER_PIXEL).abs() < 1e-9, "{turned}");
    // the distance and the elevation are kept by a horizontal drag
    assert!(((after.eye - after.target).length() - (before.eye - before.target).length()).abs() < 1e-9);
    // a vertical drag raises the eye toward up, and stops short of the pole
    view.orbit(0.0, 10.0);
    assert!((view.orbit.elevation_deg - (Orbit::of(&before).elevation_deg + 10.0 * ORBIT_DEG_PER_PIXEL)).abs() < 1e-9);
    view.orbit(0.0, 1e6);
    assert!(view.orbit.elevation_deg <= 89.0);
    let c = view.camera();
    assert!(((c.eye - c.target).normalize().dot(up)) < 1.0);
}

#[test]
fn the_wheel_zooms_and_a_pan_moves_the_target_across_the_view() {
    let mut view = View::new(demo::scene(160, 90), RenderOptions::default());
    let d = view.orbit.distance;
    view.zoom(2.0);
    assert!((view.orbit.distance - d * ZOOM_PER_STEP * ZOOM_PER_STEP).abs() < 1e-9);
    let before = view.camera();
    view.pan(10.0, 0.0);
    let after = view.camera();
    let moved = after.target - before.target;
    let f = (before.target - before.eye).normalize();
    assert!(moved.length() > 0.0 && moved.dot(f).abs() < 1e-9, "a pan stays in the view plane");
    assert!(((after.eye - after.target) - (before.eye - before.target)).length() < 1e-9, "the eye moves with it");
}

#[test]
fn the_first_image_and_a_reset_are_what_render_gives() {
    let scene = demo::scene(160, 90);
    let want = phong::render(&scene, &RenderOptions::default());
    let mut view = View::new(scene, RenderOptions::default());
    assert_eq!(view.render(), want);
    view.orbit(30.0, -12.0);
    view.zoom(1.0);
    assert_ne!(view.render(), want);
    view.reset();
    assert_eq!(view.render(), want);
}

/// A frame drawn into the last one's memory (as the viewer draws) is the
/// frame drawn afresh, whatever that memory held: another view, another
/// size, the clear colour where the fused pass or the plain path writes.
#[test]
fn a_frame_drawn_into_the_last_ones_memory_is_the_fresh_frame() {
    let mut view = View::new(demo::scene(160, 90), RenderOptions::default());
    let mut kept = view.render();
    view.orbit(40.0, 10.0);
    view.render_into(&mut kept);
    assert_eq!(kept, view.render());
    // a smaller image into the larger one's memory, then a larger again
    view.scene.output.width = 70;
    view.render_into(&mut kept);
    assert_eq!((kept.width, kept.height), (70, 90));
    assert_eq!(kept, view.render());
    view.scene.output.width = 200;
    // (Gouraud: the plain path, which clears before it draws)
    view.options.shading = Some(phong::Shading::Gouraud);
    view.render_into(&mut kept);
    assert_eq!(kept, view.render());
}

#[test]
fn a_click_explains_that_pixel_of_the_image_shown() {
    let mut view = View::new(demo::scene(160, 90), RenderOptions::default());
    view.orbit(20.0, 5.0);
    let image = view.render();
    let e = view.click(80, 45).expect("inside").clone();
    assert_eq!(e.rgb8, image.pixel(80, 45));
    let f = e.fragment.expect("the sphere is at the centre");
    assert_eq!(f.computed_rgb8, e.rgb8);
    assert!(view.selected.is_some());
    assert!(view.click(160, 0).is_err());
}

/// "Save scene": the state written as a scene file that reads back to the
/// same image, byte for byte, after orbiting, zooming and editing.
#[test]
fn a_saved_scene_renders_the_image_shown() {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("view-save");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    // a textured sphere (OBJ) and a checker texture (PNG)
    let sphere = demo::uv_sphere(24, 48);
    let mut obj = String::new();
    for (p, (n, t)) in sphere.positions.iter().zip(sphere.normals.iter().zip(&sphere.texcoords)) {
        obj += &format!("v {} {} {}\nvn {} {} {}\nvt {} {}\n", p.x, p.y, p.z, n.x, n.y, n.z, t.x, t.y);
    }
    for t in &sphere.triangles {
        let [a, b, c] = t.map(|i| i + 1);
        obj += &format!("f {a}/{a}/{a} {b}/{b}/{b} {c}/{c}/{c}\n");
    }
    std::fs::write(dir.join("s.obj"), obj).unwrap();
    let mut png = image::RgbImage::new(16, 16);
    for (x, y, px) in png.enumerate_pixels_mut() {
        *px = if (x / 4 + y / 4) % 2 == 0 { image::Rgb([220, 90, 30]) } else { image::Rgb([240, 240, 230]) };
    }
    png.save(dir.join("c.png")).unwrap();
    std::fs::write(
        dir.join("scene.toml"),
        "[output]\nwidth = 96\nheight = 64\nbackground = [0.1, 0.1, 0.1]\n[camera]\neye = [0, 0.5, 3.5]\ntarget = [0, 0, 0]\n\
         [[object]]\nmesh = \"s.obj\"\ndiffuse_texture = \"c.png\"\nshininess = 24.0\n\
         [[light]]\ndirection = [0.4, 0.8, 0.6]\n[[light]]\nkind = \"spot\"\nposition = [1, 2, 2]\ndirection = [-0.4, -0.7, -0.6]\ninner_deg = 12\nouter_deg = 33\n",
    )
    .unwrap();
    let scene = phong::load::scene(&dir.join("scene.toml")).expect("the scene loads");
    let mut view = View::new(scene, RenderOptions::default());
    view.orbit(37.0, -11.0);
    view.zoom(1.5);
    view.pan(3.0, -2.0);
    view.scene.lights[0].direction = glam::Vec3::new(-0.3, 0.7, 0.648).normalize();
    view.scene.objects[0].material.shininess = 61.7;
    view.scene.objects[0].material.specular = glam::Vec3::new(0.31, 0.29, 0.4);
    view.scene.objects[0].options.two_sided = true;
    view.scene.output.transform.exposure = 1.3;
    let shown = view.render();
    let text = view.scene_toml().expect("the format can name everything here");
    std::fs::write(dir.join("saved.toml"), &text).unwrap();
    let again = phong::load::scene(&dir.join("saved.toml")).unwrap_or_else(|e| panic!("{e}\n{text}"));
    let rendered = phong::render(&again, &RenderOptions::default());
    let differ = shown.rgb.chunks(3).zip(rendered.rgb.chunks(3)).filter(|(a, b)| a != b).count();
    assert_eq!(differ, 0, "{differ} pixels differ\n{text}");
    // the demo's meshes are built in: refused without companion files,
    // with what stands in the way
    let err = View::new(demo::scene(32, 18), RenderOptions::default()).scene_toml().unwrap_err();
    assert!(err.contains("not from a file"), "{err}");
}

/// Save scene never refuses: every shared model (where ../shared is
/// there) and scene, and the demo, after an orbit and light and material
/// edits, saved with its companions beside it, render the image shown.
#[test]
fn save_scene_round_trips_every_model_and_the_demo() {
    use phong::scene::source::{self, Source, SourceOptions};
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("view-save-all");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let mut sources = vec![Source::Demo];
    let assets = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/assets");
    if let Ok(folders) = std::fs::read_dir(&assets) {
        let mut files: Vec<std::path::PathBuf> = folders
            .flatten()
            .filter_map(|f| std::fs::read_dir(f.path()).ok())
            .flatten()
            .flatten()
            .map(|f| f.path())
            .collect();
        files.sort();
        for f in files {
            let ext = f.extension().and_then(|e| e.to_str()).unwrap_or("").to_ascii_lowercase();
            if matches!(ext.as_str(), "obj" | "gltf" | "glb" | "stl" | "ply" | "toml") {
                sources.push(Source::Path(f));
            }
        }
    }
    let options = SourceOptions { size: Some((96, 64)), ..Default::default() };
    for (k, src) in sources.iter().enumerate() {
        let scene = source::load(src, &options).unwrap_or_else(|e| panic!("{k}: {e}"));
        let mut view = View::new(scene, RenderOptions::default());
        view.orbit(23.0, 9.0);
        view.scene.lights[0].direction = glam::Vec3::new(-0.3, 0.7, 0.648).normalize();
        view.scene.objects[0].material.shininess = 17.5;
        view.scene.objects[0].material.diffuse = glam::Vec3::new(0.7, 0.3, 0.2);
        let shown = view.render();
        let path = dir.join(format!("saved{k}.toml"));
        let text = view
            .scene_toml_with(&mut phong::scene::write::Folder::beside(&path))
            .unwrap_or_else(|e| panic!("{k} ({src:?}): refused: {e}"));
        std::fs::write(&path, &text).unwrap();
        let again = phong::load::scene(&path).unwrap_or_else(|e| panic!("{k}: {e}\n{text}"));
        let rendered = phong::render(&again, &RenderOptions::default());
        assert!(shown.rgb == rendered.rgb, "{k} ({src:?}): the saved scene renders another image\n{text}");
    }
}

/// "Frame": from wherever the orbit went, the model fills 90 % of the
/// image along its wider axis, as a model opens.
#[test]
fn frame_fills_the_image_as_a_model_opens() {
    let mesh = std::sync::Arc::new(demo::uv_sphere(24, 48));
    let object =
        phong::scene::Object::new(mesh, glam::DMat4::from_scale(DVec3::new(2.0, 1.0, 1.0)), Default::default(), None);
    let scene = phong::Scene::framing(vec![object], DVec3::Y, 160, 90);
    let mut view = View::new(scene, RenderOptions::default());
    view.orbit(60.0, 25.0);
    view.zoom(3.0);
    view.frame();
    let image = view.render();
    let background = image.pixel(0, 0);
    let (mut lo, mut hi) = ((u32::MAX, u32::MAX), (0, 0));
    for y in 0..90 {
        for x in 0..160 {
            if image.pixel(x, y) != background {
                (lo, hi) = ((lo.0.min(x), lo.1.min(y)), (hi.0.max(x), hi.1.max(y)));
            }
        }
    }
    let (w, h) = ((hi.0 - lo.0 + 1) as f64 / 160.0, (hi.1 - lo.1 + 1) as f64 / 90.0);
    assert!((w.max(h) - 0.9).abs() < 0.03, "fills {w:.3} × {h:.3}");
    assert!(w <= 0.92 && h <= 0.92, "fills {w:.3} × {h:.3}");
}
