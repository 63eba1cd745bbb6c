//! An OBJ's MTL materials: each `usemtl` group is drawn as the same group
//! would be alone in an OBJ file with the MTL's values as scene keys, byte
//! for byte; the scene's keys override the MTL's one by one; `mtl = false`
//! ignores it; what cannot be found is a note, what is malformed an error
//! naming its line.

use std::fmt::Write;
use std::path::{Path, PathBuf};

use phong::{load, render, RenderOptions};

fn dir(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join("mtl").join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The groups of the test file: (material, quad's column); `None` is the
/// faces before any `usemtl`. `red` comes twice: one draw call, its faces
/// in the file's order.
const GROUPS: [(Option<&str>, i32); 6] =
    [(None, 0), (Some("red"), 1), (Some("textured"), 2), (Some("matte"), 3), (Some("lost"), 4), (Some("red"), 5)];

const MTL: &str = "# materials\n\
newmtl red\nKa 0.25 0 0\nKd 0.75 0.125 0.0625\nKs 0.5 0.5 0.25\nKe 0 0.0625 0\nNs 12\nillum 2\n\n\
newmtl textured\nmap_Kd checker.png\nKs 0.25\nNs 64\n\n\
newmtl matte\nKd 0.5 0.5 0.875\nKs 1 1 1\nillum 1\n\n\
newmtl lost\nKd 0.25 0.75 0.5\nmap_Kd missing.png\n";

/// The scene keys that give each material's values (what the MTL says).
fn keys(material: Option<&str>) -> &'static str {
    match material {
        None => "",
        Some("red") => {
            "ambient = [0.25, 0, 0]\ndiffuse = [0.75, 0.125, 0.0625]\nspecular = [0.5, 0.5, 0.25]\n\
             emissive = [0, 0.0625, 0]\nshininess = 12\n"
        }
        Some("textured") => "diffuse_texture = \"checker.png\"\nspecular = [0.25, 0.25, 0.25]\nshininess = 64\n",
        Some("matte") => "diffuse = [0.5, 0.5, 0.875]\nspecular = [0, 0, 0]\n",
        Some("lost") => "diffuse = [0.25, 0.75, 0.5]\n",
        _ => unreachable!(),
    }
}

/// One quad at column `c`, facing +z, tilted so that the terms differ
/// across it; its vertices numbered from `first`.
fn quad(out: &mut String, c: i32, first: usize) {
    let x = c as f32 * 1.1 - 3.0;
    for (dx, dy, u, v) in [(0.0, 0.0, 0.0, 0.0), (1.0, 0.0, 1.0, 0.0), (1.0, 1.0, 1.0, 1.0), (0.0, 1.0, 0.0, 1.0)] {
        let _ =
            writeln!(out, "v {} {} {}\nvt {u} {v}\nvn {} {} 1", x + dx, dy - 0.5, 0.3 * dx, 0.2 * dx - 0.1, 0.3 * dy);
    }
    let k = first;
    let _ = writeln!(out, "f {0}/{0}/{0} {1}/{1}/{1} {2}/{2}/{2} {3}/{3}/{3}", k, k + 1, k + 2, k + 3);
}

/// The folder: `groups.obj` (every group, `mtllib m.mtl`), `m.mtl`,
/// `checker.png`, and `part-NAME.obj` per material with its faces alone.
fn folder(name: &str) -> PathBuf {
    let d = dir(name);
    std::fs::write(d.join("m.mtl"), MTL).unwrap();
    let img = image::RgbImage::from_fn(4, 4, |x, y| {
        image::Rgb([(x * 60 + 10) as u8, (y * 70) as u8, 200 - (x * y) as u8 * 9])
    });
    img.save(d.join("checker.png")).unwrap();
    let mut all = String::from("mtllib m.mtl\n");
    let mut n = 1;
    for (material, column) in GROUPS {
        if let Some(m) = material {
            let _ = writeln!(all, "usemtl {m}");
        }
        quad(&mut all, column, n);
        n += 4;
    }
    std::fs::write(d.join("groups.obj"), &all).unwrap();
    for material in [None, Some("red"), Some("textured"), Some("matte"), Some("lost")] {
        let mut part = String::new();
        let mut n = 1;
        for (_, column) in GROUPS.iter().filter(|g| g.0 == material) {
            quad(&mut part, *column, n);
            n += 4;
        }
        std::fs::write(d.join(format!("part-{}.obj", material.unwrap_or("none"))), part).unwrap();
    }
    d
}

fn scene_text(objects: &str) -> String {
    format!(
        "[output]\nwidth = 160\nheight = 48\n[camera]\neye = [0.3, 0.4, 4.5]\ntarget = [0.3, 0, 0]\nfov_y_deg = 30\n\
         {objects}[[light]]\ndirection = [0.3, 0.5, 1]\nambient = [0.5, 0.5, 0.5]\n"
    )
}

fn render_scene(d: &Path, name: &str, text: &str) -> (Vec<u8>, phong::Scene) {
    let path = d.join(name);
    std::fs::write(&path, text).unwrap();
    let scene = load::scene(&path).unwrap_or_else(|e| panic!("{name}: {e}"));
    (render(&scene, &RenderOptions::default()).rgb, scene)
}

/// Each material's part alone: the MTL's values as keys, those that
/// `extra` sets replaced by its.
fn split_scene(extra: &str) -> String {
    let replaced: Vec<&str> = extra.lines().filter_map(|l| l.split(" =").next()).collect();
    let mut objects = String::new();
    for material in [None, Some("red"), Some("textured"), Some("matte"), Some("lost")] {
        let file = format!("part-{}.obj", material.unwrap_or("none"));
        let kept: String = keys(material)
            .lines()
            .filter(|l| !replaced.iter().any(|k| l.starts_with(&format!("{k} ="))))
            .map(|l| format!("{l}\n"))
            .collect();
        let _ = write!(objects, "[[object]]\nmesh = \"{file}\"\n{kept}{extra}");
    }
    scene_text(&objects)
}

#[test]
fn usemtl_groups_render_as_the_same_groups_alone_with_the_mtl_values_as_keys() {
    let d = folder("groups");
    let (joined, scene) = render_scene(&d, "joined.toml", &scene_text("[[object]]\nmesh = \"groups.obj\"\n"));
    let (split, _) = render_scene(&d, "split.toml", &split_scene(""));
    assert_eq!(scene.objects.len(), 5, "one draw call per material");
    assert!(joined == split, "the usemtl groups differ from the split files");
    // and the materials did change the picture: not the default grey
    let (grey, _) = render_scene(&d, "grey.toml", &scene_text("[[object]]\nmesh = \"groups.obj\"\nmtl = false\n"));
    assert!(grey != joined);
    let names: Vec<Option<&str>> = scene.objects.iter().map(|o| o.material_name.as_deref()).collect();
    assert_eq!(names, [None, Some("red"), Some("textured"), Some("matte"), Some("lost")]);
}

#[test]
fn a_missing_texture_or_library_is_a_note_naming_it() {
    let d = folder("missing");
    let (_, scene) = render_scene(&d, "joined.toml", &scene_text("[[object]]\nmesh = \"groups.obj\"\n"));
    let notes = scene.notes.join("\n");
    assert!(notes.contains("m.mtl:22: texture missing.png not found: material lost"), "{notes}");
    assert_eq!(scene.notes.len(), 1, "{notes}");
    let obj = std::fs::read_to_string(d.join("groups.obj")).unwrap().replace("mtllib m.mtl", "mtllib gone.mtl");
    std::fs::write(d.join("gone.obj"), obj).unwrap();
    let file = load::mesh(&d.join("gone.obj")).unwrap();
    let notes = file.notes.join("\n");
    assert!(notes.contains("gone.obj:1: material library gone.mtl not found"), "{notes}");
    assert!(notes.contains("materials red, textured, matte and 1 more not in its material libraries"), "{notes}");
    // (all drawn with the defaults: one part)
    assert!(file.parts.len() == 1 && file.parts[0].mtl.is_none());
    assert_eq!(file.notes.len(), 2, "{notes}");
}

#[test]
fn scene_keys_override_the_mtl_key_by_key() {
    let d = folder("override");
    let extra = "diffuse = [0, 1, 0]\nshininess = 3\n";
    let (joined, _) =
        render_scene(&d, "joined.toml", &scene_text(&format!("[[object]]\nmesh = \"groups.obj\"\n{extra}")));
    let text = split_scene(extra);
    let (split, _) = render_scene(&d, "split.toml", &text);
    assert!(joined == split, "scene keys do not override the MTL as keys of the parts would:\n{text}");
}

#[test]
fn mtl_false_draws_the_file_as_if_it_named_no_library() {
    let d = folder("off");
    let (off, scene) = render_scene(&d, "off.toml", &scene_text("[[object]]\nmesh = \"groups.obj\"\nmtl = false\n"));
    assert_eq!(scene.objects.len(), 1);
    assert!(scene.notes.is_empty(), "{:?}", scene.notes);
    let plain: String = std::fs::read_to_string(d.join("groups.obj"))
        .unwrap()
        .lines()
        .filter(|l| !l.starts_with("mtllib") && !l.starts_with("usemtl"))
        .map(|l| format!("{l}\n"))
        .collect();
    std::fs::write(d.join("plain.obj"), plain).unwrap();
    let (plain, _) = render_scene(&d, "plain.toml", &scene_text("[[object]]\nmesh = \"plain.obj\"\n"));
    assert!(off == plain);
}

#[test]
fn the_diffuse_map_is_multiplied_by_kd() {
    let d = folder("kd");
    std::fs::write(d.join("kd.mtl"), "newmtl t\nKd 0.5 1 0.25\nmap_Kd checker.png\n").unwrap();
    let obj = std::fs::read_to_string(d.join("part-textured.obj")).unwrap();
    std::fs::write(d.join("kd.obj"), format!("mtllib kd.mtl\nusemtl t\n{obj}")).unwrap();
    let mut img = image::open(d.join("checker.png")).unwrap().into_rgb8();
    for p in img.pixels_mut() {
        for (c, f) in p.0.iter_mut().zip([0.5f32, 1.0, 0.25]) {
            *c = ((*c as f32 / 255.0 * f) * 255.0 + 0.5) as u8;
        }
    }
    img.save(d.join("times-kd.png")).unwrap();
    let (a, _) = render_scene(&d, "a.toml", &scene_text("[[object]]\nmesh = \"kd.obj\"\n"));
    let (b, _) = render_scene(
        &d,
        "b.toml",
        &scene_text("[[object]]\nmesh = \"part-textured.obj\"\ndiffuse_texture = \"times-kd.png\"\n"),
    );
    assert!(a == b);
}

#[test]
fn a_malformed_mtl_is_an_error_naming_its_line() {
    let d = folder("bad");
    std::fs::write(d.join("m.mtl"), "newmtl red\nKd 1 0\n").unwrap();
    let e = load::mesh(&d.join("groups.obj")).unwrap_err().to_string();
    assert!(e.contains("m.mtl:2: malformed `Kd`"), "{e}");
}

#[test]
fn explain_names_the_material() {
    let d = folder("explain");
    let (_, scene) = render_scene(&d, "joined.toml", &scene_text("[[object]]\nmesh = \"groups.obj\"\n"));
    // a pixel on the matte quad (column 3): find one its object covers
    let options = RenderOptions::default();
    let pixels: Vec<(u32, u32)> = (0..160).map(|x| (x, 24)).collect();
    let e = phong::explain::explain(&scene, &options, &pixels).unwrap();
    let materials: Vec<&str> = e.iter().filter_map(|e| e.fragment.as_ref()?.material.as_deref()).collect();
    assert!(materials.contains(&"matte") && materials.contains(&"red"), "{materials:?}");
    let text = phong::explain::text::table(&e[80], false);
    assert!(text.contains(", material "), "{text}");
}

#[test]
fn more_materials_than_draw_calls_can_hold_are_refused_quickly() {
    let d = dir("many");
    let n = phong::load::mtl::MAX_MATERIALS + 1;
    let mut mtl = String::new();
    let mut obj = String::from("mtllib many.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\n");
    for i in 0..n {
        mtl += &format!("newmtl m{i}\nKd 0.5 0.5 0.5\n");
        obj += &format!("usemtl m{i}\nf 1 2 3\n");
    }
    std::fs::write(d.join("many.mtl"), mtl).unwrap();
    std::fs::write(d.join("many.obj"), &obj).unwrap();
    let e = load::mesh(&d.join("many.obj")).unwrap_err().to_string();
    assert!(e.contains("more than 4096 materials used"), "{e}");
    // materials no library defines are one part, said in one note
    std::fs::write(d.join("undefined.obj"), obj.replace("mtllib many.mtl", "mtllib none.mtl")).unwrap();
    let file = load::mesh(&d.join("undefined.obj")).unwrap();
    assert_eq!((file.parts.len(), file.notes.len()), (1, 2), "{:?}", file.notes);
}

#[test]
fn a_saved_scene_names_each_part_of_the_file_and_keeps_its_edits() {
    let d = folder("save");
    let (_, scene) = render_scene(&d, "joined.toml", &scene_text("[[object]]\nmesh = \"groups.obj\"\n"));
    let mut view = phong::view::View::new(scene, RenderOptions::default());
    view.orbit(15.0, 5.0);
    view.scene.objects[3].material.diffuse = glam::Vec3::new(0.9, 0.1, 0.4); // matte
    view.scene.objects[1].material.shininess = 3.5; // red
    let shown = view.render();
    let path = d.join("saved.toml");
    let text = view.scene_toml_with(&mut phong::scene::write::Folder::beside(&path)).unwrap();
    std::fs::write(&path, &text).unwrap();
    for k in 0..5 {
        assert!(text.contains(&format!("part = {k}\n")), "{text}");
    }
    assert!(!text.contains(".ply") && !text.contains(".png"), "the parts are named, not copied:\n{text}");
    let again = load::scene(&path).unwrap_or_else(|e| panic!("{e}\n{text}"));
    assert!(render(&again, &RenderOptions::default()).rgb == shown.rgb, "{text}");
    // one part by its name, and one that is not there
    let (_, one) = render_scene(&d, "one.toml", &scene_text("[[object]]\nmesh = \"groups.obj\"\npart = \"matte\"\n"));
    assert_eq!(one.objects.len(), 1);
    assert_eq!(one.objects[0].material_name.as_deref(), Some("matte"));
    std::fs::write(d.join("bad.toml"), scene_text("[[object]]\nmesh = \"groups.obj\"\npart = 9\n")).unwrap();
    let e = load::scene(&d.join("bad.toml")).unwrap_err().to_string();
    assert!(e.contains("part = 9") && e.contains("expected one of 0, 1 (red), 2 (textured)"), "{e}");
}
