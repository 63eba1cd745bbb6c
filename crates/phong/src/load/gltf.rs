//! glTF 2.0, `.gltf` (with its buffers and images) or `.glb`, read by the
//! `gltf` crate.
//!
//! Every mesh node of the default scene is drawn with its world transform
//! (the node hierarchy's matrices, applied to positions, and to normals by
//! their inverse transpose). Each triangle primitive becomes a [`Part`]. Of
//! the material only the base colour is Phong's: factor × texture gives
//! m_d. glTF puts texture coordinate (0, 0) at the top-left of the image, so
//! v is flipped to OpenGL's bottom-left origin.

use std::collections::HashMap;
use std::path::Path;
use std::sync::Arc;

use glam::{DMat3, DMat4, Vec2, Vec3};
use gltf::mesh::Mode;

use super::{BaseColour, Part};
use crate::error::{Error, Result};
use crate::mesh::{smooth_normals, Mesh};
use crate::texture::Texture;

pub fn load(path: &Path) -> Result<Vec<Part>> {
    let (doc, buffers, images) = gltf::import(path).map_err(|e| Error::input(path, format!("malformed glTF: {e}")))?;
    let mut textures: HashMap<(usize, [u32; 3]), Arc<Texture>> = HashMap::new();
    let mut parts = Vec::new();
    let scene = doc.default_scene().or_else(|| doc.scenes().next());
    let roots: Vec<gltf::Node> = match &scene {
        Some(s) => s.nodes().collect(),
        None => Vec::new(),
    };
    let mut stack: Vec<(gltf::Node, DMat4)> = roots.into_iter().map(|n| (n, DMat4::IDENTITY)).collect();
    // glTF's nodes form trees: each is reached at most once (a cycle or a
    // shared child would otherwise repeat, or never end)
    let mut reached = vec![false; doc.nodes().len()];
    while let Some((node, parent)) = stack.pop() {
        let seen = reached.get_mut(node.index()).map(|r| std::mem::replace(r, true));
        if seen != Some(false) {
            return Err(Error::input(
                path,
                format!("node {} is reached twice: expected the nodes to form trees", node.index()),
            ));
        }
        let local = glam::Mat4::from_cols_array_2d(&node.transform().matrix()).as_dmat4();
        let world = parent * local;
        if let Some(mesh) = node.mesh() {
            for prim in mesh.primitives() {
                if let Some(part) = primitive(path, mesh.index(), &prim, &buffers, &images, world, &mut textures)? {
                    parts.push(part);
                }
            }
        }
        // children are pushed in reverse so they are visited in file order
        let children: Vec<_> = node.children().collect();
        for c in children.into_iter().rev() {
            stack.push((c, world));
        }
    }
    if parts.is_empty() {
        return Err(Error::input(
            path,
            "no triangles in the default scene: expected a mesh node with triangle primitives",
        ));
    }
    Ok(parts)
}

fn primitive(
    path: &Path,
    mesh_index: usize,
    prim: &gltf::Primitive,
    buffers: &[gltf::buffer::Data],
    images: &[gltf::image::Data],
    world: DMat4,
    textures: &mut HashMap<(usize, [u32; 3]), Arc<Texture>>,
) -> Result<Option<Part>> {
    let mode = prim.mode();
    if !matches!(mode, Mode::Triangles | Mode::TriangleStrip | Mode::TriangleFan) {
        return Ok(None); // points and lines have no surface to light
    }
    let reader = prim.reader(|b| buffers.get(b.index()).map(|d| &d.0[..]));
    let Some(positions) = reader.read_positions() else {
        return Err(Error::input(
            path,
            format!(
                "mesh {} primitive {}: POSITION is missing or lies outside its buffer: expected vertex positions",
                mesh_index,
                prim.index()
            ),
        ));
    };
    let positions: Vec<Vec3> = positions.map(|p| world.transform_point3(Vec3::from(p).as_dvec3()).as_vec3()).collect();
    let n = positions.len();
    let indices: Vec<u32> = match reader.read_indices() {
        Some(i) => i.into_u32().collect(),
        None => (0..n as u32).collect(),
    };
    if let Some(&bad) = indices.iter().find(|&&i| i as usize >= n) {
        return Err(Error::input(path, format!("index {bad} is out of range: expected 0 ..= {}", n as i64 - 1)));
    }
    let triangles: Vec<[u32; 3]> = match mode {
        Mode::TriangleStrip => (2..indices.len())
            .map(|k| {
                if k % 2 == 0 {
                    [indices[k - 2], indices[k - 1], indices[k]]
                } else {
                    [indices[k - 1], indices[k - 2], indices[k]]
                }
            })
            .collect(),
        Mode::TriangleFan => (2..indices.len()).map(|k| [indices[0], indices[k - 1], indices[k]]).collect(),
        _ => indices.chunks_exact(3).map(|t| [t[0], t[1], t[2]]).collect(),
    };
    let normal_matrix = DMat3::from_mat4(world).inverse().transpose();
    let normals: Vec<Vec3> = match reader.read_normals() {
        Some(ns) => ns.map(|v| (normal_matrix * Vec3::from(v).as_dvec3()).as_vec3()).collect(),
        None => smooth_normals(&positions, &triangles),
    };
    if normals.len() != n {
        return Err(Error::input(path, format!("{} normals for {n} positions: expected one each", normals.len())));
    }
    let pbr = prim.material().pbr_metallic_roughness();
    let info = pbr.base_color_texture();
    let set = info.as_ref().map_or(0, |i| i.tex_coord());
    let mut texcoords: Vec<Vec2> = match reader.read_tex_coords(set) {
        Some(t) => t.into_f32().map(|[u, v]| Vec2::new(u, 1.0 - v)).collect(),
        None => Vec::new(),
    };
    if !texcoords.is_empty() && texcoords.len() != n {
        texcoords.clear();
    }
    let [r, g, b, _] = pbr.base_color_factor();
    let factor = Vec3::new(r, g, b);
    let texture = match info {
        None => None,
        Some(info) => {
            let index = info.texture().source().index();
            let key = (index, [r.to_bits(), g.to_bits(), b.to_bits()]);
            match textures.get(&key) {
                Some(t) => Some(t.clone()),
                None => {
                    let data =
                        images.get(index).ok_or_else(|| Error::input(path, format!("image {index} is missing")))?;
                    let t = Arc::new(image_texture(path, data, factor)?);
                    textures.insert(key, t.clone());
                    Some(t)
                }
            }
        }
    };
    Ok(Some(Part {
        mesh: Arc::new(Mesh { positions, normals, texcoords, triangles }),
        base_colour: Some(BaseColour { factor, texture }),
    }))
}

/// A decoded glTF image as RGBA8 texels with the base colour factor
/// multiplied in.
fn image_texture(path: &Path, data: &gltf::image::Data, factor: Vec3) -> Result<Texture> {
    use gltf::image::Format;
    let (w, h) = (data.width as usize, data.height as usize);
    let px = &data.pixels;
    let count = w * h;
    let channels = |bytes_per_channel: usize, channels: usize| -> Result<Vec<[f32; 4]>> {
        if px.len() != count * channels * bytes_per_channel {
            return Err(Error::input(path, "an image's pixel data does not match its size"));
        }
        Ok((0..count)
            .map(|i| {
                let mut c = [0.0, 0.0, 0.0, 1.0];
                for (k, slot) in c.iter_mut().enumerate().take(channels) {
                    let o = (i * channels + k) * bytes_per_channel;
                    *slot = match bytes_per_channel {
                        1 => px[o] as f32 / 255.0,
                        2 => u16::from_le_bytes([px[o], px[o + 1]]) as f32 / 65535.0,
                        _ => f32::from_le_bytes([px[o], px[o + 1], px[o + 2], px[o + 3]]),
                    };
                }
                if channels < 3 {
                    // grey (and grey + alpha) images: replicate the grey
                    c[2] = c[0];
                    c[1] = c[0];
                }
                c
            })
            .collect())
    };
    let texels = match data.format {
        Format::R8 => channels(1, 1)?,
        Format::R8G8 => channels(1, 2)?,
        Format::R8G8B8 => channels(1, 3)?,
        Format::R8G8B8A8 => channels(1, 4)?,
        Format::R16 => channels(2, 1)?,
        Format::R16G16 => channels(2, 2)?,
        Format::R16G16B16 => channels(2, 3)?,
        Format::R16G16B16A16 => channels(2, 4)?,
        Format::R32G32B32FLOAT => channels(4, 3)?,
        Format::R32G32B32A32FLOAT => channels(4, 4)?,
    };
    let f = [factor.x, factor.y, factor.z, 1.0];
    let rgba: Vec<u8> =
        texels.iter().flat_map(|c| (0..4).map(move |k| ((c[k] * f[k]).clamp(0.0, 1.0) * 255.0 + 0.5) as u8)).collect();
    Texture::from_rgba8_top_down(data.width, data.height, &rgba)
        .ok_or_else(|| Error::input(path, "an image has no pixels"))
}
