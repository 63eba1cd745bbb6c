//! phong's viewer: a window over `phong::view::View`. Drag to turn the model,
//! right- or middle-drag (or shift-drag) to pan, the wheel to zoom; click a
//! pixel to be told why it has its colour, with n, l, r and v drawn from
//! that surface point. Everything the window does is a call on the View
//! (tested without a window in `crates/phong/tests/view.rs`); this file only
//! draws it and turns mouse and keys into those calls.

use std::path::{Path, PathBuf};
#[cfg(not(target_arch = "wasm32"))]
use std::time::Instant;
#[cfg(target_arch = "wasm32")]
use web_time::Instant;

use eframe::egui::{self, Color32, Key, Pos2, Sense, Stroke, TextureHandle, TextureOptions, Vec2};
use glam::{DVec4, Vec3};
use phong::lighting::ShadowMode;
use phong::options::Shading;
use phong::view::View;
use phong::{Framebuffer, RenderOptions, Terms};

/// How long [`App::bench`] renders before it times frames.
pub const BENCH_WARM_UP: std::time::Duration = std::time::Duration::from_millis(500);

/// A scene file or a mesh file, framed at the viewer's size.
pub fn open(path: &Path) -> Result<View, String> {
    open_with(path, &phong::scene::look::Look::default(), None)
}

/// The file to open among `files` (a web page's picked or dropped files): a
/// scene file first, then a glTF or GLB, then any other mesh.
pub fn main_file(files: &phong::load::InMemory) -> Result<PathBuf, String> {
    let rank = |p: &Path| match p.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).as_deref() {
        Some("toml") => Some(0),
        Some("gltf") | Some("glb") => Some(1),
        Some("obj") | Some("stl") | Some("ply") => Some(2),
        _ => None,
    };
    let names = files.names();
    let best = names.iter().filter_map(|n| rank(n).map(|r| (r, *n))).min_by_key(|(r, n)| (*r, n.to_path_buf()));
    best.map(|(_, n)| n.to_path_buf()).ok_or_else(|| {
        let given: Vec<String> = names.iter().map(|n| n.display().to_string()).collect();
        format!("{}: none is a scene or mesh file: expected .toml, .obj, .gltf, .glb, .stl or .ply", given.join(", "))
    })
}

/// [`open_with`] for files held in memory: the [`main_file`] among them
/// opened, the files it names read from the others.
pub fn open_files(
    files: &phong::load::InMemory,
    look: &phong::scene::look::Look,
    size: Option<(u32, u32)>,
) -> Result<(View, PathBuf), String> {
    let path = main_file(files)?;
    Ok((open_from(&path, files, look, size)?, path))
}

/// [`open`], the camera and look options (`--view`, `--zoom`,
/// `--background`…) applied and the image `size` where given.
pub fn open_with(path: &Path, look: &phong::scene::look::Look, size: Option<(u32, u32)>) -> Result<View, String> {
    open_from(path, &phong::load::FileSystem, look, size)
}

/// A scene or mesh file read from `files`, the look applied, at `size`.
fn open_from(
    path: &Path,
    files: &dyn phong::load::Files,
    look: &phong::scene::look::Look,
    size: Option<(u32, u32)>,
) -> Result<View, String> {
    let limits = phong::Limits::default();
    let is_scene = path.extension().is_some_and(|e| e.eq_ignore_ascii_case("toml"));
    let (w, h) = size.unwrap_or((960, 540));
    let scene = if is_scene {
        phong::load::scene_from(path, files, &limits)
    } else {
        phong::load::mesh_scene_from(path, files, w, h, &limits, Default::default())
    };
    let mut scene = scene.map_err(|e| e.to_string())?;
    if let (true, Some((w, h))) = (is_scene, size) {
        scene.output.width = w;
        scene.output.height = h;
    }
    look.apply(&mut scene, !is_scene);
    Ok(View::new(scene, RenderOptions::default()))
}

/// The viewer's window: the View, its image as a texture, and messages.
pub struct App {
    view: View,
    texture: Option<TextureHandle>,
    image: Option<Framebuffer>,
    /// Something changed since the last image.
    dirty: bool,
    /// Rendered at half size while dragging, because a full frame was slow.
    coarse: bool,
    last_ms: f64,
    message: Option<String>,
    image_rect: Option<egui::Rect>,
    /// The light the controls edit.
    light: usize,
    /// The object the material controls edit (the one last clicked).
    object: usize,
    /// The path typed in the Open box.
    #[cfg(not(target_arch = "wasm32"))]
    open_path: String,
    /// The file dialog open now (Open…, Save image…, Save scene…), and what
    /// its chosen path is for.
    #[cfg(not(target_arch = "wasm32"))]
    dialog: Option<(egui_file::FileDialog, Dialog)>,
    /// Where the dialogs start: the folder of the file last opened.
    folder: Option<PathBuf>,
    /// The image's size at render scale 1, and the scale.
    full_size: (u32, u32),
    scale: f32,
    /// Show the chapter's five-panel figure instead of one image.
    five: bool,
    /// Each object's texture while its "texture gives m_d" is off.
    hidden_textures: std::collections::HashMap<usize, std::sync::Arc<phong::Texture>>,
}

impl App {
    /// The window over `view`, with `error` (a file that did not open) shown.
    pub fn new(view: View, error: Option<String>) -> App {
        let full_size = (view.scene.output.width, view.scene.output.height);
        App {
            view,
            texture: None,
            image: None,
            dirty: true,
            coarse: false,
            last_ms: 0.0,
            message: error,
            image_rect: None,
            light: 0,
            object: 0,
            #[cfg(not(target_arch = "wasm32"))]
            open_path: String::new(),
            #[cfg(not(target_arch = "wasm32"))]
            dialog: None,
            folder: None,
            full_size,
            scale: 1.0,
            five: false,
            hidden_textures: Default::default(),
        }
    }

    /// Where the file dialogs start (the folder of the file given on the
    /// command line); the working folder where `None` or not a folder.
    pub fn with_folder(mut self, folder: Option<PathBuf>) -> App {
        self.folder = folder.filter(|p| p.is_dir());
        self
    }

    /// Renders if something changed (an idle viewer renders nothing).
    fn refresh(&mut self, ctx: &egui::Context, dragging: bool) {
        // (a coarse image is refined once the mouse is let go)
        let refine = self.coarse && !dragging;
        if !self.dirty && !refine {
            return;
        }
        // while dragging, half the pixels where a full frame took more than 16 ms
        let coarse = dragging && self.last_ms > 16.0;
        let (w, h) = (self.view.scene.output.width, self.view.scene.output.height);
        if coarse {
            self.view.scene.output.width = (w / 2).max(1);
            self.view.scene.output.height = (h / 2).max(1);
        }
        let start = Instant::now();
        // (the last frame's memory reused: a 1280×720 image is 2.7 MB)
        let image = if self.five && !coarse {
            self.five_panels()
        } else {
            let mut image = self.image.take().unwrap_or_default();
            self.view.render_into(&mut image);
            image
        };
        let ms = start.elapsed().as_secs_f64() * 1e3;
        self.view.scene.output.width = w;
        self.view.scene.output.height = h;
        if !coarse {
            self.last_ms = ms;
        }
        let colour = egui::ColorImage::from_rgb([image.width as usize, image.height as usize], &image.rgb);
        match &mut self.texture {
            Some(t) => t.set(colour, TextureOptions::LINEAR),
            None => self.texture = Some(ctx.load_texture("phong", colour, TextureOptions::LINEAR)),
        }
        self.image = Some(image);
        self.coarse = coarse;
        self.dirty = false;
    }

    fn controls(&mut self, ui: &mut egui::Ui) {
        self.files(ui);
        ui.separator();
        ui.heading("Terms");
        if ui.checkbox(&mut self.five, "five panels: each term alone, and the sum").changed() {
            self.changed();
        }
        let mut terms = self.view.options.terms;
        let before = terms;
        ui.checkbox(&mut terms.diffuse, "diffuse  max(n·l, 0) s_d × m_d");
        ui.checkbox(&mut terms.specular, "specular  max(r·v, 0)^sh s_s × m_s");
        ui.checkbox(&mut terms.ambient, "ambient  s_a × m_a");
        ui.checkbox(&mut terms.emissive, "emissive  m_e");
        if terms != before {
            self.view.options.terms = terms;
            self.changed();
        }
        ui.separator();
        ui.heading("Shading");
        let mut shading = self.view.options.shading.unwrap_or(Shading::Phong);
        let old = shading;
        ui.horizontal(|ui| {
            ui.radio_value(&mut shading, Shading::Phong, "Phong");
            ui.radio_value(&mut shading, Shading::Gouraud, "Gouraud");
            ui.radio_value(&mut shading, Shading::Flat, "flat");
        });
        if shading != old {
            self.view.options.shading = Some(shading);
            self.changed();
        }
        ui.separator();
        ui.heading("Lights");
        let count = self.view.scene.lights.len();
        ui.horizontal(|ui| {
            for i in 0..count {
                ui.selectable_value(&mut self.light, i, format!("{i}"));
            }
            if ui.button("+").on_hover_text("add a white directional light").clicked() {
                self.view.scene.lights.push(phong::Light::default());
                self.light = self.view.scene.lights.len() - 1;
                self.dirty = true;
                self.view.selected = None;
            }
            if count > 0 && ui.button("−").on_hover_text("remove this light").clicked() {
                self.view.scene.lights.remove(self.light.min(count - 1));
                self.light = self.light.saturating_sub(1);
                self.dirty = true;
                self.view.selected = None;
            }
        });
        let index = self.light;
        if let Some(light) = self.view.scene.lights.get_mut(index) {
            let mut changed = false;
            let kind = match light.kind {
                phong::lighting::LightKind::Directional => "directional",
                phong::lighting::LightKind::Point => "point",
                phong::lighting::LightKind::Spot => "spot",
            };
            ui.label(format!("light {index}: {kind}"));
            if light.is_directional() {
                let d = light.direction;
                let mut azimuth = d.x.atan2(d.z).to_degrees();
                let mut elevation = d.y.clamp(-1.0, 1.0).asin().to_degrees();
                let a = ui.add(egui::Slider::new(&mut azimuth, -180.0..=180.0).text("l azimuth °"));
                let e = ui.add(egui::Slider::new(&mut elevation, -89.0..=89.0).text("l elevation °"));
                if a.changed() || e.changed() {
                    let (az, el) = (azimuth.to_radians(), elevation.to_radians());
                    light.direction = Vec3::new(az.sin() * el.cos(), el.sin(), az.cos() * el.cos());
                    changed = true;
                }
            } else {
                let p = &mut light.position;
                ui.horizontal(|ui| {
                    ui.label("position");
                    for c in [&mut p.x, &mut p.y, &mut p.z] {
                        changed |= ui.add(egui::DragValue::new(c).speed(0.01)).changed();
                    }
                });
            }
            let mut shadow = light.shadow.mode;
            ui.horizontal(|ui| {
                ui.label("shadow");
                ui.radio_value(&mut shadow, ShadowMode::None, "none");
                ui.radio_value(&mut shadow, ShadowMode::Hard, "hard");
                ui.radio_value(&mut shadow, ShadowMode::Pcf, "pcf");
            });
            if shadow != light.shadow.mode {
                light.shadow.mode = shadow;
                changed = true;
            }
            for (name, c) in [("s_d", &mut light.diffuse), ("s_s", &mut light.specular), ("s_a", &mut light.ambient)] {
                let mut rgb = c.to_array();
                ui.horizontal(|ui| {
                    if ui.color_edit_button_rgb(&mut rgb).changed() {
                        *c = Vec3::from_array(rgb);
                        changed = true;
                    }
                    ui.label(name);
                });
            }
            if changed {
                self.dirty = true;
                self.view.selected = None;
            }
        }
        let mut ground = self.view.scene.ground.is_some();
        if ui.checkbox(&mut ground, "ground under the model").on_hover_text("a plane for shadows to fall on").changed()
        {
            self.view.set_ground(ground);
            self.object = self.object.min(self.view.scene.objects.len().saturating_sub(1));
            self.dirty = true;
        }
        ui.separator();
        let objects = self.view.scene.objects.len();
        ui.heading(format!("Material (object {})", self.object));
        if objects > 1 {
            ui.horizontal_wrapped(|ui| {
                for i in 0..objects {
                    ui.selectable_value(&mut self.object, i, format!("{i}"));
                }
            });
        }
        let index = self.object.min(objects.saturating_sub(1));
        if let Some(o) = self.view.scene.objects.get_mut(index) {
            let mut changed = false;
            let m = &mut o.material;
            changed |= ui.add(egui::Slider::new(&mut m.shininess, 1.0..=512.0).logarithmic(true).text("sh")).changed();
            for (name, c) in
                [("m_d", &mut m.diffuse), ("m_s", &mut m.specular), ("m_a", &mut m.ambient), ("m_e", &mut m.emissive)]
            {
                let mut rgb = c.to_array();
                ui.horizontal(|ui| {
                    if ui.color_edit_button_rgb(&mut rgb).changed() {
                        *c = Vec3::from_array(rgb);
                        changed = true;
                    }
                    ui.label(name);
                });
            }
            if o.texture.is_some() || self.hidden_textures.contains_key(&index) {
                let mut textured = o.texture.is_some();
                if ui.checkbox(&mut textured, "texture gives m_d").changed() {
                    if textured {
                        o.texture = self.hidden_textures.remove(&index);
                    } else {
                        if let Some(t) = o.texture.take() {
                            self.hidden_textures.insert(index, t);
                        }
                    }
                    changed = true;
                }
            }
            if o.mesh.has_colours() {
                changed |= ui.checkbox(&mut o.options.vertex_colours, "vertex colours scale m_d").changed();
            }
            let m = &mut o.material;
            ui.horizontal(|ui| {
                use phong::lighting::SpecularModel;
                changed |= ui.radio_value(&mut m.specular_model, SpecularModel::Phong, "r·v").changed();
                changed |= ui.radio_value(&mut m.specular_model, SpecularModel::BlinnPhong, "n·h (Blinn)").changed();
            });
            changed |= ui.checkbox(&mut m.gate_specular, "no specular where n·l ≤ 0").changed();
            let opts = &mut o.options;
            changed |= ui.checkbox(&mut opts.two_sided, "two-sided").changed();
            ui.horizontal(|ui| {
                use phong::options::Cull;
                ui.label("cull");
                changed |= ui.radio_value(&mut opts.cull, Cull::None, "none").changed();
                changed |= ui.radio_value(&mut opts.cull, Cull::Back, "back").changed();
                changed |= ui.radio_value(&mut opts.cull, Cull::Front, "front").changed();
            });
            if changed {
                self.dirty = true;
                self.view.selected = None;
            }
        }
        ui.separator();
        ui.heading("Output");
        {
            use phong::options::{ColourSpace, ToneMap};
            let out = &mut self.view.scene.output;
            let mut changed = false;
            ui.horizontal(|ui| {
                ui.label("samples");
                for n in [1, 2, 4, 8] {
                    changed |= ui.radio_value(&mut out.samples, n, format!("{n}")).changed();
                }
            });
            ui.horizontal(|ui| {
                changed |= ui.radio_value(&mut out.transform.colour, ColourSpace::Linear, "linear").changed();
                changed |= ui.radio_value(&mut out.transform.colour, ColourSpace::Srgb, "sRGB").changed();
            });
            changed |= ui
                .add(egui::Slider::new(&mut out.transform.exposure, 0.05..=20.0).logarithmic(true).text("exposure"))
                .changed();
            let mut scale = self.scale;
            if ui.add(egui::Slider::new(&mut scale, 0.25..=1.0).text("render scale")).changed() {
                self.scale = scale;
                out.width = ((self.full_size.0 as f32 * scale).round() as u32).max(1);
                out.height = ((self.full_size.1 as f32 * scale).round() as u32).max(1);
                changed = true;
            }
            ui.horizontal(|ui| {
                ui.label("tone map");
                changed |= ui.radio_value(&mut out.transform.tone_map, ToneMap::None, "none").changed();
                changed |= ui.radio_value(&mut out.transform.tone_map, ToneMap::Reinhard, "Reinhard").changed();
                changed |= ui.radio_value(&mut out.transform.tone_map, ToneMap::Aces, "ACES").changed();
            });
            if changed {
                self.dirty = true;
                self.view.selected = None;
            }
        }
        ui.separator();
        ui.horizontal(|ui| {
            if ui.button("Reset view (R)").clicked() {
                self.view.reset();
                self.changed();
            }
            if ui.button("Frame (F)").clicked() {
                self.view.frame();
                self.changed();
            }
        });
    }

    /// Open, Save image, Save scene, and the last message.
    fn files(&mut self, ui: &mut egui::Ui) {
        ui.horizontal(|ui| {
            if ui.button("Open…").clicked() {
                self.pick_file();
            }
            if ui.button("Save image…").clicked() {
                self.pick_image_path();
            }
            if ui.button("Save scene…").clicked() {
                self.pick_scene_path();
            }
        });
        #[cfg(not(target_arch = "wasm32"))]
        ui.horizontal(|ui| {
            ui.add(
                egui::TextEdit::singleline(&mut self.open_path)
                    .hint_text("or type a path, or drop a file")
                    .desired_width(200.0),
            );
            if ui.button("Open").clicked() {
                let path = PathBuf::from(self.open_path.trim());
                self.open(ui.ctx(), &path);
            }
        });
        if let Some(m) = &self.message {
            ui.colored_label(Color32::from_rgb(230, 160, 80), m);
        }
    }

    /// "Open…": a file dialog (native), the page's file picker (web).
    fn pick_file(&mut self) {
        #[cfg(not(target_arch = "wasm32"))]
        {
            let filter: egui_file::Filter<PathBuf> = Box::new(|p: &Path| {
                p.extension().and_then(|e| e.to_str()).is_some_and(|e| {
                    ["toml", "obj", "gltf", "glb", "stl", "ply"].iter().any(|x| e.eq_ignore_ascii_case(x))
                })
            });
            self.start_dialog(egui_file::FileDialog::open_file().show_files_filter(filter), Dialog::Open);
        }
        #[cfg(target_arch = "wasm32")]
        if let Err(e) = web::pick_files() {
            self.message = Some(e);
        }
    }

    /// "Save image…": a save dialog (native), a download (web).
    fn pick_image_path(&mut self) {
        #[cfg(not(target_arch = "wasm32"))]
        self.start_dialog(egui_file::FileDialog::save_file().default_filename("phong-view.png"), Dialog::Image);
        #[cfg(target_arch = "wasm32")]
        {
            let image = self.view.render();
            let mut png = Vec::new();
            let done = phong::encode_image(&image.rgb, image.width, image.height, phong::ImageFormat::Png, &mut png)
                .map_err(|e| format!("cannot encode the image: {e}"))
                .and_then(|()| web::download("phong.png", &png, "image/png"));
            self.message = Some(done.map_or_else(|e| e, |()| "downloaded phong.png".into()));
        }
    }

    /// "Save scene…": a save dialog (native), a download (web).
    fn pick_scene_path(&mut self) {
        #[cfg(not(target_arch = "wasm32"))]
        self.start_dialog(egui_file::FileDialog::save_file().default_filename("phong-view.toml"), Dialog::Scene);
        #[cfg(target_arch = "wasm32")]
        {
            // what no file holds (the demo's meshes, a glTF file's parts,
            // maps) is downloaded beside it, named as the scene names it
            let mut companions = phong::scene::write::Beside { prefix: "phong-view".into(), ..Default::default() };
            let done =
                self.view.scene_toml_with(&mut companions).map_err(|e| format!("cannot save the scene: {e}")).and_then(
                    |text| {
                        web::download("phong-view.toml", text.as_bytes(), "application/toml")?;
                        for name in companions.files.names() {
                            let bytes = companions.files.bytes(name).unwrap_or_default();
                            web::download(&name.display().to_string(), &bytes, "application/octet-stream")?;
                        }
                        Ok(companions.files.names().len())
                    },
                );
            self.message = Some(match done {
                Ok(0) => "downloaded phong-view.toml".into(),
                Ok(n) => format!("downloaded phong-view.toml and the {n} files it names beside it"),
                Err(e) => e,
            });
        }
    }

    /// The chapter's figure: each term alone, then their sum.
    fn five_panels(&mut self) -> Framebuffer {
        let keep = self.view.options.terms;
        let mut panels = Vec::new();
        for name in Terms::NAMES {
            self.view.options.terms = Terms::only(name).unwrap_or(Terms::ALL);
            panels.push((name, self.view.render()));
        }
        self.view.options.terms = Terms::ALL;
        panels.push(("sum", self.view.render()));
        self.view.options.terms = keep;
        let refs: Vec<(&str, &Framebuffer)> = panels.iter().map(|(n, fb)| (*n, fb)).collect();
        phong::sheet::contact_sheet(&refs)
    }

    /// The image shown (after the last frame).
    pub fn image(&self) -> Option<&Framebuffer> {
        self.image.as_ref()
    }

    /// The message shown in the panel (a file opened or saved, an error).
    pub fn message(&self) -> Option<&str> {
        self.message.as_deref()
    }

    /// How long the last full-size frame took to render, in milliseconds.
    pub fn last_ms(&self) -> f64 {
        self.last_ms
    }

    /// Renders the current state `frames` times and gives the median time,
    /// in milliseconds, after warm-up frames for [`BENCH_WARM_UP`] (at
    /// least one): on the web page the first frames run in the browser's
    /// baseline compiler's code until its optimising compiler, in the
    /// background, has finished the renderer's functions, and a median of
    /// frames timed from the start mixed the two.
    pub fn bench(&mut self, frames: usize) -> f64 {
        // the frames as the viewer draws them, into the last one's memory
        let mut image = self.image.take().unwrap_or_default();
        let start = Instant::now();
        self.view.render_into(&mut image);
        while start.elapsed() < BENCH_WARM_UP {
            self.view.render_into(std::hint::black_box(&mut image));
        }
        let mut times: Vec<f64> = (0..frames.max(1))
            .map(|_| {
                let start = Instant::now();
                self.view.render_into(std::hint::black_box(&mut image));
                start.elapsed().as_secs_f64() * 1e3
            })
            .collect();
        self.image = Some(image);
        times.sort_by(f64::total_cmp);
        times[times.len() / 2]
    }

    /// The View.
    pub fn view(&self) -> &View {
        &self.view
    }

    /// Where the image was last drawn, in points.
    pub fn image_rect(&self) -> Option<egui::Rect> {
        self.image_rect
    }

    fn changed(&mut self) {
        self.dirty = true;
        self.view.selected = None;
    }

    /// Opens a file dialog in the folder of the file last opened (else the
    /// working folder).
    #[cfg(not(target_arch = "wasm32"))]
    fn start_dialog(&mut self, dialog: egui_file::FileDialog, purpose: Dialog) {
        let folder = self.folder.clone().unwrap_or_else(|| std::env::current_dir().unwrap_or_default());
        let mut dialog = dialog.initial_path(folder).show_new_folder(purpose != Dialog::Open);
        dialog.open();
        self.dialog = Some((dialog, purpose));
    }

    /// Shows the open dialog, and acts on its path once one is chosen.
    #[cfg(not(target_arch = "wasm32"))]
    fn dialog(&mut self, ctx: &egui::Context) {
        let Some((dialog, purpose)) = &mut self.dialog else { return };
        let purpose = *purpose;
        dialog.show(ctx);
        let chosen = dialog.selected().then(|| dialog.path().map(Path::to_path_buf)).flatten();
        if !dialog.visible() {
            self.dialog = None;
        }
        if let Some(path) = chosen {
            self.dialog = None;
            match purpose {
                Dialog::Open => self.open(ctx, &path),
                Dialog::Image => self.save_image(&path),
                Dialog::Scene => self.save_scene(&path),
            }
        }
    }

    /// The bytes `phong render` would write for this state.
    pub fn save_image(&mut self, path: &Path) {
        let image = self.view.render();
        self.message = Some(match phong::save_png(&image, path) {
            Ok(()) => format!("saved {}", path.display()),
            Err(e) => format!("{}: cannot write the image: {e}", path.display()),
        });
    }

    /// Opens `path` in place of the current scene; a bad file's one-line
    /// error is shown instead.
    #[cfg(not(target_arch = "wasm32"))]
    fn open(&mut self, ctx: &egui::Context, path: &Path) {
        match open(path) {
            Ok(v) => {
                let notes = v.scene.notes.join("; ");
                self.replace_view(v);
                self.message = Some(format!("opened {}", path.display()));
                if !notes.is_empty() {
                    self.message = Some(format!("opened {} (note: {notes})", path.display()));
                }
                self.folder = path.parent().map(Path::to_path_buf).filter(|p| p.is_dir());
                ctx.send_viewport_cmd(egui::ViewportCommand::Title(format!("phong — {}", path.display())));
            }
            Err(e) => self.message = Some(e),
        }
    }

    /// Opens the main file among `files` (a web page's picked or dropped
    /// files) in place of the current scene; a bad file's one-line error is
    /// shown instead.
    pub fn open_files(&mut self, ctx: &egui::Context, files: &phong::load::InMemory) {
        match open_files(files, &phong::scene::look::Look::default(), None) {
            Ok((v, path)) => {
                self.replace_view(v);
                self.message = Some(format!("opened {}", path.display()));
                ctx.send_viewport_cmd(egui::ViewportCommand::Title(format!("phong — {}", path.display())));
            }
            Err(e) => self.message = Some(e),
        }
    }

    fn replace_view(&mut self, v: View) {
        self.full_size = (v.scene.output.width, v.scene.output.height);
        self.scale = 1.0;
        self.view = v;
        self.object = 0;
        self.light = 0;
        self.hidden_textures.clear();
        self.changed();
    }

    /// A scene file of this state that `phong render` reproduces.
    pub fn save_scene(&mut self, path: &Path) {
        // (what no file holds is written beside it: the format names it)
        let mut companions = phong::scene::write::Folder::beside(path);
        self.message = Some(match self.view.scene_toml_with(&mut companions) {
            Ok(text) => match std::fs::write(path, text) {
                Ok(()) => format!("saved {} (phong render {} gives this image)", path.display(), path.display()),
                Err(e) => format!("{}: cannot write the scene: {e}", path.display()),
            },
            Err(e) => format!("cannot save the scene: {e}"),
        });
    }

    /// The image, the mouse on it, and the selected pixel's vectors.
    fn picture(&mut self, ui: &mut egui::Ui) {
        let Some(texture) = &self.texture else { return };
        let (w, h) = match (&self.image, self.five) {
            // the sheet: drags still turn the model, a click explains nothing
            (Some(sheet), true) => (sheet.width as f32, sheet.height as f32),
            _ => (self.view.scene.output.width as f32, self.view.scene.output.height as f32),
        };
        let (area, response) = ui.allocate_exact_size(ui.available_size(), Sense::click_and_drag());
        let scale = (area.width() / w).min(area.height() / h).max(0.05);
        // the image, centred in the area (the mouse is mapped to its pixels)
        let rect = egui::Rect::from_center_size(area.center(), Vec2::new(w * scale, h * scale));
        let uv = egui::Rect::from_min_max(Pos2::ZERO, Pos2::new(1.0, 1.0));
        self.image_rect = Some(rect);
        ui.painter().image(texture.id(), rect, uv, Color32::WHITE);
        let shift = ui.input(|i| i.modifiers.shift);
        if response.dragged_by(egui::PointerButton::Primary) && !shift {
            let d = response.drag_delta() / scale;
            if d != Vec2::ZERO {
                self.view.orbit(d.x as f64, d.y as f64);
                self.dirty = true;
            }
        }
        if response.dragged_by(egui::PointerButton::Secondary)
            || response.dragged_by(egui::PointerButton::Middle)
            || (shift && response.dragged_by(egui::PointerButton::Primary))
        {
            let d = response.drag_delta() / scale;
            if d != Vec2::ZERO {
                self.view.pan(d.x as f64, d.y as f64);
                self.dirty = true;
            }
        }
        if response.hovered() {
            let scroll = ui.input(|i| i.smooth_scroll_delta.y);
            if scroll != 0.0 {
                self.view.zoom(scroll as f64 / 50.0);
                self.dirty = true;
            }
        }
        if response.clicked() && !self.five {
            if let Some(p) = response.interact_pointer_pos() {
                let (x, y) = ((p.x - rect.min.x) / scale, (p.y - rect.min.y) / scale);
                if x >= 0.0 && y >= 0.0 && x < w && y < h {
                    match self.view.click(x as u32, y as u32) {
                        Ok(e) => {
                            // the object clicked is the one the material controls edit
                            if let Some(f) = &e.fragment {
                                self.object = f.object;
                            }
                        }
                        Err(e) => self.message = Some(e.to_string()),
                    }
                }
            }
        }
        if !self.five {
            self.arrows(ui, rect, scale);
        }
    }

    /// n, l, r and v from the selected surface point, projected.
    fn arrows(&self, ui: &egui::Ui, rect: egui::Rect, scale: f32) {
        let Some(e) = &self.view.selected else { return };
        let Some(f) = &e.fragment else { return };
        let c = self.view.camera();
        let (w, h) = (self.view.scene.output.width, self.view.scene.output.height);
        let vp = c.projection_matrix(w, h) * c.view_matrix();
        let project = |p: glam::DVec3| -> Option<Pos2> {
            let q = vp * DVec4::new(p.x, p.y, p.z, 1.0);
            if q.w <= 0.0 {
                return None;
            }
            let (x, y) = ((q.x / q.w + 1.0) * 0.5 * w as f64, (1.0 - q.y / q.w) * 0.5 * h as f64);
            Some(Pos2::new(rect.min.x + x as f32 * scale, rect.min.y + y as f32 * scale))
        };
        let p = Vec3::from_array(f.position).as_dvec3();
        let length = (p - c.eye).length() * 0.15;
        let painter = ui.painter_at(rect);
        let Some(origin) = project(p) else { return };
        let arrow = |dir: [f32; 3], colour: Color32, label: &str| {
            let tip = p + Vec3::from_array(dir).as_dvec3() * length;
            if let Some(t) = project(tip) {
                painter.arrow(origin, t - origin, Stroke::new(2.0, colour));
                painter.text(t, egui::Align2::LEFT_BOTTOM, label, egui::FontId::proportional(14.0), colour);
            }
        };
        arrow(f.normal, Color32::from_rgb(90, 200, 255), "n");
        arrow(f.view, Color32::from_rgb(200, 200, 200), "v");
        for (i, l) in f.lights.iter().enumerate() {
            let (li, ri) =
                if f.lights.len() > 1 { (format!("l{i}"), format!("r{i}")) } else { ("l".into(), "r".into()) };
            let ri = if l.specular_model == "phong" { ri } else { ri.replace('r', "h") };
            arrow(l.l, Color32::from_rgb(255, 220, 80), &li);
            arrow(l.r, Color32::from_rgb(255, 110, 110), &ri);
        }
        painter.circle_filled(origin, 3.0, Color32::WHITE);
    }
}

impl eframe::App for App {
    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        let ctx = ui.ctx().clone();
        if ui.input(|i| i.modifiers.command && i.key_pressed(Key::Q)) {
            ctx.send_viewport_cmd(egui::ViewportCommand::Close);
        }
        if !ui.ctx().egui_wants_keyboard_input() {
            if ui.input(|i| i.key_pressed(Key::R)) {
                self.view.reset();
                self.changed();
            }
            if ui.input(|i| i.key_pressed(Key::F)) {
                self.view.frame();
                self.changed();
            }
        }
        // (on the web the page reads dropped files and hands them over)
        #[cfg(not(target_arch = "wasm32"))]
        {
            let dropped: Vec<PathBuf> =
                ui.input(|i| i.raw.dropped_files.iter().map(|f| f.path().to_path_buf()).collect());
            if let Some(path) = dropped.first() {
                self.open(&ctx, path);
            }
        }
        let dragging = ui.input(|i| i.pointer.any_down());
        self.refresh(&ctx, dragging);
        egui::Panel::left("controls").default_size(300.0).show(ui, |ui| {
            egui::ScrollArea::vertical().show(ui, |ui| self.controls(ui));
        });
        egui::Panel::right("explanation").default_size(470.0).show(ui, |ui| {
            ui.heading("Explain a pixel");
            match &self.view.selected {
                None => {
                    ui.label("Click the image: its pixel's fragment, n, l, r, v and each term of the model.");
                }
                Some(e) => {
                    egui::ScrollArea::vertical().show(ui, |ui| {
                        ui.monospace(phong::explain::text::table(e, false));
                    });
                }
            }
        });
        egui::Panel::bottom("status").show(ui, |ui| {
            let tris: usize = self.view.scene.objects.iter().map(|o| o.mesh.triangles.len()).sum();
            let (w, h) = (self.view.scene.output.width, self.view.scene.output.height);
            let backend = match (self.view.backend_name(), &self.view.backend_error) {
                (None, _) => match threads() {
                    1 => "1 thread".to_string(),
                    n => format!("{n} threads"),
                },
                (Some(name), None) => name,
                (Some(_), Some(e)) => format!("this frame on the CPU: {e}"),
            };
            ui.label(format!(
                "{:.1} ms/frame · {tris} triangles · {w}×{h} pixels · {backend}{}",
                self.last_ms,
                if self.coarse { " · coarse while dragging" } else { "" }
            ));
        });
        egui::CentralPanel::default_margins().show(ui, |ui| self.picture(ui));
        #[cfg(not(target_arch = "wasm32"))]
        self.dialog(&ctx);
        if self.dirty || (self.coarse && !dragging) {
            ctx.request_repaint();
        }
    }
}

/// What a file dialog's chosen path is for.
#[cfg(not(target_arch = "wasm32"))]
#[derive(Clone, Copy, PartialEq)]
enum Dialog {
    Open,
    Image,
    Scene,
}

fn threads() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

/// The browser's side of files: downloads, and the page's file picker.
#[cfg(target_arch = "wasm32")]
mod web {
    use wasm_bindgen::JsCast;

    fn js(e: wasm_bindgen::JsValue) -> String {
        format!("{e:?}")
    }

    /// Offers `bytes` as a download named `name`.
    pub fn download(name: &str, bytes: &[u8], mime: &str) -> Result<(), String> {
        let document = web_sys::window().and_then(|w| w.document()).ok_or("no document")?;
        let parts = js_sys::Array::of1(&js_sys::Uint8Array::from(bytes));
        let options = web_sys::BlobPropertyBag::new();
        options.set_type(mime);
        let blob = web_sys::Blob::new_with_u8_array_sequence_and_options(&parts, &options).map_err(js)?;
        let url = web_sys::Url::create_object_url_with_blob(&blob).map_err(js)?;
        let a: web_sys::HtmlAnchorElement =
            document.create_element("a").map_err(js)?.dyn_into().map_err(|_| "cannot make a link")?;
        a.set_href(&url);
        a.set_download(name);
        a.click();
        let _ = web_sys::Url::revoke_object_url(&url);
        Ok(())
    }

    /// Opens the page's file picker (`<input id="phong-file" type="file">`);
    /// the page hands the files it reads to the viewer.
    pub fn pick_files() -> Result<(), String> {
        let document = web_sys::window().and_then(|w| w.document()).ok_or("no document")?;
        let input = document.get_element_by_id("phong-file").ok_or("the page has no file picker (#phong-file)")?;
        let input: web_sys::HtmlElement = input.dyn_into().map_err(|_| "#phong-file is not an input")?;
        input.click();
        Ok(())
    }
}
