//! What a command renders, and how its options change it: a scene file, a
//! mesh file framed as a viewer opens it, objects made in memory (Python's
//! arrays) framed the same way, or the built-in demo; then the image size,
//! the sample count and the [`Look`] options applied, and the whole held
//! to the [`Limits`]. One definition for the `phong` program and the
//! Python package, so that the same options give the same bytes.
//!
//! Reading the files ([`Source::read`]) and making the scene from them
//! ([`Loaded::scene`]) are two steps, so that a renderer that draws one
//! model many times (Python's `Renderer`) reads its files once.

use std::path::{Path, PathBuf};

use glam::DVec3;

use super::look::Look;
use super::{Object, ObjectOptions, Scene};
use crate::error::{Error, Result};
use crate::limits::Limits;

/// The default image of a mesh alone, and of the demo.
pub const DEFAULT_SIZE: (u32, u32) = (1280, 720);

/// The options that make a scene from a source, each `None` (or off)
/// unless given: the command line's `--width`, `--height`, `--size`,
/// `--samples`, `--gltf-maps`, `--limit` and the [`Look`] flags.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SourceOptions {
    /// Pixels across (`--width`), replacing the scene's.
    pub width: Option<u32>,
    /// Pixels down (`--height`).
    pub height: Option<u32>,
    /// Both at once (`--size WxH`); not with `width` or `height`.
    pub size: Option<(u32, u32)>,
    /// Coverage samples a pixel: 1, 2, 4 or 8 (`--samples`).
    pub samples: Option<u32>,
    /// A mesh file's glTF emissive and normal maps (`--gltf-maps`).
    pub gltf_maps: bool,
    /// The limits on the input.
    pub limits: Limits,
    /// The camera and look options.
    pub look: Look,
}

impl SourceOptions {
    /// Whether the image size is given (then it replaces a scene file's).
    pub fn size_given(&self) -> bool {
        self.width.is_some() || self.height.is_some() || self.size.is_some()
    }

    /// The image size: the options' where given, else `w` × `h`; each
    /// side 1 ..= 16384.
    pub fn size_or(&self, w: u32, h: u32) -> Result<(u32, u32)> {
        let (w, h) = match self.size {
            Some(_) if self.width.is_some() || self.height.is_some() => {
                return Err(Error::Invalid("--size: expected either --size or --width/--height, not both".into()))
            }
            Some(size) => size,
            None => (self.width.unwrap_or(w), self.height.unwrap_or(h)),
        };
        let max = crate::limits::MAX_OUTPUT_SIZE;
        let check = |flag: &str, v: u32| {
            if (1..=max).contains(&v) {
                Ok(v)
            } else {
                Err(Error::Invalid(format!("--{flag} {v}: expected 1 ..= {max} pixels")))
            }
        };
        Ok((check("width", w)?, check("height", h)?))
    }

    /// The options' own checks, made before any file is read: the image
    /// size and the sample count.
    pub fn check(&self) -> Result<()> {
        self.size_or(1, 1)?;
        self.checked_samples().map(|_| ())
    }

    /// The sample count, where given, if it is one.
    fn checked_samples(&self) -> Result<Option<u32>> {
        match self.samples {
            Some(n) if ![1, 2, 4, 8].contains(&n) => {
                Err(Error::Invalid(format!("--samples {n}: expected 1, 2, 4 or 8")))
            }
            n => Ok(n),
        }
    }

    /// Sets the scene's sample count, where given.
    fn apply_samples(&self, scene: &mut Scene) -> Result<()> {
        if let Some(n) = self.checked_samples()? {
            scene.output.samples = n;
        }
        Ok(())
    }
}

/// What to render.
#[derive(Clone, Debug)]
pub enum Source {
    /// A scene file (`.toml`), or a mesh file (any other extension).
    Path(PathBuf),
    /// The built-in demo scene.
    Demo,
}

impl Source {
    /// `path`, where `demo` (when no such file exists) is the demo.
    pub fn named(path: &Path) -> Source {
        if path == Path::new("demo") && !path.exists() {
            Source::Demo
        } else {
            Source::Path(path.to_owned())
        }
    }

    /// Reads the files the source names (with `options`' limits and
    /// `--gltf-maps`): meshes and textures, not yet placed or framed.
    pub fn read(&self, options: &SourceOptions) -> Result<Loaded> {
        let path = match self {
            Source::Demo => return Ok(Loaded::Demo),
            Source::Path(p) => p,
        };
        let is_scene = path.extension().is_some_and(|e| e.eq_ignore_ascii_case("toml"));
        if is_scene {
            // a size given on the command line replaces the file's, so only
            // it is held to the pixel limit (in `Loaded::scene`)
            let mut limits = options.limits;
            if options.size_given() {
                limits.output_pixels = u64::MAX;
                limits.memory = u64::MAX;
            }
            let scene = crate::load::scene_with(path, &limits)?;
            Ok(Loaded::SceneFile { path: path.clone(), scene: Box::new(scene) })
        } else {
            let object_options = ObjectOptions { gltf_maps: options.gltf_maps, ..Default::default() };
            let (objects, up, notes) =
                crate::load::mesh_objects(path, &crate::load::FileSystem, &options.limits, object_options)?;
            Ok(Loaded::Objects { name: path.clone(), objects, up, notes })
        }
    }
}

/// A source's files, read: what [`Loaded::scene`] places, frames and
/// sizes. Its meshes and textures are shared (`Arc`) by every scene made
/// from it.
#[derive(Clone, Debug)]
pub enum Loaded {
    /// A scene file, as it says.
    SceneFile {
        /// The file, for messages.
        path: PathBuf,
        /// Its scene.
        scene: Box<Scene>,
    },
    /// Objects without a camera or lights: a mesh file's parts, or meshes
    /// made in memory; framed as a viewer opens a model.
    Objects {
        /// Where they came from, for messages (a path, or a name).
        name: PathBuf,
        /// The objects, in draw order.
        objects: Vec<Object>,
        /// The model's up axis (+y; +z for STL).
        up: DVec3,
        /// What the files held that is not drawn.
        notes: Vec<String>,
    },
    /// The built-in demo scene.
    Demo,
}

impl Loaded {
    /// The model's up axis: a bare model's file's (+y; +z for STL), a
    /// scene file's or the demo's camera's.
    pub fn up(&self) -> DVec3 {
        match self {
            Loaded::Demo => crate::demo::scene(1, 1).camera.up,
            Loaded::SceneFile { scene, .. } => scene.camera.up,
            Loaded::Objects { up, .. } => *up,
        }
    }

    /// The scene `options` make of it: the image size (a scene file's
    /// replaced where given; 1280 × 720 otherwise), the sample count, the
    /// look options (a bare model framed anew from them), checked against
    /// the limits.
    pub fn scene(&self, options: &SourceOptions) -> Result<Scene> {
        match self {
            Loaded::Demo => {
                let (w, h) = options.size_or(DEFAULT_SIZE.0, DEFAULT_SIZE.1)?;
                finish(crate::demo::scene(w, h), options, false, Path::new("demo"))
            }
            Loaded::SceneFile { path, scene } => {
                let mut scene = Scene::clone(scene);
                let (w, h) = options.size_or(scene.output.width, scene.output.height)?;
                scene.output.width = w;
                scene.output.height = h;
                finish(scene, options, false, path)
            }
            Loaded::Objects { name, objects, up, notes } => {
                let (w, h) = options.size_or(DEFAULT_SIZE.0, DEFAULT_SIZE.1)?;
                let mut scene = Scene::framing(objects.clone(), *up, w, h);
                scene.notes = notes.clone();
                finish(scene, options, true, name)
            }
        }
    }
}

/// The last step of every source: `options`' sample count and look
/// applied to `scene` (at its size already), `framed` saying whether its
/// camera and light were framed around a bare model (then framed anew
/// from the look options), and the whole checked against the limits
/// (`name` names it in the error).
pub fn finish(scene: Scene, options: &SourceOptions, framed: bool, name: &Path) -> Result<Scene> {
    finish_framed(scene, options, framed, framed, name)
}

/// [`finish`] for a scene whose camera was framed (`framed`) but whose
/// lights may be its own (`framed_light` false).
pub fn finish_framed(
    mut scene: Scene,
    options: &SourceOptions,
    framed: bool,
    framed_light: bool,
    name: &Path,
) -> Result<Scene> {
    options.apply_samples(&mut scene)?;
    options.look.apply_framed(&mut scene, framed, framed_light);
    crate::pipeline::limits::check_limits(&options.limits, &scene, name)?;
    Ok(scene)
}

/// The scene of `source` under `options`: [`Source::read`] then
/// [`Loaded::scene`].
pub fn load(source: &Source, options: &SourceOptions) -> Result<Scene> {
    source.read(options)?.scene(options)
}

/// `--limit NAME=N` arguments (N a whole number, `_` allowed, or `max`),
/// applied to the default limits.
pub fn parse_limits<S: AsRef<str>>(args: &[S]) -> Result<Limits> {
    let mut limits = Limits::default();
    for arg in args {
        let arg = arg.as_ref();
        let bad = || Error::Invalid(format!("--limit {arg}: expected NAME=N, N a whole number or `max`"));
        let (name, value) = arg.split_once('=').ok_or_else(bad)?;
        let value = match value.trim() {
            "max" => u64::MAX,
            v => v.replace('_', "").parse().map_err(|_| bad())?,
        };
        limits.set(name.trim(), value).map_err(|e| Error::Invalid(format!("--limit {arg}: {e}")))?;
    }
    Ok(limits)
}
