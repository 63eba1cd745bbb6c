//! `phong-view [SCENE.toml | MESH]`: the viewer window (the built-in demo
//! without a file).

use std::path::{Path, PathBuf};

use eframe::egui;
use phong::view::View;
use phong::RenderOptions;
use phong_view::{open, App};

fn main() -> std::process::ExitCode {
    let arg = std::env::args_os().nth(1).map(PathBuf::from);
    if arg.as_deref().is_some_and(|a| a == Path::new("--help") || a == Path::new("-h")) {
        println!("usage: phong-view [SCENE.toml | MESH]   (the built-in demo without a file)");
        return std::process::ExitCode::SUCCESS;
    }
    let (view, error) = match arg.as_deref().map(open) {
        None => (View::new(phong::demo::scene(960, 540), RenderOptions::default()), None),
        Some(Ok(v)) => (v, None),
        Some(Err(e)) => (View::new(phong::demo::scene(960, 540), RenderOptions::default()), Some(e)),
    };
    let title = match &arg {
        Some(p) if error.is_none() => format!("phong — {}", p.display()),
        _ => "phong — demo".to_string(),
    };
    let options = eframe::NativeOptions {
        viewport: egui::ViewportBuilder::default().with_title(title).with_inner_size([1360.0, 760.0]),
        ..Default::default()
    };
    let folder = arg.as_deref().and_then(Path::parent).map(Path::to_path_buf);
    let app = App::new(view, error).with_folder(folder);
    let result = eframe::run_native("phong", options, Box::new(move |_cc| Ok(Box::new(app))));
    match result {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("phong-view: cannot open a window: {e}");
            std::process::ExitCode::from(1)
        }
    }
}
