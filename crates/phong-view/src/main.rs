//! `phong-view [SCENE.toml | MESH]`: the viewer window (the built-in demo
//! without a file).

use std::path::{Path, PathBuf};

use clap::Parser;
use eframe::egui;
use phong::view::View;
use phong::RenderOptions;
use phong_view::{open_with, App};

/// phong's viewer: turn the model, move the light, click a pixel to see why
/// it has its colour
#[derive(Parser)]
#[command(name = "phong-view", version)]
struct Args {
    /// Scene file or mesh file (the built-in demo without one)
    input: Option<PathBuf>,
    /// Where the viewer starts
    #[command(flatten)]
    look: phong::scene::args::LookArgs,
    /// Render on the cpu (phong's pipeline) or the gpu (the chapter's shaders through wgpu)
    #[arg(long, default_value = "cpu", value_parser = ["cpu", "gpu"])]
    backend: String,
}

fn main() -> std::process::ExitCode {
    let args = Args::parse();
    let look = match (args.look.look(), args.look.size()) {
        (Ok(look), Ok(size)) => (look, size),
        (Err(e), _) | (_, Err(e)) => {
            eprintln!("phong-view: {e}");
            return std::process::ExitCode::from(2);
        }
    };
    let arg = args.input;
    let demo = || {
        let (w, h) = look.1.unwrap_or((960, 540));
        let mut scene = phong::demo::scene(w, h);
        look.0.apply(&mut scene, false);
        View::new(scene, RenderOptions::default())
    };
    let (mut view, mut error) = match arg.as_deref().map(|p| open_with(p, &look.0, look.1)) {
        None => (demo(), None),
        Some(Ok(v)) => (v, None),
        Some(Err(e)) => (demo(), Some(e)),
    };
    if args.backend == "gpu" {
        // no adapter: said in the panel, and the CPU renders
        match phong_gpu::Gpu::new() {
            Ok(gpu) => view.set_backend(Box::new(gpu)),
            Err(e) => error = error.or(Some(e.to_string())),
        }
    }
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
