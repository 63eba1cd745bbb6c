//! `phong`: the command-line program, a thin shell over the `phong` library.
//!
//! Every error is one line on stderr (`phong: FILE:LINE: what is wrong`) and
//! exit status 1; a usage error is exit status 2; an interrupted run (SIGINT,
//! SIGTERM) exits 130 after removing its temporary file. Output images are
//! written atomically, so a failed or interrupted run leaves the output path
//! as it was.

mod batch;
mod interrupt;
mod npy;
mod shard;
mod turntable;

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use anyhow::{anyhow, bail, Context, Result};
use clap::{Args, Parser, Subcommand, ValueEnum};

use phong::options::Shading;
use phong::scene::source::{Source, SourceOptions};
use phong::{Filter, Limits, RenderOptions, Renderer, Scene, Terms};

#[derive(Parser)]
#[command(name = "phong", version, about = "Renders 3D models lit by the Phong model, on the CPU")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Render a scene file (.toml) or a mesh file (.obj .gltf .glb .stl .ply) to PNG
    Render {
        /// Scene file, or a mesh file to view with a framed camera and default light
        input: PathBuf,
        #[command(flatten)]
        out: OutArgs,
        #[command(flatten)]
        common: CommonArgs,
        /// Only these terms are summed: a comma list of diffuse, specular, ambient, emissive
        #[arg(long, value_name = "LIST", default_value = "diffuse,specular,ambient,emissive")]
        terms: String,
        #[command(flatten)]
        arrays: npy::NpyArgs,
    },
    /// The chapter's figure: diffuse, specular, ambient, emissive and their sum, side by side
    Terms {
        /// Scene file or mesh file
        input: PathBuf,
        #[command(flatten)]
        out: OutArgs,
        #[command(flatten)]
        common: CommonArgs,
    },
    /// Flat, Gouraud and Phong shading of one scene side by side, labelled
    Compare {
        /// Scene file or mesh file
        input: PathBuf,
        #[command(flatten)]
        out: OutArgs,
        #[command(flatten)]
        common: CommonArgs,
    },
    /// Render the built-in demo scene (no files needed)
    Demo {
        #[command(flatten)]
        out: OutArgs,
        #[command(flatten)]
        common: CommonArgs,
    },
    /// Why pixels have their colours: the winning fragment, n, l, r, v and each term
    Explain {
        /// Scene file or mesh file
        input: PathBuf,
        /// A pixel to explain, X,Y from the image's top-left corner (repeatable)
        #[arg(long = "pixel", value_name = "X,Y", required = true)]
        pixels: Vec<String>,
        /// Print one JSON array (docs/explain.md) instead of tables
        #[arg(long)]
        json: bool,
        /// Only these terms are summed: a comma list of diffuse, specular, ambient, emissive
        #[arg(long, value_name = "LIST", default_value = "diffuse,specular,ambient,emissive")]
        terms: String,
        #[command(flatten)]
        common: CommonArgs,
    },
    /// One image per model: mesh and scene files, and folders walked for them
    Batch {
        /// Mesh files, scene files, folders
        #[arg(required = true)]
        inputs: Vec<PathBuf>,
        /// The folder the images go to, at their paths relative to each
        /// input folder with .png (or .jpg) added
        #[arg(short, long, value_name = "OUTDIR")]
        output: PathBuf,
        /// The images' format
        #[arg(long, value_enum, default_value_t = FormatArg::Png)]
        format: FormatArg,
        /// Models rendered at once (default: all cores; each render then
        /// single-threaded)
        #[arg(long, value_name = "N")]
        jobs: Option<usize>,
        /// Keep an image that is newer than its input
        #[arg(long)]
        skip_existing: bool,
        /// Write one JSON line per input (input, output, triangles,
        /// milliseconds, status, error)
        #[arg(long, value_name = "FILE")]
        manifest: Option<PathBuf>,
        /// Also write each image's depth along the view axis (H×W float32,
        /// +inf where empty) beside it, as IMAGE.depth.npy
        #[arg(long)]
        depth: bool,
        #[command(flatten)]
        shard: shard::ShardArgs,
        #[command(flatten)]
        common: CommonArgs,
    },
    /// A square thumbnail with a transparent background (the freedesktop
    /// thumbnailer's `phong thumbnail %i %o --size %s`)
    Thumbnail {
        /// Mesh or scene file
        input: PathBuf,
        /// The PNG written
        output: PathBuf,
        /// Its width and height in pixels
        #[arg(long = "size", value_name = "N", default_value_t = 256)]
        pixels: u32,
        /// Also: --view, --azimuth, --elevation, --up, --zoom, --background, --color…
        #[command(flatten)]
        common: ThumbnailArgs,
    },
    /// The camera once around the model: an animated GIF, an animated PNG or
    /// a folder of frames
    Turntable {
        /// Scene file or mesh file (none with --assemble)
        #[arg(required_unless_present = "assemble")]
        input: Option<PathBuf>,
        /// OUT.gif, OUT.png (animated) or a folder (frame-0000.png…)
        #[arg(short, long, value_name = "OUT")]
        output: PathBuf,
        /// Frames around the circle
        #[arg(long, default_value_t = 36)]
        frames: usize,
        /// How long one turn lasts
        #[arg(long, default_value_t = 3.0)]
        seconds: f64,
        /// Put a folder of frame-NNNN.png (sharded frames) together into OUT
        #[arg(long, value_name = "FOLDER", conflicts_with = "input")]
        assemble: Option<PathBuf>,
        #[command(flatten)]
        shard: shard::ShardArgs,
        #[command(flatten)]
        common: CommonArgs,
    },
    /// Open the viewer window (the separate phong-view program, built with
    /// `cargo build --release -p phong-view`)
    View {
        /// Scene file or mesh file (the built-in demo without one)
        input: Option<PathBuf>,
        /// Where the viewer starts: the camera and look options
        #[command(flatten)]
        look: phong::scene::args::LookArgs,
        /// Render on the cpu or the gpu (passed on to the viewer)
        #[arg(long, value_enum, default_value_t = BackendArg::Cpu)]
        backend: BackendArg,
    },
    /// Time frames of a scene: prints `ms_per_frame median=X min=Y max=Z frames=N threads=T`
    Bench {
        /// Scene file or mesh file
        input: PathBuf,
        /// Timed frames, after one warm-up frame
        #[arg(long, default_value_t = 30)]
        frames: u32,
        /// Also print the median time of each stage (shadow maps,
        /// geometry, binning, tiles) to stderr
        #[arg(long)]
        phases: bool,
        /// Make the shadow maps anew every frame (as when a light moves),
        /// not once for a camera that moves
        #[arg(long)]
        fresh_shadows: bool,
        /// Change something before each frame, as a viewer's user does:
        /// turn the first light, edit the first object's material, or orbit
        /// the camera (1° a frame)
        #[arg(long, value_enum)]
        interaction: Option<Interaction>,
        #[command(flatten)]
        common: CommonArgs,
    },
}

/// What `phong bench --interaction` changes before each frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
enum Interaction {
    /// The first light's direction turns about the camera's up.
    Light,
    /// The first object's m_d and sh change.
    Material,
    /// The camera turns about its target.
    Orbit,
}

impl Interaction {
    /// `scene` as frame `i` of the interaction sees it.
    fn apply(self, scene: &mut Scene, i: u32) {
        let turn = glam::DQuat::from_axis_angle(scene.camera.up.normalize_or(glam::DVec3::Y), (i as f64).to_radians());
        match self {
            Interaction::Light => {
                if let Some(l) = scene.lights.first_mut() {
                    l.direction = turn.as_quat().mul_vec3(l.direction).normalize();
                }
            }
            Interaction::Material => {
                if let Some(o) = scene.objects.first_mut() {
                    let t = (i % 16) as f32 / 16.0;
                    o.material.diffuse = glam::Vec3::new(0.3 + 0.6 * t, 0.8 - 0.5 * t, 0.4);
                    o.material.shininess = 8.0 + 4.0 * (i % 8) as f32;
                }
            }
            Interaction::Orbit => {
                let c = &mut scene.camera;
                c.eye = c.target + turn * (c.eye - c.target);
            }
        }
    }
}

#[derive(Args)]
struct OutArgs {
    /// Output PNG file
    #[arg(short, long, value_name = "OUT.png")]
    output: PathBuf,
}

/// The common options, wrapped so that the thumbnail's own `--size N`
/// replaces the `--size WxH` of the others.
struct ThumbnailArgs(CommonArgs);

impl clap::FromArgMatches for ThumbnailArgs {
    fn from_arg_matches(m: &clap::ArgMatches) -> std::result::Result<Self, clap::Error> {
        CommonArgs::from_arg_matches(m).map(ThumbnailArgs)
    }
    fn update_from_arg_matches(&mut self, m: &clap::ArgMatches) -> std::result::Result<(), clap::Error> {
        self.0.update_from_arg_matches(m)
    }
}

impl Args for ThumbnailArgs {
    fn augment_args(cmd: clap::Command) -> clap::Command {
        // (the others' --size WxH, --width and --height out of the way)
        CommonArgs::augment_args(cmd)
            .mut_arg("size", |a| a.long("size-wxh").hide(true))
            .mut_arg("width", |a| a.hide(true))
            .mut_arg("height", |a| a.hide(true))
    }
    fn augment_args_for_update(cmd: clap::Command) -> clap::Command {
        Self::augment_args(cmd)
    }
}

#[derive(Args)]
struct CommonArgs {
    /// Image width in pixels (overrides the scene's)
    #[arg(long)]
    width: Option<u32>,
    /// Image height in pixels (overrides the scene's)
    #[arg(long)]
    height: Option<u32>,
    /// Worker threads (default: all cores)
    #[arg(long)]
    threads: Option<usize>,
    /// Texture filter, where the scene does not choose one
    #[arg(long, value_enum, default_value_t = FilterArg::Bilinear)]
    filter: FilterArg,
    /// For a mesh file alone: use a glTF material's emissive and normal maps
    #[arg(long)]
    gltf_maps: bool,
    /// Coverage samples a pixel, 1, 2, 4 or 8 (overrides the scene's `samples`)
    #[arg(long)]
    samples: Option<u32>,
    /// Shade every object this way, whatever the scene says (default: the scene's; phong)
    #[arg(long, value_enum)]
    shading: Option<ShadingArg>,
    /// Raise or lower a limit on the input (repeatable): file-bytes, triangles, vertices,
    /// texture-pixels, output-pixels, gltf-items, nesting, text-bytes, memory, fragments;
    /// N a number or `max`
    #[arg(long = "limit", value_name = "NAME=N")]
    limits: Vec<String>,
    /// Where frames are rendered: cpu (phong's own pipeline) or gpu (the chapter's shaders
    /// through wgpu: Vulkan, Metal, DX12 or GL, or Mesa's software Vulkan where there is no GPU)
    #[arg(long, value_enum, default_value_t = BackendArg::Cpu)]
    backend: BackendArg,
    #[command(flatten)]
    look: phong::scene::args::LookArgs,
}

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
enum BackendArg {
    Cpu,
    Gpu,
}

/// The renderer a command draws its frames with.
enum Backend {
    Cpu(Box<Renderer>),
    #[cfg(feature = "gpu")]
    Gpu(Box<phong_gpu::Gpu>),
}

impl Backend {
    /// The backend `--backend` names for `scene` (the GPU's adapter found
    /// now; a sample count it draws more of than asked is said once).
    fn new(arg: BackendArg, scene: &Scene) -> Result<Backend> {
        match arg {
            BackendArg::Cpu => Ok(Backend::Cpu(Box::default())),
            #[cfg(feature = "gpu")]
            BackendArg::Gpu => {
                let gpu = phong_gpu::Gpu::new()?;
                let asked = scene.output.samples.max(1);
                if let Some(n) = gpu.samples_for(asked).filter(|&n| n != asked) {
                    eprintln!("phong: note: samples = {asked}: the GPU adapter draws {n} samples a pixel (the fewest it has of at least {asked}, as GL gives)");
                }
                Ok(Backend::Gpu(Box::new(gpu)))
            }
            #[cfg(not(feature = "gpu"))]
            BackendArg::Gpu => {
                let _ = scene;
                bail!("--backend gpu: this phong was built without the GPU backend (cargo feature `gpu`)")
            }
        }
    }

    /// One frame of `scene`.
    fn render(&mut self, scene: &Scene, options: &RenderOptions) -> Result<phong::Framebuffer> {
        match self {
            Backend::Cpu(r) => Ok(r.render(scene, options)),
            #[cfg(feature = "gpu")]
            Backend::Gpu(g) => Ok(g.render(scene, options)?),
        }
    }

    /// One frame of `scene` as written: RGB, or RGBA with a transparent
    /// background.
    fn picture(&mut self, scene: &Scene, options: &RenderOptions, transparent: bool) -> Result<Picture> {
        match self {
            Backend::Cpu(r) => Ok(picture(r, scene, options, transparent)),
            #[cfg(feature = "gpu")]
            Backend::Gpu(g) => {
                let pixels = if transparent { g.render_rgba(scene, options)? } else { g.render(scene, options)?.rgb };
                Ok(Picture::of(scene, pixels))
            }
        }
    }

    /// [`Backend::picture`] and the frame's attachments, which are the CPU
    /// pipeline's whichever backend drew (on the CPU, from the colour's
    /// own geometry pass).
    fn picture_and_attachments(
        &mut self,
        scene: &Scene,
        options: &RenderOptions,
        transparent: bool,
        wanted: phong::Wanted,
    ) -> Result<(Picture, phong::Attachments)> {
        match self {
            Backend::Cpu(r) => {
                let (pixels, a) = r.render_with_attachments(scene, options, wanted, transparent);
                Ok((Picture::of(scene, pixels), a))
            }
            #[cfg(feature = "gpu")]
            Backend::Gpu(_) => Ok((
                self.picture(scene, options, transparent)?,
                Renderer::default().attachments(scene, options, wanted),
            )),
        }
    }

    /// `render` into `fb` (the CPU backend reuses its memory).
    fn render_into(&mut self, scene: &Scene, options: &RenderOptions, fb: &mut phong::Framebuffer) -> Result<()> {
        match self {
            Backend::Cpu(r) => r.render_into(scene, options, fb),
            #[cfg(feature = "gpu")]
            Backend::Gpu(g) => *fb = g.render(scene, options)?,
        }
        Ok(())
    }
}

#[derive(Clone, Copy, ValueEnum)]
enum ShadingArg {
    Phong,
    Gouraud,
    Flat,
}

impl ShadingArg {
    fn get(self) -> Shading {
        match self {
            ShadingArg::Phong => Shading::Phong,
            ShadingArg::Gouraud => Shading::Gouraud,
            ShadingArg::Flat => Shading::Flat,
        }
    }
}

#[derive(Clone, Copy, ValueEnum)]
enum FormatArg {
    Png,
    Jpeg,
}

#[derive(Clone, Copy, ValueEnum)]
enum FilterArg {
    Nearest,
    Bilinear,
    Trilinear,
}

fn main() -> ExitCode {
    interrupt::install();
    std::panic::set_hook(Box::new(|info| {
        // a bug, but still one line
        let msg = info.payload_as_str().unwrap_or("a panic");
        let at = info.location().map(|l| format!(" at {}:{}", l.file(), l.line())).unwrap_or_default();
        eprintln!("phong: internal error (please report it): {}{at}", msg.replace('\n', " "));
    }));
    let cli = Cli::parse();
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        // (the errors were printed as they came)
        Err(e) if e.is::<Quiet>() => ExitCode::from(1),
        Err(e) => {
            // one line: the chain of causes joined
            let msg = format!("{e:#}").replace('\n', " ");
            eprintln!("phong: {msg}");
            ExitCode::from(1)
        }
    }
}

/// A failure already reported on stderr: exit status 1, nothing more said.
#[derive(Debug)]
struct Quiet;

impl std::fmt::Display for Quiet {
    fn fmt(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        f.write_str("failed")
    }
}

impl std::error::Error for Quiet {}

fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Render { input, out, common, terms, arrays } => {
            let terms = Terms::parse_list(&terms).map_err(|e| anyhow!("--terms: {e}"))?;
            let scene = load(&input, &common)?;
            let options = RenderOptions { terms, ..common.options() };
            let mut backend = Backend::new(common.backend, &scene)?;
            let transparent = common.look.transparent;
            if !arrays.any() {
                let picture = with_threads(common.threads, || backend.picture(&scene, &options, transparent))??;
                return save_picture(&picture, &out.output);
            }
            let (picture, attachments) = with_threads(common.threads, || {
                backend.picture_and_attachments(&scene, &options, transparent, arrays.wanted())
            })??;
            save_picture(&picture, &out.output)?;
            arrays.write(&attachments)
        }
        Command::Terms { input, out, common } => {
            common.opaque("terms")?;
            let scene = load(&input, &common)?;
            let base = common.options();
            let mut renderer = Backend::new(common.backend, &scene)?;
            let panels = with_threads(common.threads, || -> Result<_> {
                let mut panels = Vec::new();
                for name in Terms::NAMES {
                    let terms = Terms::only(name).unwrap_or(Terms::ALL);
                    panels.push((name, renderer.render(&scene, &RenderOptions { terms, ..base })?));
                }
                panels.push(("sum", renderer.render(&scene, &RenderOptions { terms: Terms::ALL, ..base })?));
                Ok(panels)
            })??;
            let refs: Vec<(&str, &phong::Framebuffer)> = panels.iter().map(|(n, fb)| (*n, fb)).collect();
            save(&phong::sheet::contact_sheet(&refs), &out.output)
        }
        Command::Compare { input, out, common } => {
            if common.shading.is_some() {
                bail!("--shading: compare shows all three; expected no --shading");
            }
            common.opaque("compare")?;
            let scene = load(&input, &common)?;
            let base = common.options();
            let modes = [("flat", Shading::Flat), ("gouraud", Shading::Gouraud), ("phong", Shading::Phong)];
            let mut renderer = Backend::new(common.backend, &scene)?;
            let panels = with_threads(common.threads, || -> Result<Vec<_>> {
                modes
                    .iter()
                    .map(|&(name, s)| Ok((name, renderer.render(&scene, &RenderOptions { shading: Some(s), ..base })?)))
                    .collect()
            })??;
            let refs: Vec<(&str, &phong::Framebuffer)> = panels.iter().map(|(n, fb)| (*n, fb)).collect();
            save(&phong::sheet::contact_sheet(&refs), &out.output)
        }
        Command::Demo { out, common } => {
            let scene = load(Path::new("demo"), &common)?;
            let options = common.options();
            let mut backend = Backend::new(common.backend, &scene)?;
            let transparent = common.look.transparent;
            let picture = with_threads(common.threads, || backend.picture(&scene, &options, transparent))??;
            save_picture(&picture, &out.output)
        }
        Command::Explain { input, pixels, json, terms, common } => {
            common.cpu_only("explain")?;
            let terms = Terms::parse_list(&terms).map_err(|e| anyhow!("--terms: {e}"))?;
            let pixels = pixels.iter().map(|p| parse_pixel(p)).collect::<Result<Vec<_>>>()?;
            common.opaque("explain")?;
            let scene = load(&input, &common)?;
            let options = RenderOptions { terms, ..common.options() };
            let explained = with_threads(common.threads, || phong::explain::explain(&scene, &options, &pixels))??;
            if json {
                println!("{}", serde_json::to_string_pretty(&explained).context("cannot write the JSON")?);
            } else {
                let colour = std::io::IsTerminal::is_terminal(&std::io::stdout());
                for e in &explained {
                    print!("{}", phong::explain::text::table(e, colour));
                }
            }
            Ok(())
        }
        Command::Batch { inputs, output, format, jobs, skip_existing, manifest, depth, shard, common } => {
            common.cpu_only("batch")?;
            let shard = shard.shard(|name| std::env::var(name).ok())?;
            let format = match format {
                FormatArg::Png => phong::ImageFormat::Png,
                FormatArg::Jpeg => phong::ImageFormat::Jpeg,
            };
            let batch = batch::Batch {
                outdir: &output,
                format,
                jobs,
                skip_existing,
                manifest: manifest.as_deref(),
                depth,
                common: &common,
            };
            if batch.run(&inputs, shard)? {
                Ok(())
            } else {
                Err(Quiet.into())
            }
        }
        Command::Thumbnail { input, output, pixels, common } => {
            common.0.cpu_only("thumbnail")?;
            let mut common = common.0;
            if common.size_given() {
                bail!("--width/--height: a thumbnail is square: expected --size N");
            }
            if !(1..=4096).contains(&pixels) {
                bail!("--size {pixels}: expected 1 ..= 4096 pixels");
            }
            common.width = Some(pixels);
            common.height = Some(pixels);
            common.look.transparent = common.look.background.is_none();
            let scene = load(&input, &common)?;
            let options = common.options();
            let transparent = common.look.transparent;
            let picture =
                with_threads(common.threads, || picture(&mut Renderer::default(), &scene, &options, transparent))?;
            save_picture(&picture, &output)
        }
        Command::Turntable { input, output, frames, seconds, assemble, shard, common } => {
            common.cpu_only("turntable")?;
            if let Some(folder) = assemble {
                return turntable::assemble(&folder, &output, seconds);
            }
            let input = input.ok_or_else(|| anyhow!("expected a scene or mesh file (or --assemble FOLDER)"))?;
            let shard = shard.shard(|name| std::env::var(name).ok())?;
            turntable::Turntable { frames, seconds, out: &output, common: &common }.render(&input, shard)
        }
        Command::View { input: _, look, backend: _ } => {
            // checked here, so that a bad flag is one line before any window
            look.look().map_err(anyhow::Error::msg)?;
            look.size().map_err(anyhow::Error::msg)?;
            // the window lives in its own program, so that this one builds
            // without a GUI toolkit
            let exe = std::env::current_exe().context("cannot find this program's folder")?;
            let viewer = exe.with_file_name(if cfg!(windows) { "phong-view.exe" } else { "phong-view" });
            if !viewer.exists() {
                bail!(
                    "{}: the viewer is not built: expected it beside phong (build it with `cargo build --release -p phong-view`, about 3 minutes)",
                    viewer.display()
                );
            }
            // the viewer takes the same flags: passed on as given
            let flags = std::env::args_os().skip_while(|a| a != "view").skip(1);
            let status = std::process::Command::new(&viewer)
                .args(flags)
                .status()
                .with_context(|| format!("{}: cannot start the viewer", viewer.display()))?;
            if !status.success() {
                bail!("{}: the viewer exited with {status}", viewer.display());
            }
            Ok(())
        }
        Command::Bench { input, frames, phases, fresh_shadows, interaction, common } => {
            if frames == 0 {
                bail!("--frames 0: expected at least 1 frame");
            }
            common.opaque("bench")?;
            let mut scene = load(&input, &common)?;
            let options = common.options();
            let threads = common.threads.unwrap_or_else(default_threads);
            let mut renderer = Backend::new(common.backend, &scene)?;
            #[cfg(feature = "gpu")]
            if let Backend::Gpu(g) = &renderer {
                eprintln!("phong: GPU adapter {}", g.adapter());
            }
            let frames_timed = with_threads(Some(threads), || -> Result<_> {
                let mut fb = renderer.render(&scene, &options)?; // warm-up (and the GPU's uploads)
                (0..frames)
                    .map(|i| {
                        match (interaction, &mut renderer) {
                            (Some(change), _) => change.apply(&mut scene, i + 1),
                            // the same scene each frame: timed whole, as GL draws
                            // it, not from the kept geometry
                            (None, Backend::Cpu(r)) => r.forget_geometry(),
                            #[cfg(feature = "gpu")]
                            (None, Backend::Gpu(_)) => {}
                        }
                        match (fresh_shadows, &mut renderer) {
                            (true, Backend::Cpu(r)) => r.forget_shadow_maps(),
                            #[cfg(feature = "gpu")]
                            (true, Backend::Gpu(g)) => g.forget_shadow_maps(),
                            _ => {}
                        }
                        // a frame: submitted to read back on the GPU
                        let t = Instant::now();
                        renderer.render_into(&scene, &options, &mut fb)?;
                        std::hint::black_box(&fb);
                        let (phases, gpu_ms) = match &renderer {
                            Backend::Cpu(r) => (r.last_frame, None),
                            #[cfg(feature = "gpu")]
                            Backend::Gpu(g) => (Default::default(), g.last_gpu_ms),
                        };
                        Ok((t.elapsed().as_secs_f64() * 1e3, phases, gpu_ms))
                    })
                    .collect::<Result<Vec<_>>>()
            })??;
            let ms = |f: fn(&(f64, phong::pipeline::FrameTimes, Option<f64>)) -> f64| {
                let mut v: Vec<f64> = frames_timed.iter().map(f).collect();
                v.sort_by(f64::total_cmp);
                v
            };
            let times = ms(|t| t.0);
            println!(
                "ms_per_frame median={:.3} min={:.3} max={:.3} frames={frames} threads={threads}",
                median(&times),
                times[0],
                times[times.len() - 1]
            );
            if phases && common.backend == BackendArg::Gpu {
                // the draw pass on the GPU, from timestamp queries
                let gpu: Vec<f64> = frames_timed.iter().filter_map(|t| t.2).collect();
                if gpu.is_empty() {
                    eprintln!("phases_ms gpu: this adapter has no timestamp queries");
                } else {
                    let mut gpu = gpu;
                    gpu.sort_by(f64::total_cmp);
                    eprintln!(
                        "phases_ms median gpu_draw={:.3} (timestamp queries around the shadow and draw passes)",
                        median(&gpu)
                    );
                }
            } else if phases {
                // (and how many timed frames kept the last frame's geometry)
                let kept = match &renderer {
                    Backend::Cpu(r) => r.kept_geometry_frames,
                    #[cfg(feature = "gpu")]
                    Backend::Gpu(_) => 0,
                };
                eprintln!(
                    "phases_ms median shadows={:.3} geometry={:.3} binning={:.3} tiles={:.3} kept_geometry={kept}",
                    median(&ms(|t| t.1.shadows.as_secs_f64() * 1e3)),
                    median(&ms(|t| t.1.geometry.as_secs_f64() * 1e3)),
                    median(&ms(|t| t.1.binning.as_secs_f64() * 1e3)),
                    median(&ms(|t| t.1.tiles.as_secs_f64() * 1e3)),
                );
            }
            Ok(())
        }
    }
}

/// `X,Y` as a pixel.
fn parse_pixel(p: &str) -> Result<(u32, u32)> {
    let bad = || anyhow!("--pixel {p}: expected X,Y, two whole numbers (0,0 is the top-left pixel)");
    let (x, y) = p.split_once(',').ok_or_else(bad)?;
    Ok((x.trim().parse().map_err(|_| bad())?, y.trim().parse().map_err(|_| bad())?))
}

/// The median of sorted, non-empty `v`.
fn median(v: &[f64]) -> f64 {
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        (v[n / 2 - 1] + v[n / 2]) / 2.0
    }
}

impl CommonArgs {
    fn options(&self) -> RenderOptions {
        let filter = match self.filter {
            FilterArg::Nearest => Filter::Nearest,
            FilterArg::Bilinear => Filter::Bilinear,
            FilterArg::Trilinear => Filter::Trilinear,
        };
        RenderOptions { filter, shading: self.shading.map(ShadingArg::get), ..RenderOptions::default() }
    }

    fn limits(&self) -> Result<Limits> {
        Ok(phong::scene::source::parse_limits(&self.limits)?)
    }

    /// What makes a scene from the input: the size, samples, limits and
    /// look options, checked.
    fn source_options(&self) -> Result<SourceOptions> {
        Ok(SourceOptions {
            width: self.width,
            height: self.height,
            size: self.look.size().map_err(anyhow::Error::msg)?,
            samples: self.samples,
            gltf_maps: self.gltf_maps,
            limits: self.limits()?,
            look: self.look.look().map_err(anyhow::Error::msg)?,
        })
    }

    /// Refuses --transparent for a `command` that writes no such image.
    /// Refuses `--backend gpu` for a command the GPU backend does not run yet.
    fn cpu_only(&self, command: &str) -> Result<()> {
        if self.backend == BackendArg::Gpu {
            bail!("--backend gpu: {command} runs on the CPU only for now; expected --backend cpu");
        }
        Ok(())
    }

    fn opaque(&self, command: &str) -> Result<()> {
        if self.look.transparent {
            bail!(
                "--transparent: {command} does not take it; expected it on render, demo, batch, thumbnail or turntable"
            );
        }
        Ok(())
    }

    /// Whether the output size is given on the command line.
    fn size_given(&self) -> bool {
        self.width.is_some() || self.height.is_some() || self.look.size.is_some()
    }

    /// The output size: the flags where given, else `w` × `h`.
    fn size(&self, w: u32, h: u32) -> Result<(u32, u32)> {
        Ok(self.source_options()?.size_or(w, h)?)
    }
}

/// More threads than this is a typo, not a machine.
const MAX_THREADS: usize = 1024;

fn default_threads() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

/// A scene file, or a mesh file framed as a viewer would show it; `demo`
/// (where no such file is) the built-in demo scene. What the files hold
/// that is not drawn is said on stderr, once.
fn load(input: &Path, common: &CommonArgs) -> Result<Scene> {
    let scene = phong::scene::source::load(&Source::named(input), &common.source_options()?)?;
    for note in &scene.notes {
        eprintln!("phong: note: {note}");
    }
    Ok(scene)
}

fn with_threads<T: Send>(threads: Option<usize>, f: impl FnOnce() -> T + Send) -> Result<T> {
    let n = threads.unwrap_or_else(default_threads);
    if !(1..=MAX_THREADS).contains(&n) {
        bail!("--threads {n}: expected 1 ..= {MAX_THREADS} threads");
    }
    // (WebAssembly under WASI has no threads to start: one thread is the
    // current one, as on the web page; `phong bench` there times the
    // page's renderer)
    #[cfg(target_family = "wasm")]
    if n == 1 {
        return Ok(f());
    }
    let pool = rayon::ThreadPoolBuilder::new().num_threads(n).build().context("cannot start the worker threads")?;
    Ok(pool.install(f))
}

/// A frame as written: 8-bit RGB, or RGBA over a transparent background.
struct Picture {
    width: u32,
    height: u32,
    /// 3 or 4 bytes a pixel, rows top to bottom.
    pixels: Vec<u8>,
}

/// Renders one frame of `scene`, with a transparent background or not.
fn picture(renderer: &mut Renderer, scene: &Scene, options: &RenderOptions, transparent: bool) -> Picture {
    Picture::of(scene, renderer.render_pixels(scene, options, transparent))
}

impl Picture {
    /// `pixels` at `scene`'s size.
    fn of(scene: &Scene, pixels: Vec<u8>) -> Picture {
        Picture { width: scene.output.width, height: scene.output.height, pixels }
    }
}

/// The format `path`'s extension names: JPEG for .jpg and .jpeg, else PNG.
fn format_of(path: &Path) -> phong::ImageFormat {
    match path.extension().and_then(|e| e.to_str()) {
        Some(e) if e.eq_ignore_ascii_case("jpg") || e.eq_ignore_ascii_case("jpeg") => phong::ImageFormat::Jpeg,
        _ => phong::ImageFormat::Png,
    }
}

/// Writes `picture` atomically in the format its path's extension names.
fn save_picture(picture: &Picture, path: &Path) -> Result<()> {
    let format = format_of(path);
    if format == phong::ImageFormat::Jpeg && picture.pixels.len() == 4 * (picture.width * picture.height) as usize {
        bail!("{}: JPEG has no alpha: expected a .png output with --transparent", path.display());
    }
    let _guard = interrupt::Cleanup::new(&phong::temp_path(path));
    phong::save_image(&picture.pixels, picture.width, picture.height, format, path)
        .with_context(|| format!("{}: cannot write the image", path.display()))
}

fn save(fb: &phong::Framebuffer, path: &Path) -> Result<()> {
    // an interrupt while the temporary file exists removes it
    let _guard = interrupt::Cleanup::new(&phong::temp_path(path));
    phong::save_png(fb, path).with_context(|| format!("{}: cannot write the image", path.display()))
}
