//! `render(source, **options)`'s options: the command line's, with the same
//! names in snake case and the same defaults, checked by the same code
//! (`phong::scene::args::LookArgs`, `phong::scene::source`), so that the
//! same options give the same bytes. Its messages name the option as
//! Python spells it (`light_dir=…`, not `--light-dir …`).

use phong::lighting::Terms;
use phong::options::{Filter, Shading};
use phong::scene::args::LookArgs;
use phong::scene::source::SourceOptions;
use phong::RenderOptions;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString};

use crate::error;

/// What `outputs=` may name.
pub const OUTPUTS: [&str; 7] = ["color", "depth", "normal", "position", "object_id", "triangle_id", "mask"];

/// Every option `render` takes.
const NAMES: [&str; 25] = [
    "width",
    "height",
    "size",
    "view",
    "azimuth",
    "elevation",
    "up",
    "zoom",
    "fov",
    "background",
    "color",
    "light_dir",
    "transparent",
    "terms",
    "shading",
    "samples",
    "filter",
    "shadow",
    "ground",
    "threads",
    "backend",
    "outputs",
    "gltf_maps",
    "vertex_colors",
    "limits",
];

/// Where frames are drawn.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Backend {
    /// phong's own pipeline.
    Cpu,
    /// The chapter's shaders through wgpu.
    Gpu,
}

/// Which arrays a frame carries.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Outputs {
    pub color: bool,
    pub depth: bool,
    pub normal: bool,
    pub position: bool,
    pub object_id: bool,
    pub triangle_id: bool,
    pub mask: bool,
}

impl Outputs {
    /// Whether any attachment beside the colour is asked for.
    pub fn attachments(&self) -> bool {
        self.depth || self.normal || self.position || self.object_id || self.triangle_id || self.mask
    }

    /// What the library's attachment pass is asked to fill.
    pub fn wanted(&self) -> phong::Wanted {
        phong::Wanted { position: self.position, normal: self.normal, ids: self.object_id || self.triangle_id }
    }
}

/// The options, read and checked.
#[derive(Clone, Debug)]
pub struct Options {
    pub source: SourceOptions,
    pub render: RenderOptions,
    pub transparent: bool,
    pub threads: Option<usize>,
    pub backend: Backend,
    pub outputs: Outputs,
}

/// More threads than this is a typo, not a machine.
const MAX_THREADS: usize = 1024;

/// A message from the library's option checks (`--light-dir 0,0,0:
/// expected …`) as Python names the option (`light_dir=0,0,0: expected …`).
pub fn pythonic(message: &str) -> String {
    let Some(rest) = message.strip_prefix("--") else { return message.to_string() };
    let end = rest.find([' ', ':', '/']).unwrap_or(rest.len());
    let (flag, tail) = rest.split_at(end);
    let name = flag.replace('-', "_");
    match tail.strip_prefix(' ') {
        Some(value) => format!("{name}={value}"),
        None => format!("{name}{tail}"),
    }
}

/// A Python value as the text the command line would have been given: a
/// string as it is, a sequence of numbers joined by commas (each as
/// Python's `repr`, which reads back to the same float).
fn text(name: &str, v: &Bound<'_, PyAny>, what: &str) -> PyResult<String> {
    if let Ok(s) = v.cast::<PyString>() {
        return Ok(s.to_cow()?.to_string());
    }
    let numbers: Result<Vec<f64>, _> = v.extract();
    match numbers {
        Ok(n) => Ok(n.iter().map(|x| format!("{x:?}")).collect::<Vec<_>>().join(",")),
        Err(_) => Err(error(format!("{name}={}: expected {what}", repr(v)))),
    }
}

/// `repr(v)`, for messages.
pub fn repr(v: &Bound<'_, PyAny>) -> String {
    v.repr().map(|r| r.to_string()).unwrap_or_else(|_| "?".into())
}

fn number<T: for<'a, 'py> FromPyObject<'a, 'py>>(name: &str, v: &Bound<'_, PyAny>, what: &str) -> PyResult<T> {
    v.extract().map_err(|_| error(format!("{name}={}: expected {what}", repr(v))))
}

fn flag(name: &str, v: &Bound<'_, PyAny>) -> PyResult<bool> {
    number(name, v, "True or False")
}

fn choice<T: Copy>(name: &str, v: &Bound<'_, PyAny>, choices: &[(&str, T)]) -> PyResult<T> {
    let names: Vec<&str> = choices.iter().map(|c| c.0).collect();
    let s: String = number(name, v, &format!("one of {}", names.join(", ")))?;
    choices
        .iter()
        .find(|c| c.0 == s)
        .map(|c| c.1)
        .ok_or_else(|| error(format!("{name}={s:?}: expected one of {}", names.join(", "))))
}

/// The names of a string or a sequence of strings.
fn names(name: &str, v: &Bound<'_, PyAny>) -> PyResult<Vec<String>> {
    if let Ok(s) = v.cast::<PyString>() {
        return Ok(s.to_cow()?.split(',').map(|n| n.trim().to_string()).collect());
    }
    v.extract().map_err(|_| error(format!("{name}={}: expected a list of names", repr(v))))
}

impl Options {
    /// Reads `kwargs`; an unknown name is an error listing the known ones.
    pub fn read(kwargs: Option<&Bound<'_, PyDict>>) -> PyResult<Options> {
        let mut look = LookArgs::default();
        let mut source = SourceOptions::default();
        let mut render = RenderOptions::default();
        let mut o = Options {
            source: SourceOptions::default(),
            render: RenderOptions::default(),
            transparent: false,
            threads: None,
            backend: Backend::Cpu,
            outputs: Outputs { color: true, ..Outputs::default() },
        };
        let mut limits: Vec<String> = Vec::new();
        for (key, v) in kwargs.into_iter().flatten() {
            let key: String = key.extract()?;
            let name = key.as_str();
            // None leaves an option at its default, as leaving it out does
            if v.is_none() && NAMES.contains(&name) {
                continue;
            }
            match name {
                "width" => source.width = Some(size(name, &v)?),
                "height" => source.height = Some(size(name, &v)?),
                "size" => {
                    let s = text(name, &v, "(width, height) or \"WxH\"")?;
                    look.size = Some(s.replace(',', "x"));
                }
                "view" => look.view = Some(number(name, &v, "a view name")?),
                "azimuth" => look.azimuth = Some(number(name, &v, "degrees")?),
                "elevation" => look.elevation = Some(number(name, &v, "degrees")?),
                "up" => look.up = Some(number(name, &v, "an axis: +x, -x, +y, -y, +z or -z")?),
                "zoom" => look.zoom = Some(number(name, &v, "a factor")?),
                "fov" => look.fov = Some(number(name, &v, "degrees")?),
                "background" => look.background = Some(text(name, &v, "a colour: (r, g, b) in 0–1 or \"#rrggbb\"")?),
                "color" => look.color = Some(text(name, &v, "a colour: (r, g, b) in 0–1 or \"#rrggbb\"")?),
                "light_dir" => look.light_dir = Some(text(name, &v, "(x, y, z)")?),
                "transparent" => look.transparent = flag(name, &v)?,
                "shadow" => look.shadow = Some(number(name, &v, "none, hard or pcf")?),
                "ground" => look.ground = flag(name, &v)?,
                "vertex_colors" => {
                    let on = flag(name, &v)?;
                    look.vertex_colors = on;
                    look.no_vertex_colors = !on;
                }
                "gltf_maps" => source.gltf_maps = flag(name, &v)?,
                "samples" => source.samples = Some(number(name, &v, "1, 2, 4 or 8")?),
                "terms" => {
                    let list = names(name, &v)?.join(",");
                    render.terms = Terms::parse_list(&list).map_err(|e| error(format!("terms={}: {e}", repr(&v))))?;
                }
                "shading" => {
                    render.shading = Some(choice(
                        name,
                        &v,
                        &[("phong", Shading::Phong), ("gouraud", Shading::Gouraud), ("flat", Shading::Flat)],
                    )?)
                }
                "filter" => {
                    render.filter = choice(
                        name,
                        &v,
                        &[
                            ("nearest", Filter::Nearest),
                            ("bilinear", Filter::Bilinear),
                            ("trilinear", Filter::Trilinear),
                        ],
                    )?
                }
                "threads" => {
                    let n: i64 = number(name, &v, "a whole number of threads")?;
                    if !(1..=MAX_THREADS as i64).contains(&n) {
                        return Err(error(format!("threads={n}: expected 1 ..= {MAX_THREADS} threads")));
                    }
                    o.threads = Some(n as usize);
                }
                "backend" => o.backend = choice(name, &v, &[("cpu", Backend::Cpu), ("gpu", Backend::Gpu)])?,
                "outputs" => {
                    let mut out = Outputs::default();
                    for n in names(name, &v)? {
                        let slot = match n.as_str() {
                            "color" => &mut out.color,
                            "depth" => &mut out.depth,
                            "normal" => &mut out.normal,
                            "position" => &mut out.position,
                            "object_id" => &mut out.object_id,
                            "triangle_id" => &mut out.triangle_id,
                            "mask" => &mut out.mask,
                            other => {
                                return Err(error(format!(
                                    "outputs: {other:?} is not an output: expected some of {}",
                                    OUTPUTS.join(", ")
                                )))
                            }
                        };
                        *slot = true;
                    }
                    o.outputs = out;
                }
                "limits" => {
                    let d = v.cast::<PyDict>().map_err(|_| {
                        error(format!("limits={}: expected a dict such as {{\"triangles\": 10_000_000}}", repr(&v)))
                    })?;
                    for (k, n) in d.iter() {
                        let k: String = k.extract().map_err(|_| error("limits: expected names as keys"))?;
                        let value = match n.extract::<u64>() {
                            Ok(n) => n.to_string(),
                            Err(_) => number::<String>(&format!("limits[{k:?}]"), &n, "a whole number or \"max\"")?,
                        };
                        limits.push(format!("{}={value}", k.replace('_', "-")));
                    }
                }
                _ => {
                    return Err(error(format!("{name}: not an option of render: expected one of {}", NAMES.join(", "))))
                }
            }
        }
        let bad = |e: String| error(pythonic(&e));
        source.size = look.size().map_err(bad)?;
        source.look = look.look().map_err(bad)?;
        source.limits = phong::scene::source::parse_limits(&limits).map_err(|e| bad(e.to_string()))?;
        // the size's and the samples' checks, before any file is read
        source.check().map_err(|e| bad(e.to_string()))?;
        o.transparent = look.transparent;
        o.source = source;
        o.render = render;
        Ok(o)
    }
}

/// A width or height: a whole number (its range is checked with the size).
fn size(name: &str, v: &Bound<'_, PyAny>) -> PyResult<u32> {
    let n: i64 = number(name, v, "a whole number of pixels")?;
    u32::try_from(n).map_err(|_| error(format!("{name}={n}: expected 1 ..= 16384 pixels")))
}

#[cfg(test)]
mod tests {
    use super::pythonic;

    #[test]
    fn flags_become_keywords() {
        assert_eq!(pythonic("--light-dir 0,0,0: expected X,Y,Z"), "light_dir=0,0,0: expected X,Y,Z");
        assert_eq!(pythonic("--view: expected either"), "view: expected either");
        assert_eq!(pythonic("--width/--height: a"), "width/--height: a");
        assert_eq!(pythonic("a.obj: line 3"), "a.obj: line 3");
    }
}
