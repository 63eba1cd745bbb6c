//! What `render(source, …)` draws: a path (a scene file, any mesh file
//! phong reads) or `"demo"`, a `phong.Scene`, or a mesh object with
//! `.vertices` and `.faces` (a `trimesh.Trimesh`: its `vertex_normals`,
//! `visual.uv` with its texture, and `visual.vertex_colors` are used where
//! present), framed as a mesh file alone is.

use std::path::PathBuf;

use pyo3::prelude::*;
use pyo3::types::PyString;

use crate::error;
use crate::options::repr;
use crate::scene::Scene;

/// A `str` or `os.PathLike` as a path.
pub fn path_of(v: &Bound<'_, PyAny>) -> PyResult<PathBuf> {
    if let Ok(s) = v.cast::<PyString>() {
        return Ok(PathBuf::from(s.to_cow()?.as_ref()));
    }
    let os = v.py().import("os")?;
    let p = os.call_method1("fspath", (v,)).map_err(|_| error(format!("expected a path, got {}", repr(v))))?;
    let s: String = p.extract().map_err(|_| error(format!("{}: expected a path as text", repr(v))))?;
    Ok(PathBuf::from(s))
}

/// Says what the files held that is not drawn, as Python warnings (the
/// command line's `phong: note: …`).
pub fn warn_notes(py: Python<'_>, notes: &[String]) -> PyResult<()> {
    for note in notes {
        let message = std::ffi::CString::new(format!("phong: {note}")).unwrap_or_default();
        PyErr::warn(py, &py.get_type::<pyo3::exceptions::PyUserWarning>(), &message, 1)?;
    }
    Ok(())
}

/// What a source is, before options make a scene of it.
pub enum Kind {
    /// A path or `"demo"`.
    Path(PathBuf),
    /// A Scene, or a mesh object made into one.
    Scene(Box<Scene>),
}

/// Sorts out `source`; a mesh object's arrays are read here (with the
/// GIL), into a framed Scene.
pub fn kind_of(source: &Bound<'_, PyAny>) -> PyResult<Kind> {
    if let Ok(s) = source.cast::<Scene>() {
        return Ok(Kind::Scene(Box::new(s.borrow().clone())));
    }
    if source.hasattr("vertices")? && source.hasattr("faces")? {
        return mesh_object(source).map(|s| Kind::Scene(Box::new(s)));
    }
    if source.is_instance_of::<PyString>() || source.hasattr("__fspath__")? {
        return path_of(source).map(Kind::Path);
    }
    let kind = source.get_type().name().map(|n| n.to_string()).unwrap_or_default();
    Err(error(format!(
        "source: expected a path, \"demo\", a phong.Scene or a mesh with .vertices and .faces, got a {kind}"
    )))
}

/// `o.name`, where it exists and is not None.
fn attr<'py>(o: &Bound<'py, PyAny>, name: &str) -> PyResult<Option<Bound<'py, PyAny>>> {
    match o.getattr(name) {
        Ok(v) if !v.is_none() => Ok(Some(v)),
        _ => Ok(None),
    }
}

/// A mesh object (trimesh's, or anything with `.vertices` and `.faces`)
/// as a Scene of one object, framed at render.
fn mesh_object(m: &Bound<'_, PyAny>) -> PyResult<Scene> {
    let vertices = m.getattr("vertices")?;
    let faces = m.getattr("faces")?;
    let normals = attr(m, "vertex_normals")?;
    // trimesh: visual.kind is "vertex" for colours, "texture" for uvs and
    // a material image; None where it has neither
    let (mut uvs, mut colours, mut texture) = (None, None, None);
    if let Some(visual) = attr(m, "visual")? {
        let kind: Option<String> = attr(&visual, "kind")?.and_then(|k| k.extract().ok());
        match kind.as_deref() {
            Some("vertex") => colours = attr(&visual, "vertex_colors")?,
            Some("texture") => {
                uvs = attr(&visual, "uv")?;
                if let Some(material) = attr(&visual, "material")? {
                    let image = match attr(&material, "image")? {
                        Some(i) => Some(i),
                        None => attr(&material, "baseColorTexture")?,
                    };
                    if let Some(image) = image {
                        let np = m.py().import("numpy")?;
                        // a PIL image: its RGB(A) texels
                        let image = match image.hasattr("convert")? {
                            true => image.call_method1("convert", ("RGBA",))?,
                            false => image,
                        };
                        texture = Some(np.call_method1("asarray", (image,))?);
                    }
                }
            }
            _ => {}
        }
    }
    let mut scene = Scene::empty();
    scene.name = format!("{} mesh", m.get_type().name().map(|n| n.to_string()).unwrap_or_default());
    let kwargs = pyo3::types::PyDict::new(m.py());
    if let Some(n) = normals {
        kwargs.set_item("normals", n)?;
    }
    if let Some(uv) = uvs {
        kwargs.set_item("uvs", uv)?;
        if let Some(t) = texture {
            kwargs.set_item("texture", t)?;
        }
    }
    if let Some(c) = colours {
        kwargs.set_item("colors", c)?;
    }
    let py_scene = Bound::new(m.py(), scene)?;
    py_scene.call_method("add_mesh", (vertices, faces), Some(&kwargs))?;
    let scene = py_scene.borrow().clone();
    Ok(scene)
}
