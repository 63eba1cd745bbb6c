//! `phong.Frame`: what one render made, as NumPy arrays (handed over
//! without a copy), and `phong.image`, which shows any of them as a
//! picture in a notebook.

use numpy::ndarray::{Array2, Array3};
use numpy::{PyArray, PyArrayMethods};
use pyo3::exceptions::PyAttributeError;
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict};

use crate::error;
use crate::options::Options;
use crate::render::Drawn;

/// One rendered frame: ``color`` (H×W×3 uint8, ×4 with a transparent
/// background) and the outputs asked for: ``depth`` (H×W float32, the
/// distance along the view axis, +inf where nothing is drawn), ``normal``
/// and ``position`` (H×W×3 float32, world space, 0 where empty),
/// ``object_id`` and ``triangle_id`` (H×W int32, −1 where empty) and
/// ``mask`` (H×W bool). ``save(path)`` writes the image ``phong render``
/// writes; a notebook shows the frame.
#[pyclass(module = "phong", frozen)]
pub struct Frame {
    width: u32,
    height: u32,
    color: Option<Py<PyAny>>,
    depth: Option<Py<PyAny>>,
    normal: Option<Py<PyAny>>,
    position: Option<Py<PyAny>>,
    object_id: Option<Py<PyAny>>,
    triangle_id: Option<Py<PyAny>>,
    mask: Option<Py<PyAny>>,
    /// The colour's bytes, kept for saving and showing.
    pixels: Option<Vec<u8>>,
}

/// `values` (rows of `w` pixels of `c` components) as an (h, w[, c])
/// array, without a copy.
fn array<T: numpy::Element>(py: Python<'_>, values: Vec<T>, h: usize, w: usize, c: usize) -> PyResult<Py<PyAny>> {
    let bad = |e: numpy::ndarray::ShapeError| error(format!("internal error (please report it): {e}"));
    Ok(if c == 1 {
        PyArray::from_owned_array(py, Array2::from_shape_vec((h, w), values).map_err(bad)?).into_any().unbind()
    } else {
        PyArray::from_owned_array(py, Array3::from_shape_vec((h, w, c), values).map_err(bad)?).into_any().unbind()
    })
}

impl Frame {
    /// The arrays of `drawn`, as `options` asked.
    pub fn new(py: Python<'_>, drawn: Drawn, options: &Options) -> PyResult<Frame> {
        let (w, h) = (drawn.width as usize, drawn.height as usize);
        let o = options.outputs;
        let color = match &drawn.color {
            Some(px) => Some(array(py, px.clone(), h, w, px.len() / (w * h).max(1))?),
            None => None,
        };
        let mut f = Frame {
            width: drawn.width,
            height: drawn.height,
            color,
            depth: None,
            normal: None,
            position: None,
            object_id: None,
            triangle_id: None,
            mask: None,
            pixels: drawn.color,
        };
        if let Some(a) = drawn.attachments {
            if o.mask {
                f.mask = Some(array(py, a.depth.iter().map(|d| d.is_finite()).collect::<Vec<bool>>(), h, w, 1)?);
            }
            if o.depth {
                f.depth = Some(array(py, a.depth, h, w, 1)?);
            }
            if o.normal {
                f.normal = Some(array(py, a.normal.into_flattened(), h, w, 3)?);
            }
            if o.position {
                f.position = Some(array(py, a.position.into_flattened(), h, w, 3)?);
            }
            if o.object_id {
                f.object_id = Some(array(py, a.object, h, w, 1)?);
            }
            if o.triangle_id {
                f.triangle_id = Some(array(py, a.triangle, h, w, 1)?);
            }
        }
        Ok(f)
    }

    /// An output, or why it is not there.
    fn get(&self, py: Python<'_>, name: &str, v: &Option<Py<PyAny>>) -> PyResult<Py<PyAny>> {
        v.as_ref().map(|a| a.clone_ref(py)).ok_or_else(|| {
            PyAttributeError::new_err(format!(
                "{name}: not rendered: ask for it with outputs=(\"color\", \"{name}\", ...)"
            ))
        })
    }

    /// The colour's PNG (or JPEG) bytes.
    fn encoded(&self, format: phong::ImageFormat) -> PyResult<Vec<u8>> {
        let pixels = self.pixels.as_deref().ok_or_else(|| {
            error("color: not rendered, so there is no image to write: expected \"color\" among the outputs")
        })?;
        let mut out = Vec::new();
        phong::encode_image(pixels, self.width, self.height, format, &mut out)
            .map_err(|e| error(format!("cannot encode the image: {e}")))?;
        Ok(out)
    }
}

#[pymethods]
impl Frame {
    /// H×W×3 uint8 (×4 with a transparent background).
    #[getter]
    fn color(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        self.get(py, "color", &self.color)
    }

    /// H×W float32: the distance along the view axis; +inf where empty.
    #[getter]
    fn depth(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        self.get(py, "depth", &self.depth)
    }

    /// H×W×3 float32: the world-space n the fragment stage lit; 0 where empty.
    #[getter]
    fn normal(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        self.get(py, "normal", &self.normal)
    }

    /// H×W×3 float32: the world-space p; 0 where empty.
    #[getter]
    fn position(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        self.get(py, "position", &self.position)
    }

    /// H×W int32: the object (draw call) as explain counts them; −1 where empty.
    #[getter]
    fn object_id(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        self.get(py, "object_id", &self.object_id)
    }

    /// H×W int32: the triangle's index in its object's mesh; −1 where empty.
    #[getter]
    fn triangle_id(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        self.get(py, "triangle_id", &self.triangle_id)
    }

    /// H×W bool: where a fragment was drawn.
    #[getter]
    fn mask(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        self.get(py, "mask", &self.mask)
    }

    /// Pixels across.
    #[getter]
    fn width(&self) -> u32 {
        self.width
    }

    /// Pixels down.
    #[getter]
    fn height(&self) -> u32 {
        self.height
    }

    /// The names of the outputs the frame holds.
    #[getter]
    fn outputs(&self) -> Vec<&'static str> {
        self.fields().iter().filter(|(_, v)| v.is_some()).map(|(n, _)| *n).collect()
    }

    /// Writes the colour as ``phong render`` writes it: PNG (RGBA with a
    /// transparent background), or JPEG for a .jpg or .jpeg path;
    /// atomically, so that a failure leaves no partial file.
    fn save(&self, path: &Bound<'_, PyAny>) -> PyResult<()> {
        let path = crate::source::path_of(path)?;
        let jpeg = path
            .extension()
            .and_then(|e| e.to_str())
            .is_some_and(|e| e.eq_ignore_ascii_case("jpg") || e.eq_ignore_ascii_case("jpeg"));
        let format = if jpeg { phong::ImageFormat::Jpeg } else { phong::ImageFormat::Png };
        if jpeg && self.pixels.as_ref().is_some_and(|p| p.len() == 4 * (self.width * self.height) as usize) {
            return Err(error(format!("{}: JPEG has no alpha: expected a .png path with transparent", path.display())));
        }
        let bytes = self.encoded(format)?;
        phong::write_atomically(&path, |w| std::io::Write::write_all(w, &bytes))
            .map_err(|e| error(format!("{}: cannot write the image: {e}", path.display())))
    }

    /// The colour as PNG bytes (what a notebook shows).
    fn _repr_png_<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyBytes>> {
        Ok(PyBytes::new(py, &self.encoded(phong::ImageFormat::Png)?))
    }

    /// Pickling (a frame sent back from a Dask or multiprocessing worker):
    /// the colour's bytes and the arrays, which NumPy pickles.
    #[allow(clippy::type_complexity)]
    fn __reduce__<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<(Bound<'py, PyAny>, (u32, u32, Option<Bound<'py, PyBytes>>, Bound<'py, PyDict>))> {
        let arrays = PyDict::new(py);
        for (name, v) in self.fields() {
            if let Some(a) = v {
                arrays.set_item(name, a.clone_ref(py))?;
            }
        }
        let pixels = self.pixels.as_ref().map(|p| PyBytes::new(py, p));
        Ok((py.import("phong._phong")?.getattr("_frame")?, (self.width, self.height, pixels, arrays)))
    }

    fn __repr__(&self) -> String {
        format!("<phong.Frame {}×{}: {}>", self.width, self.height, self.outputs().join(", "))
    }
}

/// Any output of a frame as a picture (a Frame holding only ``color``, so
/// that a notebook shows it and ``save`` writes it): uint8 images as they
/// are; ``depth`` from near (white) to far (black), empty pixels black;
/// ``normal`` as (n + 1)/2 in r, g, b; ids as a colour per id, −1 black;
/// ``mask`` white on black.
#[pyfunction]
pub fn image(py: Python<'_>, array: &Bound<'_, PyAny>) -> PyResult<Frame> {
    let np = py.import("numpy")?;
    let a = np.call_method1("asarray", (array,))?;
    let shape: Vec<usize> = a.getattr("shape")?.extract()?;
    let kind: String = a.getattr("dtype")?.getattr("kind")?.extract()?;
    let (h, w, c) = match shape[..] {
        [h, w] => (h, w, 1),
        [h, w, c] if c == 3 || c == 4 => (h, w, c),
        _ => return Err(error(format!("image: expected an (H, W) or (H, W, 3) array, got shape {shape:?}"))),
    };
    if h == 0 || w == 0 {
        return Err(error("image: the array is empty"));
    }
    // the values in C order, as `dtype`
    fn values<T: numpy::Element + Copy>(
        np: &Bound<'_, PyModule>,
        a: &Bound<'_, PyAny>,
        dtype: &str,
    ) -> PyResult<Vec<T>> {
        let a = np.call_method1("ascontiguousarray", (a, dtype))?;
        Ok(a.cast_into::<numpy::PyArrayDyn<T>>()?.readonly().as_slice()?.to_vec())
    }
    let rgb: Vec<u8> = match (kind.as_str(), c) {
        ("u", 3 | 4) => return Ok(Frame::picture(w as u32, h as u32, values::<u8>(&np, &a, "uint8")?)),
        ("b", 1) => values::<u8>(&np, &a, "uint8")?.iter().flat_map(|&m| [m * 255; 3]).collect(),
        ("i" | "u", 1) => values::<i64>(&np, &a, "int64")?.iter().flat_map(|&id| id_colour(id)).collect(),
        ("f", _) => {
            let v = values::<f32>(&np, &a, "float32")?;
            if c == 1 {
                let finite = v.iter().copied().filter(|d| d.is_finite());
                let (lo, hi) = finite.fold((f32::INFINITY, f32::NEG_INFINITY), |(a, b), d| (a.min(d), b.max(d)));
                let span = (hi - lo).max(f32::MIN_POSITIVE);
                v.iter()
                    .flat_map(|&d| {
                        let g = if d.is_finite() { (255.0 * (1.0 - 0.85 * (d - lo) / span)).round() as u8 } else { 0 };
                        [g; 3]
                    })
                    .collect()
            } else {
                v.chunks_exact(c)
                    .flat_map(|n| {
                        let ch = |x: f32| {
                            if x.is_finite() {
                                ((x + 1.0) * 127.5).round().clamp(0.0, 255.0) as u8
                            } else {
                                0
                            }
                        };
                        if n[..3].iter().all(|&x| x == 0.0) {
                            [0; 3]
                        } else {
                            [ch(n[0]), ch(n[1]), ch(n[2])]
                        }
                    })
                    .collect()
            }
        }
        _ => return Err(error(format!("image: expected uint8, float, int or bool values, got kind {kind:?}"))),
    };
    Ok(Frame::picture(w as u32, h as u32, rgb))
}

/// A colour for object or triangle `id` (black for −1): spread over hues
/// by a hash so that neighbouring ids differ.
fn id_colour(id: i64) -> [u8; 3] {
    if id < 0 {
        return [0; 3];
    }
    let mut x = (id as u64 + 1).wrapping_mul(0x9E37_79B9_7F4A_7C15);
    x ^= x >> 29;
    [(x & 0xff) as u8 | 0x40, ((x >> 8) & 0xff) as u8 | 0x40, ((x >> 16) & 0xff) as u8 | 0x40]
}

impl Frame {
    /// The outputs by name, in `phong.OUTPUTS`' order.
    fn fields(&self) -> [(&'static str, &Option<Py<PyAny>>); 7] {
        [
            ("color", &self.color),
            ("depth", &self.depth),
            ("normal", &self.normal),
            ("position", &self.position),
            ("object_id", &self.object_id),
            ("triangle_id", &self.triangle_id),
            ("mask", &self.mask),
        ]
    }
}

/// A pickled frame back (what `Frame.__reduce__` gave).
#[pyfunction]
#[pyo3(name = "_frame")]
pub fn unpickle(width: u32, height: u32, pixels: Option<Vec<u8>>, arrays: &Bound<'_, PyDict>) -> PyResult<Frame> {
    let n = width as usize * height as usize;
    if let Some(p) = &pixels {
        if p.len() != 3 * n && p.len() != 4 * n {
            return Err(error(format!("a pickled Frame: {} colour bytes for {width}×{height} pixels", p.len())));
        }
    }
    let get = |name: &str| -> PyResult<Option<Py<PyAny>>> { Ok(arrays.get_item(name)?.map(Bound::unbind)) };
    Ok(Frame {
        width,
        height,
        color: get("color")?,
        depth: get("depth")?,
        normal: get("normal")?,
        position: get("position")?,
        object_id: get("object_id")?,
        triangle_id: get("triangle_id")?,
        mask: get("mask")?,
        pixels,
    })
}

impl Frame {
    /// A frame of colour only.
    fn picture(width: u32, height: u32, pixels: Vec<u8>) -> Frame {
        Python::attach(|py| {
            let c = pixels.len() / (width * height) as usize;
            let color = array(py, pixels.clone(), height as usize, width as usize, c).ok();
            Frame {
                width,
                height,
                color,
                depth: None,
                normal: None,
                position: None,
                object_id: None,
                triangle_id: None,
                mask: None,
                pixels: Some(pixels),
            }
        })
    }
}
