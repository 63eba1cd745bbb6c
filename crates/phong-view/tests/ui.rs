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

#[test]
fn a_bad_file_opened_gives_its_one_line_error_in_the_window() {
    let mut h = harness();
    let bad = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("bad-view.obj");
    std::fs::write(&bad, "v 0 0 0\nf 1 2 3\n").unwrap();
    h.get_by_role(eframe::egui::accesskit::Role::TextInput).scroll_to_me();
    h.run();
    h.get_by_role(eframe::egui::accesskit::Role::TextInput).click();
    h.run();
    h.get_by_role(eframe::egui::accesskit::Role::TextInput).type_text(bad.to_str().unwrap());
    h.run();
    h.get_by_label("Open").scroll_to_me();
    h.run();
    h.get_by_label("Open").click();
    h.run();
    // the command line's one-line error (`bad-view.obj:2: face index 2 is
    // out of range: …`), and the demo still shown
    let message = h.state().message().unwrap_or_default().to_string();
    assert!(message.contains("bad-view.obj:2: face index 2 is out of range"), "{message}");
    h.get_by_label_contains("face index 2 is out of range");
    assert!(h.state().image().is_some());
}
