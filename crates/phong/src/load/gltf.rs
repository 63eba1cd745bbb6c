//! glTF 2.0, `.gltf` (with its buffers and images) or `.glb`, read by the
//! `gltf` crate; its buffers and images are fetched and checked here.
//!
//! Every mesh node of the default scene is drawn with its world transform
//! (the node hierarchy's matrices, applied to positions, and to normals by
//! their inverse transpose), in its static pose: morph targets blended by
//! the default weights (the node's, else the mesh's), and a skinned mesh
//! placed by its joints (Σ weight × joint's world matrix × inverse bind
//! matrix, per vertex; the mesh node's own transform is then not used).
//! Each triangle primitive becomes a [`Part`]. Of the material only the
//! base colour is Phong's: factor × texture × COLOR_0 gives m_d. glTF puts
//! texture coordinate (0, 0) at the top-left of the image, so v is flipped
//! to OpenGL's bottom-left origin, after `KHR_texture_transform`'s offset,
//! rotation and scale. `KHR_materials_emissive_strength` scales m_e.
//! Sparse accessors are read (their indices checked to rise and stay in
//! range).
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
use crate::texture::{AlphaMask, Texture};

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
    // every reached node's world matrix (skins need their joints'), and
    // the mesh nodes in the order they are drawn
    let mut globals: Vec<Option<DMat4>> = vec![None; doc.nodes().len()];
    let mut mesh_nodes = Vec::new();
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
        globals[node.index()] = Some(world);
        if node.mesh().is_some() {
            mesh_nodes.push((node.clone(), world));
        }
        // children are pushed in reverse so they are visited in file order
        let children: Vec<_> = node.children().collect();
        for c in children.into_iter().rev() {
            stack.push((c, world, depth + 1));
        }
    }
    let ctx = Context { path, limits, buffers: &buffers, base, files };
    for (node, world) in mesh_nodes {
        let Some(mesh) = node.mesh() else { continue };
        let skin = match node.skin() {
            Some(skin) => Some(joint_matrices(&ctx, &skin, &globals)?),
            None => None,
        };
        let weights = node.weights().or(mesh.weights()).unwrap_or_default();
        for prim in mesh.primitives() {
            let mode = prim.mode();
            if !matches!(mode, Mode::Triangles | Mode::TriangleStrip | Mode::TriangleFan) {
                *skipped.entry(format!("{mode:?}").to_ascii_uppercase()).or_insert(0usize) += 1;
            }
            let pose = Pose { world, weights, skin: skin.as_deref() };
            if let Some(mut part) = primitive(&ctx, mesh.index(), &prim, &pose, &mut textures)? {
                part.node = node.name().or(mesh.name()).map(str::to_string);
                parts.push(part);
            }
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
    const DRAWN: [&str; 2] = ["KHR_texture_transform", "KHR_materials_emissive_strength"];
    if let Some(ext) = root.extensions_required.iter().find(|e| !DRAWN.contains(&e.as_str())) {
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
            let targets = prim.targets.iter().flatten();
            let in_targets = targets.flat_map(|t| [t.positions, t.normals, t.tangents]).flatten();
            for index in prim.attributes.values().copied().chain(prim.indices).chain(in_targets) {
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
    let count = accessor.count() as u64;
    over(ctx.path, limit, &format!("elements in accessor {i}"), count, max)?;
    if count == 0 {
        return Err(bad("it has no elements: expected a count of at least 1".into()));
    }
    let size = accessor.size() as u64;
    match accessor.view() {
        Some(view) => fits(view, accessor.offset(), size, count).map_err(bad)?,
        // only a sparse accessor may leave its base out (zeros)
        None if accessor.sparse().is_some() => {}
        None => return Err(bad("it has no buffer view: expected its data in a buffer".into())),
    }
    if let Some(sparse) = accessor.sparse() {
        check_sparse(ctx, &sparse, size, count).map_err(|m| bad(format!("sparse: {m}")))?;
    }
    Ok(())
}

/// Whether `count` elements of `size` bytes from `offset` lie in `view`
/// (whose own range in its buffer is already checked).
fn fits(view: gltf::buffer::View, offset: usize, size: u64, count: u64) -> std::result::Result<(), String> {
    let stride = view.stride().map_or(size, |s| s as u64);
    let needed = (offset as u64).saturating_add(stride.saturating_mul(count - 1)).saturating_add(size);
    if needed > view.length() as u64 {
        return Err(format!(
            "{count} elements need {needed} bytes of buffer view {}, which has {}",
            view.index(),
            view.length()
        ));
    }
    Ok(())
}

/// A sparse accessor's indices and values lie in their views, and the
/// indices rise strictly and stay below the accessor's count (the gltf
/// crate's reader assumes both: an index out of order or range would be
/// dropped without a word).
fn check_sparse(
    ctx: &Context,
    sparse: &gltf::accessor::sparse::Sparse,
    size: u64,
    count: u64,
) -> std::result::Result<(), String> {
    use gltf::accessor::sparse::IndexType;
    let n = sparse.count() as u64;
    if n == 0 || n > count {
        return Err(format!("{n} values: expected 1 ..= {count}"));
    }
    let (indices, values) = (sparse.indices(), sparse.values());
    let index_size = indices.index_type().size() as u64;
    fits(values.view(), values.offset(), size, n)?;
    fits(indices.view(), indices.offset(), index_size, n)?;
    let view = indices.view();
    let stride = view.stride().map_or(index_size as usize, |s| s);
    let bytes = &ctx.buffers[view.buffer().index()][view.offset()..view.offset() + view.length()];
    let mut last: Option<u64> = None;
    for k in 0..n as usize {
        let at = indices.offset() + k * stride;
        let b = &bytes[at..at + index_size as usize];
        let index = match indices.index_type() {
            IndexType::U8 => b[0] as u64,
            IndexType::U16 => u16::from_le_bytes([b[0], b[1]]) as u64,
            IndexType::U32 => u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as u64,
        };
        if index >= count || last.is_some_and(|l| index <= l) {
            return Err(format!("index {k} is {index}: expected indices rising, each below {count}"));
        }
        last = Some(index);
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
        S::Joints(_) => (matches!(ty, T::U8 | T::U16) && dims == D::Vec4, "ubyte or ushort VEC4"),
        S::Weights(_) => (matches!(ty, T::F32 | T::U8 | T::U16) && dims == D::Vec4, "float, ubyte or ushort VEC4"),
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

/// Where a mesh is drawn and in which pose: its node's world matrix, the
/// morph targets' weights and, for a skinned mesh, each joint's world
/// matrix × inverse bind matrix.
struct Pose<'a> {
    world: DMat4,
    weights: &'a [f32],
    skin: Option<&'a [DMat4]>,
}

/// Each joint's world matrix times its inverse bind matrix (identity where
/// the skin gives none).
fn joint_matrices(ctx: &Context, skin: &gltf::Skin, globals: &[Option<DMat4>]) -> Result<Vec<DMat4>> {
    let bad = |m: String| Error::input(ctx.path, format!("skin {}: {m}", skin.index()));
    let joints: Vec<gltf::Node> = skin.joints().collect();
    let inverse_binds: Vec<DMat4> = match skin.inverse_bind_matrices() {
        Some(accessor) => {
            check_accessor(ctx, &accessor, "vertices", ctx.limits.vertices)?;
            use gltf::accessor::{DataType as T, Dimensions as D};
            if accessor.data_type() != T::F32 || accessor.dimensions() != D::Mat4 {
                return Err(bad(format!("accessor {}: inverseBindMatrices must be float MAT4", accessor.index())));
            }
            if accessor.count() < joints.len() {
                return Err(bad(format!(
                    "{} inverse bind matrices for {} joints: expected one each",
                    accessor.count(),
                    joints.len()
                )));
            }
            let reader = skin.reader(|b| ctx.buffers.get(b.index()).map(|d| &d[..]));
            reader
                .read_inverse_bind_matrices()
                .ok_or_else(|| bad("its inverseBindMatrices cannot be read".into()))?
                .map(|m| glam::Mat4::from_cols_array_2d(&m).as_dmat4())
                .collect()
        }
        None => vec![DMat4::IDENTITY; joints.len()],
    };
    joints
        .iter()
        .zip(inverse_binds)
        .map(|(joint, inverse_bind)| match globals.get(joint.index()).copied().flatten() {
            Some(g) => Ok(g * inverse_bind),
            None => Err(bad(format!("joint node {} is not in the default scene: expected it there", joint.index()))),
        })
        .collect()
}

fn primitive(
    ctx: &Context,
    mesh_index: usize,
    prim: &gltf::Primitive,
    pose: &Pose,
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
    for target in prim.morph_targets() {
        for (accessor, semantic) in
            [(target.positions(), gltf::Semantic::Positions), (target.normals(), gltf::Semantic::Normals)]
        {
            if let Some(accessor) = accessor {
                check_accessor(ctx, &accessor, "vertices", limits.vertices)?;
                check_type(ctx, &accessor, &semantic)?;
            }
        }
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
    let where_ = format!("mesh {} primitive {}", mesh_index, prim.index());
    let reader = prim.reader(|b| ctx.buffers.get(b.index()).map(|d| &d[..]));
    let Some(positions) = reader.read_positions() else {
        return Err(Error::input(path, format!("{where_}: no POSITION: expected vertex positions")));
    };
    let mut positions: Vec<Vec3> = positions.map(Vec3::from).collect();
    let n = positions.len();
    let mut normals: Option<Vec<Vec3>> = reader.read_normals().map(|ns| ns.map(Vec3::from).collect());
    if normals.as_ref().is_some_and(|ns| ns.len() != n) {
        return Err(Error::input(path, format!("{where_}: normals and positions differ in number: expected one each")));
    }
    // the static pose: morph targets by their default weights
    for ((positions_delta, normals_delta, _), &w) in reader.read_morph_targets().zip(pose.weights) {
        if w == 0.0 {
            continue;
        }
        if let Some(deltas) = positions_delta {
            add_scaled(&mut positions, deltas, w, &where_, path)?;
        }
        if let (Some(deltas), Some(ns)) = (normals_delta, normals.as_mut()) {
            add_scaled(ns, deltas, w, &where_, path)?;
        }
    }
    // then the skin, or the node's transform
    let skinning = match pose.skin {
        Some(joints) => {
            let indices = reader.read_joints(0).map(|j| j.into_u16().collect());
            let weights = reader.read_weights(0).map(|w| w.into_f32().collect());
            Some(vertex_skins(ctx, indices, weights, joints, n, &where_)?)
        }
        None => None,
    };
    let normal_matrix = DMat3::from_mat4(pose.world).inverse().transpose();
    let positions: Vec<Vec3> = positions
        .iter()
        .enumerate()
        .map(|(k, &p)| {
            let m = skinning.as_ref().map_or(pose.world, |s| s[k]);
            m.transform_point3(p.as_dvec3()).as_vec3()
        })
        .collect();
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
    let normals: Vec<Vec3> = match normals {
        Some(ns) => ns
            .iter()
            .enumerate()
            .map(|(k, &v)| {
                let m = match &skinning {
                    Some(s) => DMat3::from_mat4(s[k]).inverse().transpose(),
                    None => normal_matrix,
                };
                let v = (m * v.as_dvec3()).as_vec3();
                if v.is_finite() {
                    v
                } else {
                    Vec3::ZERO // a joint matrix without an inverse
                }
            })
            .collect(),
        None => smooth_normals(&positions, &triangles),
    };
    let material = prim.material();
    let pbr = material.pbr_metallic_roughness();
    let info = pbr.base_color_texture();
    let transform = info.as_ref().and_then(|i| i.texture_transform());
    let set = transform.as_ref().and_then(|t| t.tex_coord()).or(info.as_ref().map(|i| i.tex_coord())).unwrap_or(0);
    let uv_matrix = transform.as_ref().map(|t| {
        // KHR_texture_transform: translation × rotation × scale
        let (s, c) = t.rotation().sin_cos();
        let ([ox, oy], [sx, sy]) = (t.offset(), t.scale());
        glam::Mat3::from_cols(Vec3::new(c * sx, -s * sx, 0.0), Vec3::new(s * sy, c * sy, 0.0), Vec3::new(ox, oy, 1.0))
    });
    let mut texcoords: Vec<Vec2> = match reader.read_tex_coords(set) {
        Some(t) => t
            .into_f32()
            .map(|uv| {
                let uv = Vec2::from(uv);
                let uv = uv_matrix.map_or(uv, |m| m.transform_point2(uv));
                Vec2::new(uv.x, 1.0 - uv.y)
            })
            .collect(),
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
    let [r, g, b, a] = pbr.base_color_factor();
    let factor = Vec3::new(r, g, b);
    let alpha_mask = match material.alpha_mode() {
        gltf::material::AlphaMode::Mask => Some(Arc::new(AlphaMask {
            cutoff: material.alpha_cutoff().unwrap_or(0.5),
            factor: a,
            alpha: match &info {
                Some(info) => Some(alpha_texture(ctx, textures, &info.texture().source())?),
                None => None,
            },
        })),
        _ => None,
    };
    // BLEND: α = the factor's alpha × the base colour texture's
    let opacity = match material.alpha_mode() {
        gltf::material::AlphaMode::Blend => Some(Arc::new(crate::texture::Opacity {
            factor: a,
            alpha: match &info {
                Some(info) => Some(alpha_texture(ctx, textures, &info.texture().source())?),
                None => None,
            },
        })),
        _ => None,
    };
    let texture = match info {
        None => None,
        Some(info) => Some(cached_texture(ctx, textures, &info.texture().source(), factor)?),
    };
    // m_e = emissive factor ⊗ strength ⊗ emissive texture (read at the
    // same texture coordinates as the base colour, when it uses the same
    // set and transform)
    let same_uv = |info_set: u32, t: Option<gltf::texture::TextureTransform>| {
        let t = t.map(|t| (t.offset(), t.rotation(), t.scale()));
        info_set == set && t == transform.as_ref().map(|t| (t.offset(), t.rotation(), t.scale()))
    };
    let emissive_factor = Vec3::from(material.emissive_factor()) * material.emissive_strength().unwrap_or(1.0);
    let emissive_texture = match material.emissive_texture() {
        Some(info)
            if same_uv(
                info.texture_transform().and_then(|t| t.tex_coord()).unwrap_or(info.tex_coord()),
                info.texture_transform(),
            ) =>
        {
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
        alpha_mask,
        opacity,
        name: material.name().map(str::to_string),
        node: None,
        mtl: None,
    }))
}

/// Image `image`'s alpha as a grey texture, decoded once per file (the
/// factor's place in the cache key holds NaN bits, which no factor has).
fn alpha_texture(
    ctx: &Context,
    textures: &mut HashMap<(usize, [u32; 3]), Arc<Texture>>,
    image: &gltf::Image,
) -> Result<Arc<Texture>> {
    let key = (image.index(), [u32::MAX; 3]);
    if let Some(t) = textures.get(&key) {
        return Ok(t.clone());
    }
    let what = format!("image {}", image.index());
    let rgba = decoded(ctx, image)?;
    let t =
        super::image::alpha_texture(&rgba).ok_or_else(|| Error::input(ctx.path, format!("{what} has no pixels")))?;
    let t = Arc::new(t);
    textures.insert(key, t.clone());
    Ok(t)
}

/// `values[k] += w · deltas[k]`: a morph target's displacements, one per
/// vertex.
fn add_scaled(
    values: &mut [Vec3],
    deltas: impl ExactSizeIterator<Item = [f32; 3]>,
    w: f32,
    at: &str,
    path: &Path,
) -> Result<()> {
    if deltas.len() != values.len() {
        return Err(Error::input(
            path,
            format!(
                "{at}: a morph target has {} values for {} vertices: expected one each",
                deltas.len(),
                values.len()
            ),
        ));
    }
    for (v, d) in values.iter_mut().zip(deltas) {
        *v += Vec3::from(d) * w;
    }
    Ok(())
}

/// Each vertex's skinning matrix: Σ_k WEIGHTS_0[k] · joint[JOINTS_0[k]].
fn vertex_skins(
    ctx: &Context,
    indices: Option<Vec<[u16; 4]>>,
    weights: Option<Vec<[f32; 4]>>,
    joints: &[DMat4],
    n: usize,
    at: &str,
) -> Result<Vec<DMat4>> {
    let bad = |m: String| Error::input(ctx.path, format!("{at}: {m}"));
    let (Some(indices), Some(weights)) = (indices, weights) else {
        return Err(bad("a skinned mesh without JOINTS_0 and WEIGHTS_0: expected both".into()));
    };
    if indices.len() != n || weights.len() != n {
        return Err(bad(format!("JOINTS_0 and WEIGHTS_0 need {n} values each: expected one per vertex")));
    }
    indices
        .iter()
        .zip(&weights)
        .map(|(j, w)| {
            let mut m = DMat4::ZERO;
            for (&j, &w) in j.iter().zip(w).filter(|(_, &w)| w != 0.0) {
                let joint = joints.get(j as usize).ok_or_else(|| {
                    bad(format!("joint {j} of {}: expected 0 ..= {}", joints.len(), joints.len() as i64 - 1))
                })?;
                m += *joint * w as f64;
            }
            Ok(m)
        })
        .collect()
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
    let mut rgba = decoded(ctx, image)?;
    super::image::multiply(&mut rgba, factor);
    Texture::from_rgba8_top_down(rgba.width(), rgba.height(), rgba.as_raw())
        .ok_or_else(|| Error::input(ctx.path, format!("{what} has no pixels")))
}

/// A glTF image decoded by the texture loader (with its size checks).
fn decoded(ctx: &Context, image: &gltf::Image) -> Result<image::RgbaImage> {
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
    Ok(super::image::decode_bytes(bytes, &name, ctx.limits)?.into_rgba8())
}
