//! glTF 2.0, `.gltf` (with its buffers and images) or `.glb`, read by the
//! `gltf` crate; its buffers and images are fetched and checked here.
//!
//! Every mesh node of the default scene is drawn with its world transform
//! (the node hierarchy's matrices, applied to positions, and to normals by
//! their inverse transpose). Each triangle primitive becomes a [`Part`]. Of
//! the material only the base colour is Phong's: factor × texture gives
//! m_d. glTF puts texture coordinate (0, 0) at the top-left of the image, so
//! v is flipped to OpenGL's bottom-left origin.
//!
//! A glTF file is an index of byte ranges, and a hostile one points them
//! anywhere: every count is checked against the limits, every buffer against
//! its declared length, every buffer view against its buffer and every
//! accessor against its view before a byte is read through it.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use base64::Engine;
use glam::{DMat3, DMat4, Vec2, Vec3};
use gltf::mesh::Mode;

use super::{BaseColour, Emissive, Files, Part};
use crate::error::{Error, Result};
use crate::limits::{over, Limits};
use crate::mesh::{smooth_normals, Mesh};
use crate::texture::Texture;

/// The triangle meshes of a glTF or GLB file, with their materials and node transforms.
/// Primitives of other modes (points, lines) are not drawn; `notes` gets a
/// line saying how many of which.
pub fn load(path: &Path, files: &dyn Files, limits: &Limits, notes: &mut Vec<String>) -> Result<Vec<Part>> {
    let bad = |m: String| Error::input(path, m);
    let bytes = files.read(path, limits, "mesh")?;
    let (json, mut blob) = if bytes.starts_with(b"glTF") {
        let glb = gltf::Glb::from_slice(&bytes).map_err(|e| bad(format!("malformed glTF (GLB): {e}")))?;
        (glb.json.into_owned(), glb.bin.map(|b| b.into_owned()))
    } else {
        (bytes, None)
    };
    over(path, "text-bytes", "bytes of glTF JSON", json.len() as u64, limits.text_bytes)?;
    let root = gltf::json::Root::from_slice(&json).map_err(|e| bad(format!("malformed glTF: {e}")))?;
    check_root(&root, path, limits)?;
    let doc = gltf::Document::from_json(root).map_err(|e| bad(format!("malformed glTF: {e}")))?;
    let base = path.parent().unwrap_or(Path::new(""));
    let buffers = read_buffers(&doc, base, &mut blob, path, files, limits)?;
    for view in doc.views() {
        let (b, start, len) = (view.buffer().index(), view.offset(), view.length());
        let end = start.checked_add(len);
        if end.is_none_or(|end| end > buffers[b].len()) {
            return Err(bad(format!(
                "buffer view {}: bytes {start} + {len} lie outside buffer {b} ({} bytes)",
                view.index(),
                buffers[b].len()
            )));
        }
    }

    let mut textures: HashMap<(usize, [u32; 3]), Arc<Texture>> = HashMap::new();
    let mut parts = Vec::new();
    let scene = doc.default_scene().or_else(|| doc.scenes().next());
    let roots: Vec<gltf::Node> = match &scene {
        Some(s) => s.nodes().collect(),
        None => Vec::new(),
    };
    let mut stack: Vec<(gltf::Node, DMat4, u64)> = roots.into_iter().map(|n| (n, DMat4::IDENTITY, 1)).collect();
    // glTF's nodes form trees: each is reached at most once (a cycle or a
    // shared child would otherwise repeat, or never end)
    let mut reached = vec![false; doc.nodes().len()];
    let mut skipped: std::collections::BTreeMap<String, usize> = Default::default();
    while let Some((node, parent, depth)) = stack.pop() {
        let seen = reached.get_mut(node.index()).map(|r| std::mem::replace(r, true));
        if seen != Some(false) {
            return Err(bad(format!(
                "malformed glTF: node {} is reached twice: expected the nodes to form trees",
                node.index()
            )));
        }
        over(path, "nesting", &format!("levels deep (node {})", node.index()), depth, limits.nesting)?;
        let local = glam::Mat4::from_cols_array_2d(&node.transform().matrix()).as_dmat4();
        let world = parent * local;
        if let Some(mesh) = node.mesh() {
            for prim in mesh.primitives() {
                let mode = prim.mode();
                if !matches!(mode, Mode::Triangles | Mode::TriangleStrip | Mode::TriangleFan) {
                    *skipped.entry(format!("{mode:?}").to_ascii_uppercase()).or_insert(0usize) += 1;
                }
                let ctx = Context { path, limits, buffers: &buffers, base, files };
                if let Some(part) = primitive(&ctx, mesh.index(), &prim, world, &mut textures)? {
                    parts.push(part);
                }
            }
        }
        // children are pushed in reverse so they are visited in file order
        let children: Vec<_> = node.children().collect();
        for c in children.into_iter().rev() {
            stack.push((c, world, depth + 1));
        }
    }
    let skipped: Vec<String> =
        skipped.iter().map(|(mode, n)| format!("{n} {mode} primitive{}", if *n == 1 { "" } else { "s" })).collect();
    if parts.is_empty() {
        let had = if skipped.is_empty() {
            String::new()
        } else {
            format!(" (only {}, which phong does not draw)", skipped.join(", "))
        };
        return Err(bad(format!(
            "no triangles in the default scene{had}: expected a mesh node with triangle primitives"
        )));
    }
    if !skipped.is_empty() {
        notes.push(format!("{}: {} not drawn (phong draws triangles only)", path.display(), skipped.join(", ")));
    }
    Ok(parts)
}

/// Checks on the JSON before the `gltf` crate validates it: how many of
/// each thing there are, and the one index its validation reads unchecked
/// (a primitive's POSITION accessor).
fn check_root(root: &gltf::json::Root, path: &Path, limits: &Limits) -> Result<()> {
    let counts = [
        ("buffers", root.buffers.len()),
        ("buffer views", root.buffer_views.len()),
        ("accessors", root.accessors.len()),
        ("images", root.images.len()),
        ("meshes", root.meshes.len()),
        ("nodes", root.nodes.len()),
    ];
    for (what, n) in counts {
        over(path, "gltf-items", &format!("{what} in the glTF file"), n as u64, limits.gltf_items)?;
    }
    // a required extension changes what the file means (Draco or meshopt
    // compressed geometry, KTX2 textures…): drawn without it, it would be
    // wrong, so it is refused, named
    if let Some(ext) = root.extensions_used.iter().find(|e| root.extensions_required.contains(e)) {
        return Err(Error::input(
            path,
            format!(
                "the file requires the glTF extension {ext}, which phong does not support: expected a file without it"
            ),
        ));
    }
    // the gltf crate unwraps these when asked for an image's source
    for (i, image) in root.images.iter().enumerate() {
        let ok = match (&image.buffer_view, &image.uri) {
            (Some(_), None) => image.mime_type.is_some(),
            (None, Some(_)) => true,
            _ => false,
        };
        if !ok {
            return Err(Error::input(
                path,
                format!("malformed glTF: image {i}: expected a uri, or a bufferView with a mimeType"),
            ));
        }
    }
    for (m, mesh) in root.meshes.iter().enumerate() {
        for (p, prim) in mesh.primitives.iter().enumerate() {
            for index in prim.attributes.values().chain(prim.indices.as_ref()) {
                if index.value() >= root.accessors.len() {
                    return Err(Error::input(
                        path,
                        format!(
                            "malformed glTF: mesh {m} primitive {p} uses accessor {}, but there are {}",
                            index.value(),
                            root.accessors.len()
                        ),
                    ));
                }
            }
        }
    }
    Ok(())
}

/// Every buffer's bytes, each at least as long as it declares.
fn read_buffers(
    doc: &gltf::Document,
    base: &Path,
    blob: &mut Option<Vec<u8>>,
    path: &Path,
    files: &dyn Files,
    limits: &Limits,
) -> Result<Vec<Vec<u8>>> {
    let mut buffers = Vec::new();
    for buffer in doc.buffers() {
        let i = buffer.index();
        let declared = buffer.length();
        over(path, "file-bytes", &format!("bytes in buffer {i}"), declared as u64, limits.file_bytes)?;
        let data = match buffer.source() {
            gltf::buffer::Source::Bin => blob.take().ok_or_else(|| {
                Error::input(path, format!("buffer {i} is the GLB's BIN chunk, which is missing or used twice"))
            })?,
            gltf::buffer::Source::Uri(uri) => read_uri(uri, base, path, files, limits, &format!("buffer {i}"))?,
        };
        if data.len() < declared {
            return Err(Error::input(
                path,
                format!("buffer {i} holds {} bytes: expected byteLength {declared}", data.len()),
            ));
        }
        buffers.push(data);
    }
    Ok(buffers)
}

/// The bytes a URI names: a base64 `data:` URI, or a file, relative to the
/// glTF file's folder (percent-encoded) or absolute (`file:`).
fn read_uri(uri: &str, base: &Path, path: &Path, files: &dyn Files, limits: &Limits, what: &str) -> Result<Vec<u8>> {
    if let Some(rest) = uri.strip_prefix("data:") {
        let Some((_, data)) = rest.split_once(";base64,") else {
            return Err(Error::input(path, format!("{what}: a data URI that is not base64: expected `;base64,`")));
        };
        return base64::engine::general_purpose::STANDARD
            .decode(data.trim_end())
            .map_err(|e| Error::input(path, format!("{what}: bad base64 in its data URI: {e}")));
    }
    let file: PathBuf = if let Some(rest) = uri.strip_prefix("file://").or_else(|| uri.strip_prefix("file:")) {
        PathBuf::from(percent_decode(rest))
    } else if uri.split('/').next().is_some_and(|first| first.contains(':')) {
        return Err(Error::input(path, format!("{what}: unsupported URI `{uri}`: expected a file or a data URI")));
    } else {
        base.join(percent_decode(uri))
    };
    files.read(&file, limits, "glTF data").map_err(|e| Error::input(path, format!("{what}: {e}")))
}

/// `%XX` sequences decoded; bytes that are not UTF-8 become U+FFFD (the
/// file is then not found, and the error says which name was tried).
fn percent_decode(s: &str) -> String {
    let b = s.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        let hex = |c: u8| (c as char).to_digit(16);
        if b[i] == b'%' && i + 2 < b.len() {
            if let (Some(h), Some(l)) = (hex(b[i + 1]), hex(b[i + 2])) {
                out.push((h * 16 + l) as u8);
                i += 3;
                continue;
            }
        }
        out.push(b[i]);
        i += 1;
    }
    String::from_utf8_lossy(&out).into_owned()
}

/// What reading a primitive needs from its file.
struct Context<'a> {
    path: &'a Path,
    limits: &'a Limits,
    buffers: &'a [Vec<u8>],
    base: &'a Path,
    files: &'a dyn Files,
}

/// Checks that `accessor`'s elements lie inside its buffer view (whose
/// range in its buffer is already checked) and that there are at most
/// `max` of them.
fn check_accessor(ctx: &Context, accessor: &gltf::Accessor, limit: &str, max: u64) -> Result<()> {
    let i = accessor.index();
    let bad = |m: String| Error::input(ctx.path, format!("accessor {i}: {m}"));
    if accessor.sparse().is_some() {
        return Err(bad("sparse accessors are not supported: expected plain arrays".into()));
    }
    let count = accessor.count() as u64;
    over(ctx.path, limit, &format!("elements in accessor {i}"), count, max)?;
    let Some(view) = accessor.view() else {
        return Err(bad("it has no buffer view: expected its data in a buffer".into()));
    };
    if count == 0 {
        return Ok(());
    }
    let size = accessor.size() as u64;
    let stride = view.stride().map_or(size, |s| s as u64);
    let needed = (accessor.offset() as u64).saturating_add(stride.saturating_mul(count - 1)).saturating_add(size);
    if needed > view.length() as u64 {
        return Err(bad(format!(
            "{count} elements need {needed} bytes of buffer view {}, which has {}",
            view.index(),
            view.length()
        )));
    }
    Ok(())
}

/// The component types and shapes the glTF specification allows for the
/// attributes phong reads (the gltf crate's readers assume them, and panic
/// otherwise).
fn check_type(ctx: &Context, accessor: &gltf::Accessor, semantic: &gltf::Semantic) -> Result<()> {
    use gltf::accessor::{DataType as T, Dimensions as D};
    use gltf::Semantic as S;
    let (ty, dims) = (accessor.data_type(), accessor.dimensions());
    let (ok, expected) = match semantic {
        S::Positions | S::Normals => (ty == T::F32 && dims == D::Vec3, "float VEC3"),
        S::TexCoords(_) => (matches!(ty, T::F32 | T::U8 | T::U16) && dims == D::Vec2, "float, ubyte or ushort VEC2"),
        S::Colors(_) => (
            matches!(ty, T::F32 | T::U8 | T::U16) && matches!(dims, D::Vec3 | D::Vec4),
            "float, ubyte or ushort VEC3 or VEC4",
        ),
        _ => return Ok(()), // not read
    };
    if !ok {
        return Err(Error::input(
            ctx.path,
            format!("accessor {}: {semantic:?} is {ty:?} {dims:?}: expected {expected}", accessor.index()),
        ));
    }
    Ok(())
}

fn primitive(
    ctx: &Context,
    mesh_index: usize,
    prim: &gltf::Primitive,
    world: DMat4,
    textures: &mut HashMap<(usize, [u32; 3]), Arc<Texture>>,
) -> Result<Option<Part>> {
    let path = ctx.path;
    let mode = prim.mode();
    if !matches!(mode, Mode::Triangles | Mode::TriangleStrip | Mode::TriangleFan) {
        return Ok(None); // points and lines have no surface to light
    }
    let limits = ctx.limits;
    for (semantic, accessor) in prim.attributes() {
        check_accessor(ctx, &accessor, "vertices", limits.vertices)?;
        check_type(ctx, &accessor, &semantic)?;
    }
    if let Some(indices) = prim.indices() {
        check_accessor(ctx, &indices, "triangles", limits.triangles.saturating_mul(3))?;
        use gltf::accessor::{DataType as T, Dimensions as D};
        if !matches!(indices.data_type(), T::U8 | T::U16 | T::U32) || indices.dimensions() != D::Scalar {
            return Err(Error::input(
                path,
                format!("accessor {}: indices must be unsigned integer scalars", indices.index()),
            ));
        }
    }
    let reader = prim.reader(|b| ctx.buffers.get(b.index()).map(|d| &d[..]));
    let Some(positions) = reader.read_positions() else {
        return Err(Error::input(
            path,
            format!("mesh {} primitive {}: no POSITION: expected vertex positions", mesh_index, prim.index()),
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
    // COLOR_0 multiplies the base colour (its alpha is not drawn)
    let mut colours: Vec<Vec3> = match reader.read_colors(0) {
        Some(c) => c.into_rgb_f32().map(Vec3::from).collect(),
        None => Vec::new(),
    };
    if colours.len() != n {
        colours.clear();
    }
    let [r, g, b, _] = pbr.base_color_factor();
    let factor = Vec3::new(r, g, b);
    let texture = match info {
        None => None,
        Some(info) => Some(cached_texture(ctx, textures, &info.texture().source(), factor)?),
    };
    // m_e = emissive factor ⊗ emissive texture (read at the same
    // texture coordinates as the base colour, when it uses the same set)
    let material = prim.material();
    let emissive_factor = Vec3::from(material.emissive_factor());
    let emissive_texture = match material.emissive_texture() {
        Some(info) if info.tex_coord() == set => {
            Some(cached_texture(ctx, textures, &info.texture().source(), Vec3::ONE)?)
        }
        _ => None,
    };
    let emissive =
        (emissive_factor != Vec3::ZERO).then_some(Emissive { factor: emissive_factor, texture: emissive_texture });
    let normal_map = match material.normal_texture() {
        Some(info) if info.tex_coord() == set => {
            Some(cached_texture(ctx, textures, &info.texture().source(), Vec3::ONE)?)
        }
        _ => None,
    };
    Ok(Some(Part {
        mesh: Arc::new(Mesh { positions, normals, texcoords, triangles, colours }),
        base_colour: Some(BaseColour { factor, texture }),
        emissive,
        normal_map,
    }))
}

/// Image `image` with `factor` multiplied in, decoded once per file for each
/// factor it is used with.
fn cached_texture(
    ctx: &Context,
    textures: &mut HashMap<(usize, [u32; 3]), Arc<Texture>>,
    image: &gltf::Image,
    factor: Vec3,
) -> Result<Arc<Texture>> {
    let key = (image.index(), factor.to_array().map(f32::to_bits));
    if let Some(t) = textures.get(&key) {
        return Ok(t.clone());
    }
    let t = Arc::new(image_texture(ctx, image, factor)?);
    textures.insert(key, t.clone());
    Ok(t)
}

/// A glTF image, decoded by the texture loader (with its size checks), the
/// base colour factor multiplied in.
fn image_texture(ctx: &Context, image: &gltf::Image, factor: Vec3) -> Result<Texture> {
    let what = format!("image {}", image.index());
    let owned;
    let bytes: &[u8] = match image.source() {
        gltf::image::Source::View { view, .. } => {
            // the view's range was checked against its buffer
            &ctx.buffers[view.buffer().index()][view.offset()..view.offset() + view.length()]
        }
        gltf::image::Source::Uri { uri, .. } => {
            owned = read_uri(uri, ctx.base, ctx.path, ctx.files, ctx.limits, &what)?;
            &owned
        }
    };
    let name = PathBuf::from(format!("{}: {what}", ctx.path.display()));
    let img = super::image::decode_bytes(bytes, &name, ctx.limits)?;
    let mut rgba = img.into_rgba8();
    if factor != Vec3::ONE {
        let f = [factor.x, factor.y, factor.z, 1.0];
        for px in rgba.pixels_mut() {
            for (c, f) in px.0.iter_mut().zip(f) {
                *c = ((*c as f32 / 255.0 * f).clamp(0.0, 1.0) * 255.0 + 0.5) as u8;
            }
        }
    }
    Texture::from_rgba8_top_down(rgba.width(), rgba.height(), rgba.as_raw())
        .ok_or_else(|| Error::input(ctx.path, format!("{what} has no pixels")))
}
