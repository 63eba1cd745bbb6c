//! STL, binary or ASCII, parsed by `stl_io`.
//!
//! Facet normals are ignored: they are often wrong or zero. Vertices with
//! bit-identical positions are welded (stl_io does this) and smooth,
//! area-weighted normals computed from the winding, as the scene format says.

use std::io::{Cursor, Read, Seek, SeekFrom};
use std::path::Path;

use glam::Vec3;

use crate::error::{Error, Result};
use crate::limits::{over, Limits};
use crate::mesh::{smooth_normals, Mesh};

/// An STL mesh (ASCII or binary) from the file's `bytes`, within `limits`.
pub fn load(path: &Path, bytes: &[u8], limits: &Limits) -> Result<Mesh> {
    let len = bytes.len() as u64;
    let mut reader = Cursor::new(bytes);
    let binary = check_binary_count(&mut reader, len, path, limits)?;
    // stl_io takes any file starting with "solid " for ASCII; binary files
    // whose header happens to start so are shown to it with that hidden.
    let mut reader = HideSolid { inner: reader, pos: 0, hide: binary };
    let stl = stl_io::read_stl(&mut reader).map_err(|e| {
        let what = if e.kind() == std::io::ErrorKind::UnexpectedEof {
            "truncated: the file ends inside a facet".to_string()
        } else {
            e.to_string()
        };
        Error::input(path, format!("malformed STL ({len} bytes): {what}"))
    })?;
    if stl.faces.is_empty() {
        return Err(Error::input(path, "the mesh has no triangles: expected at least one facet"));
    }
    let positions: Vec<Vec3> = stl.vertices.iter().map(|v| Vec3::from_array(v.0)).collect();
    let triangles: Vec<[u32; 3]> = stl.faces.iter().map(|f| f.vertices.map(|i| i as u32)).collect();
    let normals = smooth_normals(&positions, &triangles);
    Ok(Mesh { positions, normals, texcoords: Vec::new(), triangles, colours: Vec::new() })
}

/// A binary STL's header declares its triangle count: checked against the
/// file's length (84 + 50 bytes a triangle) and the limit before parsing.
/// An ASCII file starts with `solid ` and has no count. `Ok(true)`: binary.
fn check_binary_count(reader: &mut Cursor<&[u8]>, len: u64, path: &Path, limits: &Limits) -> Result<bool> {
    let mut head = [0u8; 84];
    let got = reader.read(&mut head).and_then(|n| {
        let mut n = n;
        while n < 84 {
            match reader.read(&mut head[n..])? {
                0 => break,
                k => n += k,
            }
        }
        Ok(n)
    });
    reader.seek(SeekFrom::Start(0)).map_err(|e| Error::input(path, format!("cannot read the mesh: {e}")))?;
    let n = got.map_err(|e| Error::input(path, format!("cannot read the mesh: {e}")))?;
    if head[..n].starts_with(b"solid ") && !looks_binary(&head[..n], len) {
        return Ok(false);
    }
    if n < 84 {
        return Err(Error::input(
            path,
            format!("malformed STL ({len} bytes): expected an 80-byte header and a triangle count"),
        ));
    }
    let count = u32::from_le_bytes([head[80], head[81], head[82], head[83]]) as u64;
    let needed = 84 + 50 * count;
    if needed > len {
        return Err(Error::input(
            path,
            format!(
                "malformed STL: the header declares {count} triangles ({needed} bytes) but the file has {len} bytes"
            ),
        ));
    }
    over(path, "triangles", "triangles in the mesh", count, limits.triangles)?;
    Ok(true)
}

/// A reader that shows the first byte of a binary file as `#`, so that a
/// header starting with "solid " is not taken for ASCII.
struct HideSolid<R> {
    inner: R,
    pos: u64,
    hide: bool,
}

impl<R: Read> Read for HideSolid<R> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let n = self.inner.read(buf)?;
        if self.hide && self.pos == 0 && n > 0 {
            buf[0] = b'#';
        }
        self.pos += n as u64;
        Ok(n)
    }
}

impl<R: Seek> Seek for HideSolid<R> {
    fn seek(&mut self, to: SeekFrom) -> std::io::Result<u64> {
        self.pos = self.inner.seek(to)?;
        Ok(self.pos)
    }
}

/// Some binary STL headers start with "solid" too: such a file is binary
/// when its length is exactly what its count says.
fn looks_binary(head: &[u8], len: u64) -> bool {
    head.len() >= 84 && 84 + 50 * u32::from_le_bytes([head[80], head[81], head[82], head[83]]) as u64 == len
}
