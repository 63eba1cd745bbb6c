//! STL, binary or ASCII, parsed by `stl_io`.
//!
//! Facet normals are ignored: they are often wrong or zero. Vertices with
//! bit-identical positions are welded (stl_io does this) and smooth,
//! area-weighted normals computed from the winding, as the scene format says.

use std::fs::File;
use std::io::BufReader;
use std::path::Path;

use glam::Vec3;

use crate::error::{Error, Result};
use crate::mesh::{smooth_normals, Mesh};

pub fn load(path: &Path) -> Result<Mesh> {
    let file = File::open(path).map_err(|e| Error::input(path, format!("cannot read the mesh: {e}")))?;
    let len = file.metadata().map(|m| m.len()).unwrap_or(0);
    let mut reader = BufReader::new(file);
    let stl = stl_io::read_stl(&mut reader).map_err(|e| {
        let what = if e.kind() == std::io::ErrorKind::UnexpectedEof {
            "truncated: the file ends inside a facet".to_string()
        } else {
            e.to_string()
        };
        Error::input(path, format!("malformed STL ({len} bytes): {what}"))
    })?;
    let positions: Vec<Vec3> = stl.vertices.iter().map(|v| Vec3::from_array(v.0)).collect();
    let triangles: Vec<[u32; 3]> = stl.faces.iter().map(|f| f.vertices.map(|i| i as u32)).collect();
    let normals = smooth_normals(&positions, &triangles);
    Ok(Mesh { positions, normals, texcoords: Vec::new(), triangles })
}
