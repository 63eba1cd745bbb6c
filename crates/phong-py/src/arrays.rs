//! NumPy arrays into the library's types, checked: shapes, dtypes (lossless
//! conversions made: float64 vertices, int64 faces; floats for indices
//! refused), finite values, face indices in range. Each refusal names the
//! array and what was expected.

use glam::{Vec2, Vec3};
use numpy::{PyReadonlyArrayDyn, PyUntypedArrayMethods};
use pyo3::prelude::*;

use crate::error;

/// `v` as a C-contiguous array of `dtype` (NumPy's `ascontiguousarray`),
/// after checking that its dtype's kind is one of `kinds` (`"f"`, `"i"`,
/// `"u"`, `"b"`), and its shape `(rows, cols)` (`cols` 0: any).
fn contiguous<'py>(
    name: &str,
    v: &Bound<'py, PyAny>,
    dtype: &str,
    kinds: &str,
    what: &str,
) -> PyResult<Bound<'py, PyAny>> {
    let np = v.py().import("numpy")?;
    let a = np.call_method1("asarray", (v,)).map_err(|e| error(format!("{name}: not an array ({e})")))?;
    let kind: String = a.getattr("dtype")?.getattr("kind")?.extract()?;
    if !kinds.contains(kind.as_str()) {
        let dt = a.getattr("dtype")?.str()?.to_string();
        return Err(error(format!("{name}: expected {what}, got an array of {dt}")));
    }
    np.call_method1("ascontiguousarray", (a, dtype))
}

/// The shape of an array, for messages: `(N, 3)`.
fn shape_text(shape: &[usize]) -> String {
    let s: Vec<String> = shape.iter().map(|d| d.to_string()).collect();
    if s.len() == 1 {
        format!("({},)", s[0])
    } else {
        format!("({})", s.join(", "))
    }
}

/// Rows of `width` finite float32 values (`rows` of them where given).
pub fn floats(name: &str, v: &Bound<'_, PyAny>, width: usize, rows: Option<usize>) -> PyResult<Vec<f32>> {
    let a = contiguous(name, v, "float64", "fiub", "numbers")?;
    let a: PyReadonlyArrayDyn<f64> = a.extract()?;
    let shape = a.shape().to_vec();
    let want = match rows {
        Some(n) => format!("({n}, {width})"),
        None => format!("(N, {width})"),
    };
    if shape.len() != 2 || shape[1] != width || rows.is_some_and(|n| n != shape[0]) {
        return Err(error(format!("{name}: expected shape {want}, got {}", shape_text(&shape))));
    }
    let values = a.as_slice().map_err(|e| error(format!("{name}: {e}")))?;
    if let Some(i) = values.iter().position(|x| !x.is_finite()) {
        let (row, col) = (i / width, i % width);
        return Err(error(format!("{name}[{row}, {col}] is {}: expected finite numbers", values[i])));
    }
    if let Some(i) = values.iter().position(|x| x.abs() > f32::MAX as f64) {
        return Err(error(format!(
            "{name}[{}, {}] = {}: expected numbers within ±3.4e38 (float32)",
            i / width,
            i % width,
            values[i]
        )));
    }
    Ok(values.iter().map(|&x| x as f32).collect())
}

/// Triangles: an (M, 3) array of integers, each in 0 .. `vertices`.
pub fn faces(name: &str, v: &Bound<'_, PyAny>, vertices: usize) -> PyResult<Vec<[u32; 3]>> {
    let a = contiguous(name, v, "int64", "iu", "integers (vertex indices)")?;
    let a: PyReadonlyArrayDyn<i64> = a.extract()?;
    let shape = a.shape().to_vec();
    if shape.len() != 2 || shape[1] != 3 {
        return Err(error(format!(
            "{name}: expected shape (M, 3), triangles of vertex indices, got {}",
            shape_text(&shape)
        )));
    }
    let values = a.as_slice().map_err(|e| error(format!("{name}: {e}")))?;
    if let Some(i) = values.iter().position(|&k| k < 0 || k as u64 >= vertices as u64) {
        return Err(error(format!(
            "{name}[{}, {}] = {}: expected a vertex index in 0 ..= {}",
            i / 3,
            i % 3,
            values[i],
            vertices as i64 - 1
        )));
    }
    Ok(values.chunks_exact(3).map(|t| [t[0] as u32, t[1] as u32, t[2] as u32]).collect())
}

/// Points of three components.
pub fn vec3s(name: &str, v: &Bound<'_, PyAny>, rows: Option<usize>) -> PyResult<Vec<Vec3>> {
    Ok(floats(name, v, 3, rows)?.chunks_exact(3).map(Vec3::from_slice).collect())
}

/// Points of two components.
pub fn vec2s(name: &str, v: &Bound<'_, PyAny>, rows: usize) -> PyResult<Vec<Vec2>> {
    Ok(floats(name, v, 2, Some(rows))?.chunks_exact(2).map(Vec2::from_slice).collect())
}

/// Vertex colours: (N, 3) or (N, 4) (the alpha dropped), floats in 0–1 or
/// 8-bit integers (as their fraction of 255).
pub fn colours(name: &str, v: &Bound<'_, PyAny>, rows: usize) -> PyResult<Vec<Vec3>> {
    let np = v.py().import("numpy")?;
    let a = np.call_method1("asarray", (v,))?;
    let kind: String = a.getattr("dtype")?.getattr("kind")?.extract()?;
    let shape: Vec<usize> = a.getattr("shape")?.extract()?;
    let width = if shape.len() == 2 && (shape[1] == 3 || shape[1] == 4) { shape[1] } else { 3 };
    let values = floats(name, &a, width, Some(rows))?;
    let scale = if kind == "u" || kind == "i" { 1.0 / 255.0 } else { 1.0 };
    let top = if kind == "f" { 1.0 } else { 255.0 };
    if let Some(i) = values.iter().position(|&c| !(0.0..=top).contains(&c)) {
        return Err(error(format!(
            "{name}[{}, {}] = {}: expected colours in 0 ..= {top}",
            i / width,
            i % width,
            values[i]
        )));
    }
    Ok(values.chunks_exact(width).map(|c| Vec3::new(c[0], c[1], c[2]) * scale).collect())
}

/// A texture image: (H, W, 3) or (H, W, 4) 8-bit, rows from the top (as
/// image files and PIL give them), or (H, W) grey.
pub fn texture(name: &str, v: &Bound<'_, PyAny>) -> PyResult<phong::Texture> {
    let a = contiguous(name, v, "uint8", "u", "an 8-bit image (uint8)")?;
    let a: PyReadonlyArrayDyn<u8> = a.extract()?;
    let shape = a.shape().to_vec();
    let (h, w, c) = match shape[..] {
        [h, w] => (h, w, 1),
        [h, w, c] if c == 3 || c == 4 => (h, w, c),
        _ => {
            return Err(error(format!(
                "{name}: expected shape (H, W, 3), (H, W, 4) or (H, W), got {}",
                shape_text(&shape)
            )))
        }
    };
    let max = phong::limits::MAX_TEXTURE_SIZE as usize;
    if w == 0 || h == 0 || w > max || h > max {
        return Err(error(format!("{name}: the image is {w}×{h}: expected 1 ..= {max} texels on each side")));
    }
    let bytes = a.as_slice().map_err(|e| error(format!("{name}: {e}")))?;
    let rgba: Vec<u8> = bytes
        .chunks_exact(c)
        .flat_map(|p| match c {
            1 => [p[0], p[0], p[0], 255],
            3 => [p[0], p[1], p[2], 255],
            _ => [p[0], p[1], p[2], p[3]],
        })
        .collect();
    phong::Texture::from_rgba8_top_down(w as u32, h as u32, &rgba)
        .ok_or_else(|| error(format!("{name}: the image does not match its size")))
}

/// A 4×4 matrix (row-major, as NumPy writes one) as `worldMat`.
pub fn matrix4(name: &str, v: &Bound<'_, PyAny>) -> PyResult<glam::DMat4> {
    let m = f64s(name, v, (4, 4))?;
    Ok(glam::DMat4::from_cols_array(&m.try_into().unwrap_or([0.0; 16])).transpose())
}

/// An array of `shape` (`(n, 0)`: a vector of n) as float64, finite.
pub fn f64s(name: &str, v: &Bound<'_, PyAny>, shape: (usize, usize)) -> PyResult<Vec<f64>> {
    let a = contiguous(name, v, "float64", "fiub", "numbers")?;
    let a: PyReadonlyArrayDyn<f64> = a.extract()?;
    let got = a.shape().to_vec();
    let ok = match shape.1 {
        0 => got.len() == 1 && got[0] == shape.0 || got == [shape.0, 1] || got == [1, shape.0],
        _ => got == [shape.0, shape.1],
    };
    if !ok {
        let want = if shape.1 == 0 { format!("({},)", shape.0) } else { format!("({}, {})", shape.0, shape.1) };
        return Err(error(format!("{name}: expected shape {want}, got {}", shape_text(&got))));
    }
    let values = a.as_slice().map_err(|e| error(format!("{name}: {e}")))?.to_vec();
    if let Some(i) = values.iter().position(|x| !x.is_finite()) {
        return Err(error(format!("{name}: element {i} is {}: expected finite numbers", values[i])));
    }
    Ok(values)
}

/// A flat list of numbers (any sequence or array NumPy reads as one).
pub fn f64_list(v: &Bound<'_, PyAny>) -> PyResult<Vec<f64>> {
    let np = v.py().import("numpy")?;
    let a = np.call_method1("asarray", (v, "float64"))?;
    let ndim: usize = a.getattr("ndim")?.extract()?;
    if ndim != 1 {
        return Err(error("expected a flat list of numbers"));
    }
    a.call_method0("tolist")?.extract()
}
