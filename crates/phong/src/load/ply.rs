//! PLY, ASCII or binary, parsed by `ply-rs-bw`.
//!
//! The `vertex` element gives x, y, z, and when present nx, ny, nz (used as
//! stored: the fragment stage normalises them) and texture coordinates
//! (s, t / u, v / texture_u, texture_v). The `face` element's
//! `vertex_indices` (or `vertex_index`) lists are fan-triangulated; a
//! `tristrips` element (the Cyberware and Stanford scans') is read as GL
//! reads GL_TRIANGLE_STRIP: every third index a triangle, the winding
//! turning each time, −1 restarting the strip, degenerate triangles (two
//! indices alike) dropped.
//!
//! Vertex colours (`red green blue`, or `diffuse_red …`; an `alpha` is
//! ignored) are read as the file stores them: unsigned bytes and shorts
//! as their fraction of 255 or 65535, floats as they are.

use std::io::Read;
use std::io::{BufRead, Cursor, Seek, SeekFrom};
use std::path::Path;

use glam::{Vec2, Vec3};
use ply_rs_bw::parser::{Parser, Reader};
use ply_rs_bw::ply::{Property, PropertyAccess, PropertyAccessResult};

use crate::error::{Error, Result};
use crate::limits::{over, Limits};
use crate::mesh::{smooth_normals, Mesh};

/// A PLY mesh (ASCII or binary) from the file's `bytes`, within `limits`.
pub fn load(path: &Path, bytes: &[u8], limits: &Limits) -> Result<Mesh> {
    let len = bytes.len() as u64;
    let mut reader = Cursor::new(bytes);
    check_counts(&mut reader, len, path, limits)?;
    let malformed = |e: ply_rs_bw::parser::ParseError| Error::input(path, format!("malformed PLY: {e}"));
    let bad = |m: String| Error::input(path, m);
    let mut reader = Reader::new(reader);
    let header = Parser::<Vertex>::new().read_header(&mut reader).map_err(malformed)?;
    let (mut vertices, mut faces, mut strips) = (None, None, None);
    // every element in file order, each into a small typed record (a
    // generic property map would take ~300 bytes a vertex)
    for element in header.elements.values() {
        match element.name.as_str() {
            "vertex" if vertices.is_none() => {
                vertices = Some(
                    Parser::<Vertex>::new()
                        .read_payload_for_element(&mut reader, element, &header)
                        .map_err(malformed)?,
                )
            }
            "face" if faces.is_none() => {
                faces = Some(
                    Parser::<Face>::new().read_payload_for_element(&mut reader, element, &header).map_err(malformed)?,
                )
            }
            "tristrips" if strips.is_none() => {
                strips = Some(
                    Parser::<Strip>::new()
                        .read_payload_for_element(&mut reader, element, &header)
                        .map_err(malformed)?,
                )
            }
            _ => {
                Parser::<Skip>::new().read_payload_for_element(&mut reader, element, &header).map_err(malformed)?;
            }
        }
    }
    let vertices = vertices.ok_or_else(|| bad("no `vertex` element: expected vertices with x, y, z".into()))?;
    if faces.is_none() && strips.is_none() {
        return Err(bad("no `face` or `tristrips` element: expected faces (or strips) with vertex_indices".into()));
    }
    let faces = faces.unwrap_or_default();
    let strips = strips.unwrap_or_default();
    let first = vertices.first().map_or(0, |v| v.has);
    for (i, v) in vertices.iter().enumerate() {
        if let Some(k) = (0..3).find(|&k| v.has & (1 << k) == 0) {
            let name = ["x", "y", "z"][k];
            return Err(bad(format!("vertex {i}: no number `{name}`: expected x, y, z")));
        }
    }
    let positions: Vec<Vec3> = vertices.iter().map(|v| Vec3::from_array(v.position)).collect();
    let has_normals = first & NORMAL == NORMAL;
    let has_uv = first & UV == UV;
    let has_colours = first & COLOUR == COLOUR;
    let colours: Vec<Vec3> =
        if has_colours { vertices.iter().map(|v| Vec3::from_array(v.colour)).collect() } else { Vec::new() };
    let texcoords: Vec<Vec2> =
        if has_uv { vertices.iter().map(|v| Vec2::from_array(v.uv)).collect() } else { Vec::new() };
    let mut normals: Vec<Vec3> =
        if has_normals { vertices.iter().map(|v| Vec3::from_array(v.normal)).collect() } else { Vec::new() };
    drop(vertices);
    let mut triangles = Vec::with_capacity(faces.len());
    for (i, f) in faces.iter().enumerate() {
        if !f.listed {
            return Err(bad(format!("face {i}: no `vertex_indices` list of integers")));
        }
        let idx = f.indices();
        if let Some(k) = f.bad.or_else(|| idx.iter().map(|&k| k as i64).find(|&k| k as usize >= positions.len())) {
            return Err(bad(format!(
                "face {i}: vertex index {k} is out of range: expected 0 ..= {}",
                positions.len() as i64 - 1
            )));
        }
        for j in 1..idx.len().saturating_sub(1) {
            triangles.push([idx[0], idx[j], idx[j + 1]]);
        }
    }
    for (i, strip) in strips.iter().enumerate() {
        if !strip.listed {
            return Err(bad(format!("tristrips {i}: no `vertex_indices` list of integers")));
        }
        let n = positions.len() as i64;
        if let Some(&k) = strip.indices.iter().find(|&&k| k < -1 || k >= n) {
            return Err(bad(format!(
                "tristrips {i}: vertex index {k} is out of range: expected 0 ..= {} or −1 (a restart)",
                n - 1
            )));
        }
        strip_triangles(&strip.indices, &mut triangles);
    }
    if !has_normals {
        normals = smooth_normals(&positions, &triangles);
    }
    Ok(Mesh { positions, normals, texcoords, triangles, colours })
}

/// GL_TRIANGLE_STRIP with primitive restart at −1: triangle j of a strip is
/// (a_j, a_j+1, a_j+2) for even j and (a_j+1, a_j, a_j+2) for odd j, so that
/// all face one way; those with two corners alike are dropped. (Indices
/// are checked to be −1 or in range before.)
fn strip_triangles(indices: &[i64], out: &mut Vec<[u32; 3]>) {
    for strip in indices.split(|&k| k == -1) {
        for (j, w) in strip.windows(3).enumerate() {
            let [a, b, c] = [w[0] as u32, w[1] as u32, w[2] as u32];
            if a == b || b == c || a == c {
                continue;
            }
            out.push(if j % 2 == 0 { [a, b, c] } else { [b, a, c] });
        }
    }
}

/// Bits of [`Vertex::has`]: x, y, z, then the normal, then u, v, then
/// red, green, blue.
const NORMAL: u16 = 0b111 << 3;
const UV: u16 = 0b11 << 6;
const COLOUR: u16 = 0b111 << 8;

/// The properties of a `vertex` that phong uses.
#[derive(Clone, Copy, Default)]
struct Vertex {
    position: [f32; 3],
    normal: [f32; 3],
    uv: [f32; 2],
    colour: [f32; 3],
    /// Which of the above the file gave.
    has: u16,
}

impl PropertyAccess for Vertex {
    fn new() -> Self {
        Vertex::default()
    }

    fn set_property(&mut self, name: &str, property: Property) -> PropertyAccessResult {
        let (slot, bit) = match name {
            "x" => (&mut self.position[0], 0),
            "y" => (&mut self.position[1], 1),
            "z" => (&mut self.position[2], 2),
            "nx" => (&mut self.normal[0], 3),
            "ny" => (&mut self.normal[1], 4),
            "nz" => (&mut self.normal[2], 5),
            "s" | "u" | "texture_u" => (&mut self.uv[0], 6),
            "t" | "v" | "texture_v" => (&mut self.uv[1], 7),
            "red" | "diffuse_red" => (&mut self.colour[0], 8),
            "green" | "diffuse_green" => (&mut self.colour[1], 9),
            "blue" | "diffuse_blue" => (&mut self.colour[2], 10),
            _ => return PropertyAccessResult::Ignored,
        };
        // a colour's integers are fractions of their type's largest value
        let scale = match (bit >= 8, &property) {
            (true, Property::UChar(_)) => 1.0 / 255.0,
            (true, Property::UShort(_)) => 1.0 / 65535.0,
            _ => 1.0,
        };
        match property.to_f32_lossy().map(|v| v * scale) {
            Some(v) => {
                *slot = v;
                self.has |= 1 << bit;
                PropertyAccessResult::Set
            }
            None => PropertyAccessResult::Ignored,
        }
    }
}

/// A `face`'s vertex indices: up to four inline, more on the heap.
#[derive(Default)]
struct Face {
    inline: [u32; 4],
    len: u8,
    more: Vec<u32>,
    /// The first index that is negative or past u32, if any.
    bad: Option<i64>,
    listed: bool,
}

impl Face {
    fn indices(&self) -> &[u32] {
        if self.more.is_empty() {
            &self.inline[..self.len as usize]
        } else {
            &self.more
        }
    }

    fn set(&mut self, values: impl ExactSizeIterator<Item = i64>) -> PropertyAccessResult {
        self.listed = true;
        let n = values.len();
        let mut store = |k: usize, v: i64| {
            let v = match u32::try_from(v) {
                Ok(v) => v,
                Err(_) => {
                    self.bad.get_or_insert(v);
                    0
                }
            };
            if n <= 4 {
                self.inline[k] = v;
            } else {
                self.more.push(v);
            }
        };
        for (k, v) in values.enumerate() {
            store(k, v);
        }
        self.len = n.min(4) as u8;
        PropertyAccessResult::Set
    }
}

impl PropertyAccess for Face {
    fn new() -> Self {
        Face::default()
    }

    fn set_property(&mut self, name: &str, property: Property) -> PropertyAccessResult {
        if name != "vertex_indices" && name != "vertex_index" {
            return PropertyAccessResult::Ignored;
        }
        match property {
            Property::ListChar(v) => self.set(v.into_iter().map(i64::from)),
            Property::ListUChar(v) => self.set(v.into_iter().map(i64::from)),
            Property::ListShort(v) => self.set(v.into_iter().map(i64::from)),
            Property::ListUShort(v) => self.set(v.into_iter().map(i64::from)),
            Property::ListInt(v) => self.set(v.into_iter().map(i64::from)),
            Property::ListUInt(v) => self.set(v.into_iter().map(i64::from)),
            _ => PropertyAccessResult::Ignored,
        }
    }
}

/// A `tristrips` element's list, −1s and all.
#[derive(Default)]
struct Strip {
    indices: Vec<i64>,
    listed: bool,
}

impl PropertyAccess for Strip {
    fn new() -> Self {
        Strip::default()
    }

    fn set_property(&mut self, name: &str, property: Property) -> PropertyAccessResult {
        if name != "vertex_indices" && name != "vertex_index" {
            return PropertyAccessResult::Ignored;
        }
        self.indices = match property {
            Property::ListChar(v) => v.into_iter().map(i64::from).collect(),
            Property::ListUChar(v) => v.into_iter().map(i64::from).collect(),
            Property::ListShort(v) => v.into_iter().map(i64::from).collect(),
            Property::ListUShort(v) => v.into_iter().map(i64::from).collect(),
            Property::ListInt(v) => v.into_iter().map(i64::from).collect(),
            Property::ListUInt(v) => v.into_iter().map(i64::from).collect(),
            _ => return PropertyAccessResult::Ignored,
        };
        self.listed = true;
        PropertyAccessResult::Set
    }
}

/// Any other element: read past and dropped.
struct Skip;

impl PropertyAccess for Skip {
    fn new() -> Self {
        Skip
    }
}

/// Reads the header and checks each element's declared count against the
/// bytes that follow it (every element takes some: 2 bytes a property in
/// ASCII, its scalars' sizes in binary) and the limits, so that a header
/// declaring billions of vertices is refused before parsing. A header that
/// does not parse here is left for ply-rs-bw to report.
fn check_counts(reader: &mut Cursor<&[u8]>, len: u64, path: &Path, limits: &Limits) -> Result<()> {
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

/// `mesh` as a binary PLY file that [`load`] reads back to the same mesh,
/// bit for bit: positions, normals, texture coordinates and colours as
/// 32-bit floats, triangles as lists of three. (What a saved scene writes
/// for a mesh no file holds: one made in memory, or the demo's.)
pub fn to_bytes(mesh: &Mesh) -> Vec<u8> {
    let mut header = String::from("ply\nformat binary_little_endian 1.0\ncomment written by phong\n");
    header += &format!("element vertex {}\n", mesh.positions.len());
    let mut names = vec!["x", "y", "z", "nx", "ny", "nz"];
    if mesh.has_texcoords() {
        names.extend(["s", "t"]);
    }
    if mesh.has_colours() {
        names.extend(["red", "green", "blue"]);
    }
    for n in &names {
        header += &format!("property float {n}\n");
    }
    header += &format!("element face {}\nproperty list uchar uint vertex_indices\nend_header\n", mesh.triangles.len());
    let mut out = header.into_bytes();
    out.reserve(mesh.positions.len() * names.len() * 4 + mesh.triangles.len() * 13);
    for i in 0..mesh.positions.len() {
        let mut put = |v: &[f32]| v.iter().for_each(|x| out.extend_from_slice(&x.to_le_bytes()));
        put(&mesh.positions[i].to_array());
        put(&mesh.normals[i].to_array());
        if mesh.has_texcoords() {
            put(&mesh.texcoords[i].to_array());
        }
        if mesh.has_colours() {
            put(&mesh.colours[i].to_array());
        }
    }
    for t in &mesh.triangles {
        out.push(3);
        t.iter().for_each(|i| out.extend_from_slice(&i.to_le_bytes()));
    }
    out
}
