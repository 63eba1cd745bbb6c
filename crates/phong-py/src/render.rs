//! Rendering from Python: `phong.Renderer`, which keeps what it read and
//! drew (meshes and textures per file, the pipeline's buffers and shadow
//! maps) from call to call, and the module's `render` and `explain`.
//!
//! A render releases the GIL for all of its work, reading files included:
//! one Renderer used from several Python threads at once draws each call's
//! own image, each on a pipeline of its own (kept in a pool), so that two
//! threads render about twice as fast as one on two cores
//! (`threads=1` each; by default a render takes every core).

use std::collections::HashMap;
use std::path::PathBuf;
use std::sync::{Arc, Mutex};

use phong::scene::source::{Loaded, Source};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use crate::frame::Frame;
use crate::options::{Backend, Options};
use crate::source::{kind_of, Kind};
use crate::{error, phong_error};

/// A file read, as long as it is the same file: its path, length and
/// modification time, and the options that change what is read.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
struct FileKey {
    path: PathBuf,
    len: u64,
    modified: Option<std::time::SystemTime>,
    gltf_maps: bool,
    size_given: bool,
    limits: String,
}

/// A renderer that keeps meshes, textures and shadow maps across calls, as
/// the viewer does: ``Renderer().render(source, **options)`` draws what
/// ``phong.render`` draws, faster for many views of one model. Safe to use
/// from several threads at once.
#[pyclass(module = "phong", frozen)]
#[derive(Default)]
pub struct Renderer {
    /// Pipelines not in use (one per render in flight at most).
    pipelines: Mutex<Vec<phong::Renderer>>,
    /// Files read, by what they were.
    files: Mutex<HashMap<FileKey, Arc<Loaded>>>,
    /// Worker pools by thread count, not in use.
    pools: Mutex<HashMap<usize, Vec<rayon::ThreadPool>>>,
    /// The GPU backend, made on first use.
    #[cfg(feature = "gpu")]
    gpu: Mutex<Option<phong_gpu::Gpu>>,
}

/// What a render made, before it becomes NumPy arrays.
pub struct Drawn {
    pub width: u32,
    pub height: u32,
    /// RGB, or RGBA with a transparent background.
    pub color: Option<Vec<u8>>,
    pub attachments: Option<phong::Attachments>,
}

impl Renderer {
    /// The scene `source` and `options` make (files read with the GIL
    /// released, and kept where `keep`).
    fn scene(
        &self,
        py: Python<'_>,
        source: &Bound<'_, PyAny>,
        options: &Options,
        keep: bool,
    ) -> PyResult<phong::Scene> {
        let scene = match kind_of(source)? {
            Kind::Scene(s) => py.detach(|| s.for_options(&options.source)).map_err(phong_error)?,
            Kind::Path(path) => {
                let loaded = py.detach(|| self.read(&path, options, keep)).map_err(phong_error)?;
                py.detach(|| loaded.scene(&options.source)).map_err(phong_error)?
            }
        };
        crate::source::warn_notes(py, &scene.notes)?;
        Ok(scene)
    }

    /// The files of `path`, read or kept.
    fn read(&self, path: &std::path::Path, options: &Options, keep: bool) -> Result<Arc<Loaded>, phong::Error> {
        let source = Source::named(path);
        if matches!(source, Source::Demo) || !keep {
            return Ok(Arc::new(source.read(&options.source)?));
        }
        let meta = std::fs::metadata(path).ok();
        let key = FileKey {
            path: std::fs::canonicalize(path).unwrap_or_else(|_| path.to_owned()),
            len: meta.as_ref().map_or(0, |m| m.len()),
            modified: meta.as_ref().and_then(|m| m.modified().ok()),
            gltf_maps: options.source.gltf_maps,
            size_given: options.source.size_given(),
            limits: format!("{:?}", options.source.limits),
        };
        if let Some(l) = self.files.lock().ok().and_then(|f| f.get(&key).cloned()) {
            return Ok(l);
        }
        let loaded = Arc::new(source.read(&options.source)?);
        if let Ok(mut f) = self.files.lock() {
            f.insert(key, loaded.clone());
        }
        Ok(loaded)
    }

    /// Runs `f` on `threads` worker threads (all cores where `None`), on a
    /// pool of its own while it runs.
    fn on_threads<T: Send>(&self, threads: Option<usize>, f: impl FnOnce() -> T + Send) -> Result<T, phong::Error> {
        let Some(n) = threads else { return Ok(f()) };
        let pool = self.pools.lock().ok().and_then(|mut p| p.get_mut(&n).and_then(Vec::pop));
        let pool = match pool {
            Some(p) => p,
            None => rayon::ThreadPoolBuilder::new()
                .num_threads(n)
                .build()
                .map_err(|e| phong::Error::Invalid(format!("cannot start {n} worker threads: {e}")))?,
        };
        let out = pool.install(f);
        if let Ok(mut p) = self.pools.lock() {
            p.entry(n).or_default().push(pool);
        }
        Ok(out)
    }

    /// Draws `scene`: its colour and the attachments `options` ask for.
    fn draw(&self, scene: &phong::Scene, options: &Options) -> Result<Drawn, phong::Error> {
        let (width, height) = (scene.output.width, scene.output.height);
        let mut pipeline = self.pipelines.lock().ok().and_then(|mut p| p.pop()).unwrap_or_default();
        let outputs = options.outputs;
        let result = self.on_threads(options.threads, || -> Result<Drawn, phong::Error> {
            let cpu = options.backend == Backend::Cpu;
            if cpu && outputs.color && outputs.attachments() {
                // one geometry pass for both
                let (color, attachments) =
                    pipeline.render_with_attachments(scene, &options.render, outputs.wanted(), options.transparent);
                return Ok(Drawn { width, height, color: Some(color), attachments: Some(attachments) });
            }
            let color = match (outputs.color, options.backend) {
                (false, _) => None,
                (true, Backend::Cpu) => Some(pipeline.render_pixels(scene, &options.render, options.transparent)),
                (true, Backend::Gpu) => Some(self.gpu(scene, options)?),
            };
            let attachments =
                outputs.attachments().then(|| pipeline.attachments(scene, &options.render, outputs.wanted()));
            Ok(Drawn { width, height, color, attachments })
        })?;
        if let Ok(mut p) = self.pipelines.lock() {
            p.push(pipeline);
        }
        result
    }

    #[cfg(feature = "gpu")]
    fn gpu(&self, scene: &phong::Scene, options: &Options) -> Result<Vec<u8>, phong::Error> {
        let mut gpu = self.gpu.lock().map_err(|_| phong::Error::Invalid("the GPU backend failed before".into()))?;
        if gpu.is_none() {
            *gpu = Some(phong_gpu::Gpu::new().map_err(|e| phong::Error::Invalid(e.to_string()))?);
        }
        let g = gpu.as_mut().ok_or_else(|| phong::Error::Invalid("no GPU backend".into()))?;
        let pixels = if options.transparent {
            g.render_rgba(scene, &options.render)
        } else {
            g.render(scene, &options.render).map(|f| f.rgb)
        };
        pixels.map_err(|e| phong::Error::Invalid(e.to_string()))
    }

    #[cfg(not(feature = "gpu"))]
    fn gpu(&self, _: &phong::Scene, _: &Options) -> Result<Vec<u8>, phong::Error> {
        Err(phong::Error::Invalid(
            "backend=\"gpu\": this phong was built without the GPU backend (the Cargo feature `gpu`: pip install with \
             --config-settings=build-args=--features=gpu); expected backend=\"cpu\""
                .into(),
        ))
    }

    /// `render`, from any thread.
    pub fn render_frame(
        &self,
        py: Python<'_>,
        source: &Bound<'_, PyAny>,
        kwargs: Option<&Bound<'_, PyDict>>,
        keep: bool,
    ) -> PyResult<Frame> {
        let options = Options::read(kwargs)?;
        let scene = self.scene(py, source, &options, keep)?;
        let drawn = py.detach(|| caught(|| self.draw(&scene, &options)))?;
        Frame::new(py, drawn, &options)
    }
}

/// `f`, a panic inside it (a bug) said as a `phong.Error` instead of
/// reaching the interpreter.
fn caught<T>(f: impl FnOnce() -> Result<T, phong::Error>) -> PyResult<T> {
    match std::panic::catch_unwind(std::panic::AssertUnwindSafe(f)) {
        Ok(Ok(v)) => Ok(v),
        Ok(Err(e)) => Err(phong_error(e)),
        Err(panic) => {
            let msg = panic
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| panic.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "a panic".into());
            Err(error(format!("internal error (please report it): {}", msg.replace('\n', " "))))
        }
    }
}

#[pymethods]
impl Renderer {
    #[new]
    fn new() -> Renderer {
        Renderer::default()
    }

    /// Renders ``source`` (a path, "demo", a phong.Scene or a mesh object)
    /// with the command line's options; returns a phong.Frame.
    #[pyo3(signature = (source, **options))]
    fn render(
        &self,
        py: Python<'_>,
        source: &Bound<'_, PyAny>,
        options: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Frame> {
        self.render_frame(py, source, options, true)
    }

    /// Forgets the files read, so that the next render reads them again.
    fn clear(&self) {
        if let Ok(mut f) = self.files.lock() {
            f.clear();
        }
        if let Ok(mut p) = self.pipelines.lock() {
            p.clear();
        }
    }

    fn __repr__(&self) -> String {
        let files = self.files.lock().map(|f| f.len()).unwrap_or(0);
        format!("<phong.Renderer: {files} files kept>")
    }
}

/// Renders ``source`` (a path to a scene or mesh file, "demo", a
/// phong.Scene, or a mesh with .vertices and .faces such as a
/// trimesh.Trimesh) with the command line's options, in snake case: width,
/// height, view, azimuth, elevation, up, zoom, fov, background, color,
/// light_dir, transparent, terms, shading, samples, filter, shadow,
/// ground, threads, backend, gltf_maps, vertex_colors, limits, and
/// outputs=("color", "depth", "normal", "position", "object_id",
/// "triangle_id", "mask"). Returns a phong.Frame.
#[pyfunction]
#[pyo3(signature = (source, **options))]
pub fn render(py: Python<'_>, source: &Bound<'_, PyAny>, options: Option<&Bound<'_, PyDict>>) -> PyResult<Frame> {
    Renderer::default().render_frame(py, source, options, false)
}

/// Why pixels have their colours: for each (x, y) of ``pixels``, the
/// fields of ``phong explain --json`` (the winning fragment, n, v, each
/// light's l, n·l, r, r·v and terms, the sum, the 8-bit value, and the
/// fragments that lost), as a dict.
#[pyfunction]
#[pyo3(signature = (source, pixels, **options))]
pub fn explain<'py>(
    py: Python<'py>,
    source: &Bound<'py, PyAny>,
    pixels: &Bound<'py, PyAny>,
    options: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyList>> {
    let options = Options::read(options)?;
    if options.transparent {
        return Err(error("transparent: explain does not take it; expected it on render"));
    }
    if options.backend == Backend::Gpu {
        return Err(error("backend=\"gpu\": explain runs on the CPU only; expected backend=\"cpu\""));
    }
    let pixels: Vec<(i64, i64)> =
        pixels.extract().map_err(|_| error("pixels: expected a list of (x, y), whole numbers from the top left"))?;
    let pixels: Vec<(u32, u32)> = pixels
        .into_iter()
        .map(|(x, y)| match (u32::try_from(x), u32::try_from(y)) {
            (Ok(x), Ok(y)) => Ok((x, y)),
            _ => Err(error(format!("pixels: ({x}, {y}): expected whole numbers from 0, from the top left"))),
        })
        .collect::<PyResult<_>>()?;
    let r = Renderer::default();
    let scene = r.scene(py, source, &options, false)?;
    let explained = py.detach(|| {
        caught(|| r.on_threads(options.threads, || phong::explain::explain(&scene, &options.render, &pixels))?)
    })?;
    // the command line's JSON text, read by Python's json: the same
    // numbers (an f32 written as its shortest decimal, as --json writes it)
    let json = serde_json::to_string(&explained).map_err(|e| error(format!("cannot write the explanation: {e}")))?;
    let list = py.import("json")?.call_method1("loads", (json,))?;
    Ok(list.cast_into::<PyList>()?)
}
