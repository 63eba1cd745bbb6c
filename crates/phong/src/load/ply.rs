//! PLY, ASCII or binary, parsed by `ply-rs-bw`.
//!
//! The `vertex` element gives x, y, z, and when present nx, ny, nz (used as
//! stored: the fragment stage normalises them) and texture coordinates
//! (s, t / u, v / texture_u, texture_v). The `face` element's
//! `vertex_indices` (or `vertex_index`) lists are fan-triangulated.

use std::fs::File;
use std::io::Read;
use std::io::{BufRead, BufReader, Seek, SeekFrom};
use std::path::Path;

use glam::{Vec2, Vec3};
use ply_rs_bw::parser::Parser;
use ply_rs_bw::ply::{DefaultElement, Property};

use crate::error::{Error, Result};
use crate::limits::{over, Limits};
use crate::mesh::{smooth_normals, Mesh};

pub fn load(path: &Path, limits: &Limits) -> Result<Mesh> {
    let file = super::open(path, limits, "mesh")?;
    let len = file.metadata().map(|m| m.len()).unwrap_or(0);
    let mut reader = BufReader::new(file);
    check_counts(&mut reader, len, path, limits)?;
    let ply = Parser::<DefaultElement>::new()
        .read_ply(&mut reader)
        .map_err(|e| Error::input(path, format!("malformed PLY: {e}")))?;
    let bad = |m: String| Error::input(path, m);
    let vertices =
        ply.payload.get("vertex").ok_or_else(|| bad("no `vertex` element: expected vertices with x, y, z".into()))?;
    let scalar = |e: &DefaultElement, k: &str| e.get(k).and_then(Property::to_f32_lossy);
    let mut positions = Vec::with_capacity(vertices.len());
    let mut normals = Vec::with_capacity(vertices.len());
    let mut texcoords = Vec::new();
    let uv_keys = [("s", "t"), ("u", "v"), ("texture_u", "texture_v")];
    let uv_key = vertices.first().and_then(|v| uv_keys.iter().find(|(u, w)| v.contains_key(*u) && v.contains_key(*w)));
    let has_normals = vertices.first().is_some_and(|v| ["nx", "ny", "nz"].iter().all(|k| v.contains_key(*k)));
    for (i, v) in vertices.iter().enumerate() {
        let get = |k: &str| scalar(v, k).ok_or_else(|| bad(format!("vertex {i}: no number `{k}`: expected x, y, z")));
        positions.push(Vec3::new(get("x")?, get("y")?, get("z")?));
        if has_normals {
            normals.push(Vec3::new(get("nx")?, get("ny")?, get("nz")?));
        }
        if let Some((u, w)) = uv_key {
            texcoords.push(Vec2::new(get(u)?, get(w)?));
        }
    }
    let faces =
        ply.payload.get("face").ok_or_else(|| bad("no `face` element: expected faces with vertex_indices".into()))?;
    let mut triangles = Vec::with_capacity(faces.len());
    for (i, f) in faces.iter().enumerate() {
        let list = f
            .get("vertex_indices")
            .or_else(|| f.get("vertex_index"))
            .ok_or_else(|| bad(format!("face {i}: no `vertex_indices` list")))?;
        let idx: Vec<i64> = match list {
            Property::ListChar(v) => v.iter().map(|&x| x as i64).collect(),
            Property::ListUChar(v) => v.iter().map(|&x| x as i64).collect(),
            Property::ListShort(v) => v.iter().map(|&x| x as i64).collect(),
            Property::ListUShort(v) => v.iter().map(|&x| x as i64).collect(),
            Property::ListInt(v) => v.iter().map(|&x| x as i64).collect(),
            Property::ListUInt(v) => v.iter().map(|&x| x as i64).collect(),
            _ => return Err(bad(format!("face {i}: `vertex_indices` is not a list of integers"))),
        };
        if let Some(&k) = idx.iter().find(|&&k| k < 0 || k as usize >= positions.len()) {
            return Err(bad(format!(
                "face {i}: vertex index {k} is out of range: expected 0 ..= {}",
                positions.len() as i64 - 1
            )));
        }
        for j in 1..idx.len().saturating_sub(1) {
            triangles.push([idx[0] as u32, idx[j] as u32, idx[j + 1] as u32]);
        }
    }
    if !has_normals {
        normals = smooth_normals(&positions, &triangles);
    }
    Ok(Mesh { positions, normals, texcoords, triangles })
}

/// Reads the header and checks each element's declared count against the
/// bytes that follow it (every element takes some: 2 bytes a property in
/// ASCII, its scalars' sizes in binary) and the limits, so that a header
/// declaring billions of vertices is refused before parsing. A header that
/// does not parse here is left for ply-rs-bw to report.
fn check_counts(reader: &mut BufReader<File>, len: u64, path: &Path, limits: &Limits) -> Result<()> {
    let mut header = Vec::new();
    let mut line = Vec::new();
    let mut ascii = true;
    let mut elements: Vec<(String, u64, u64)> = Vec::new(); // name, count, bytes each at least
    loop {
        line.clear();
        match reader.by_ref().take(4096).read_until(b'\n', &mut line) {
            Ok(0) | Err(_) => break,
            Ok(_) => {}
        }
        header.extend_from_slice(&line);
        if header.len() > 1 << 20 {
            break;
        }
        let text = String::from_utf8_lossy(&line);
        let words: Vec<&str> = text.split_whitespace().collect();
        match words.as_slice() {
            ["format", f, ..] => ascii = *f == "ascii",
            ["element", name, count] => elements.push((name.to_string(), count.parse().unwrap_or(0), 0)),
            ["property", "list", count_type, ..] => {
                if let Some(e) = elements.last_mut() {
                    e.2 += if ascii { 2 } else { scalar_size(count_type) };
                }
            }
            ["property", ty, _] => {
                if let Some(e) = elements.last_mut() {
                    e.2 += if ascii { 2 } else { scalar_size(ty) };
                }
            }
            ["end_header"] => {
                let body = len.saturating_sub(header.len() as u64);
                for (name, count, each) in &elements {
                    if count.saturating_mul(*each) > body {
                        return Err(Error::input(
                            path,
                            format!(
                                "malformed PLY: element `{name}` declares {count} items, more than the {body} bytes after the header can hold"
                            ),
                        ));
                    }
                    match name.as_str() {
                        "vertex" => over(path, "vertices", "vertices in the mesh", *count, limits.vertices)?,
                        "face" => over(path, "triangles", "faces in the mesh", *count, limits.triangles)?,
                        _ => {}
                    }
                }
                break;
            }
            _ => {}
        }
    }
    reader.seek(SeekFrom::Start(0)).map_err(|e| Error::input(path, format!("cannot read the mesh: {e}")))?;
    Ok(())
}

fn scalar_size(ty: &str) -> u64 {
    match ty {
        "char" | "uchar" | "int8" | "uint8" => 1,
        "short" | "ushort" | "int16" | "uint16" => 2,
        "double" | "float64" => 8,
        _ => 4,
    }
}
