//! The viewer's window, headless (egui_kittest: egui's own test harness,
//! no display): toggling a term changes the image; clicking the image
//! shows that pixel's explanation.

use egui_kittest::kittest::Queryable;
use egui_kittest::Harness;
use phong::view::View;
use phong::RenderOptions;
use phong_view::App;

fn harness() -> Harness<'static, App> {
    let mut h = Harness::builder()
        .with_size(eframe::egui::Vec2::new(1400.0, 800.0))
        .build_eframe(|_cc| App::new(View::new(phong::demo::scene(320, 180), RenderOptions::default()), None));
    h.run();
    h
}

#[test]
fn toggling_a_term_changes_the_image() {
    let mut h = harness();
    let before = h.state().image().expect("an image").clone();
    assert_eq!(
        before,
        phong::render(&phong::demo::scene(320, 180), &RenderOptions::default()),
        "the first image is render's"
    );
    h.get_by_label_contains("specular  max(r·v, 0)").click();
    h.run();
    let after = h.state().image().expect("an image").clone();
    assert!(!h.state().view().options.terms.specular);
    assert_ne!(before, after, "the specular term off changes the image");
    let want = phong::render(
        &phong::demo::scene(320, 180),
        &RenderOptions {
            terms: phong::Terms::parse_list("diffuse,ambient,emissive").unwrap(),
            ..RenderOptions::default()
        },
    );
    assert_eq!(after, want, "and gives what render gives without it");
}

#[test]
fn clicking_the_image_shows_that_pixels_explanation() {
    let mut h = harness();
    let rect = h.state().image_rect().expect("the image is drawn");
    let centre = rect.center();
    h.hover_at(centre);
    h.run();
    use eframe::egui::{Event, Modifiers, PointerButton};
    for pressed in [true, false] {
        h.event(Event::PointerButton {
            pos: centre,
            button: PointerButton::Primary,
            pressed,
            modifiers: Modifiers::NONE,
        });
        h.run();
    }
    let e = h.state().view().selected.clone().expect("a pixel is explained");
    let image = h.state().image().expect("an image").clone();
    assert_eq!(e.rgb8, image.pixel(e.x, e.y));
    let (x, y) = (
        ((centre.x - rect.min.x) / rect.width() * 320.0) as u32,
        ((centre.y - rect.min.y) / rect.height() * 180.0) as u32,
    );
    assert!(e.x.abs_diff(x) <= 1 && e.y.abs_diff(y) <= 1, "({}, {}) vs ({x}, {y})", e.x, e.y);
    h.get_by_label_contains(&format!("pixel ({}, {})", e.x, e.y));
    h.get_by_label_contains("r = 2n(n·l) − l");
}

/// Types `path` in the Open box and presses Open.
fn type_and_open(h: &mut Harness<'static, App>, path: &std::path::Path) {
    h.get_by_role(eframe::egui::accesskit::Role::TextInput).scroll_to_me();
    h.run();
    h.get_by_role(eframe::egui::accesskit::Role::TextInput).click();
    h.run();
    h.get_by_role(eframe::egui::accesskit::Role::TextInput).type_text(path.to_str().unwrap());
    h.run();
    h.get_by_label("Open").scroll_to_me();
    h.run();
    h.get_by_label("Open").click();
    h.run();
}

#[test]
fn a_bad_file_opened_gives_its_one_line_error_in_the_window() {
    let mut h = harness();
    let bad = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("bad-view.obj");
    std::fs::write(&bad, "v 0 0 0\nf 1 2 3\n").unwrap();
    type_and_open(&mut h, &bad);
    // the command line's one-line error (`bad-view.obj:2: face index 2 is
    // out of range: …`), and the demo still shown
    let message = h.state().message().unwrap_or_default().to_string();
    assert!(message.contains("bad-view.obj:2: face index 2 is out of range"), "{message}");
    h.get_by_label_contains("face index 2 is out of range");
    assert!(h.state().image().is_some());
}

#[test]
fn the_open_dialog_lists_the_models_in_the_folder_of_the_file_shown() {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("dialog-folder");
    std::fs::create_dir_all(&dir).unwrap();
    let tri = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
    std::fs::write(dir.join("first.obj"), tri).unwrap();
    std::fs::write(dir.join("second.obj"), tri).unwrap();
    std::fs::write(dir.join("notes.txt"), "not a model").unwrap();
    let mut h = Harness::builder()
        .with_size(eframe::egui::Vec2::new(1400.0, 800.0))
        // egui_file's path and name boxes have no accessible names
        .with_accessibility_check(false)
        .build_eframe(|_cc| App::new(View::new(phong::demo::scene(320, 180), RenderOptions::default()), None));
    h.run();
    type_and_open(&mut h, &dir.join("first.obj"));
    assert!(h.state().message().unwrap_or_default().starts_with("opened"));
    h.get_by_label("Open…").scroll_to_me();
    h.run();
    h.get_by_label("Open…").click();
    h.run();
    h.run();
    // the dialog, in first.obj's folder, shows the models and not the rest
    h.get_by_label_contains("Open File");
    h.get_by_label_contains("second.obj");
    assert!(h.query_by_label_contains("notes.txt").is_none());
    // choosing second.obj and the dialog's Open button opens it
    h.get_by_label_contains("second.obj").click();
    h.run();
    let buttons: Vec<_> = h.get_all_by_label("Open").collect();
    assert_eq!(buttons.len(), 2, "the Open box's button and the dialog's");
    buttons[1].click();
    h.run();
    let message = h.state().message().unwrap_or_default().to_string();
    assert!(message.starts_with("opened") && message.ends_with("second.obj"), "{message}");
    assert!(h.query_by_label_contains("Open File").is_none(), "the dialog closes");
}

#[test]
fn the_ground_and_a_lights_shadow_toggle_change_the_image() {
    let mut h = harness();
    let before = h.state().image().expect("an image").clone();
    h.get_by_label("ground under the model").click();
    h.run();
    assert!(h.state().view().scene.ground.is_some(), "the ground is on");
    let grounded = h.state().image().expect("an image").clone();
    assert_ne!(before, grounded, "the ground shows");
    h.get_by_label("pcf").click();
    h.run();
    assert_eq!(h.state().view().scene.lights[0].shadow.mode, phong::lighting::ShadowMode::Pcf);
    let shadowed = h.state().image().expect("an image").clone();
    assert_ne!(grounded, shadowed, "the shadow shows");
    // what render gives for the same scene
    let mut scene = phong::demo::scene(320, 180);
    scene.lights[0].shadow.mode = phong::lighting::ShadowMode::Pcf;
    scene.set_ground(Some(phong::scene::ground::Ground { up: Some(h.state().view().orbit.up), ..Default::default() }));
    assert_eq!(shadowed, phong::render(&scene, &RenderOptions::default()), "and is render's image");
    h.get_by_label("ground under the model").click();
    h.run();
    assert!(h.state().view().scene.ground.is_none(), "the ground is off again");
}
