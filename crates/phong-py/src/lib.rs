//! phong from Python: the extension module `phong._phong`, a thin shell over
//! the `phong` library, as the command line is.
//!
//! - [`options`]: `**options` read into the library's source and render
//!   options, with the command line's names and defaults;
//! - [`source`]: what is rendered (a path, `"demo"`, a [`scene::Scene`], a
//!   mesh object such as a `trimesh.Trimesh`), and NumPy arrays checked
//!   into meshes ([`arrays`]);
//! - [`render`]: [`render::Renderer`], which draws with the GIL released,
//!   and `render` / `explain`;
//! - [`frame`]: [`frame::Frame`], the colour and the attachments as NumPy
//!   arrays.
//!
//! Every failure is a `phong.Error` (a `ValueError`) whose message is
//! phong's one line; a Rust panic is caught and said as an internal
//! error, never let through to the interpreter.

mod arrays;
mod frame;
mod options;
mod render;
mod scene;
mod source;

use pyo3::prelude::*;

pyo3::create_exception!(
    phong,
    Error,
    pyo3::exceptions::PyValueError,
    "What phong refuses: a bad file, option or array, in one line that names it and what was expected."
);

/// A `phong.Error` with `message`.
pub(crate) fn error(message: impl std::fmt::Display) -> PyErr {
    Error::new_err(message.to_string())
}

/// The library's error as a `phong.Error`.
pub(crate) fn phong_error(e: phong::Error) -> PyErr {
    error(e)
}

#[pymodule]
fn _phong(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("Error", m.py().get_type::<Error>())?;
    m.add_class::<frame::Frame>()?;
    m.add_class::<scene::Scene>()?;
    m.add_class::<render::Renderer>()?;
    m.add_function(wrap_pyfunction!(render::render, m)?)?;
    m.add_function(wrap_pyfunction!(render::explain, m)?)?;
    m.add_function(wrap_pyfunction!(frame::image, m)?)?;
    m.add_function(wrap_pyfunction!(frame::unpickle, m)?)?;
    m.add("TERMS", phong::Terms::NAMES.to_vec())?;
    m.add("OUTPUTS", options::OUTPUTS.to_vec())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
