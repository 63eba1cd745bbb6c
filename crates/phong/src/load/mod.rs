//! File loading, outside the renderer's core: scene files, meshes (OBJ, glTF,
//! STL, PLY) and textures (PNG, JPEG), each through a well-kept crate, each
//! refusing a bad file with an [`Error`] that names it, and every one
//! within the [`Limits`] (sizes are checked before memory is allocated).

pub mod gltf;
pub mod image;
pub mod obj;
pub mod ply;
pub mod stl;

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use glam::{DMat4, DVec3, Vec3};

use crate::error::{Error, Result};
use crate::lighting::Material;
use crate::limits::{over, Limits};
use crate::mesh::Mesh;
use crate::scene::{file, Object, ObjectOptions, Scene};
use crate::texture::Texture;

/// One piece of a mesh file with a single material (a glTF primitive; the
/// whole mesh for the other formats).
#[derive(Clone, Debug)]
pub struct Part {
    /// Shared by every object drawn with it.
    pub mesh: Arc<Mesh>,
    /// glTF's base colour, which gives m_d unless the scene says otherwise.
    pub base_colour: Option<BaseColour>,
}

/// A glTF material's base colour: factor × texture.
#[derive(Clone, Debug)]
pub struct BaseColour {
    pub factor: Vec3,
    /// The base colour texture with the factor already multiplied in.
    pub texture: Option<Arc<Texture>>,
}

/// The parts of one mesh file, and which way is up in it.
#[derive(Clone, Debug)]
pub struct MeshFile {
    pub parts: Vec<Part>,
    /// +y for OBJ, glTF and PLY; +z for STL, the 3D-printing convention.
    pub up: DVec3,
}

/// Opens a file to read, after checking that it is a file within the size
/// limit; `what` names it in errors ("mesh", "texture", ...).
pub fn open(path: &Path, limits: &Limits, what: &str) -> Result<std::fs::File> {
    let cannot = |e: &dyn std::fmt::Display| Error::input(path, format!("cannot read the {what}: {e}"));
    let file = std::fs::File::open(path).map_err(|e| cannot(&e))?;
    let meta = file.metadata().map_err(|e| cannot(&e))?;
    if !meta.is_file() {
        return Err(cannot(&"not a file"));
    }
    over(path, "file-bytes", "bytes in the file", meta.len(), limits.file_bytes)?;
    Ok(file)
}

/// Loads a mesh file with the default [`Limits`].
pub fn mesh(path: &Path) -> Result<MeshFile> {
    mesh_with(path, &Limits::default())
}

/// Loads a mesh file, its format chosen by the file name's extension.
pub fn mesh_with(path: &Path, limits: &Limits) -> Result<MeshFile> {
    let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("").to_ascii_lowercase();
    let (parts, up) = match ext.as_str() {
        "obj" => (vec![plain(obj::load(path, limits)?)], DVec3::Y),
        "gltf" | "glb" => (gltf::load(path, limits)?, DVec3::Y),
        "stl" => (vec![plain(stl::load(path, limits)?)], DVec3::Z),
        "ply" => (vec![plain(ply::load(path, limits)?)], DVec3::Y),
        _ => {
            return Err(Error::input(
                path,
                "unknown mesh format: expected a file ending in .obj, .gltf, .glb, .stl or .ply",
            ))
        }
    };
    for p in &parts {
        p.mesh.validate().map_err(|m| Error::input(path, m))?;
        over(path, "vertices", "vertices in the mesh", p.mesh.positions.len() as u64, limits.vertices)?;
        over(path, "triangles", "triangles in the mesh", p.mesh.triangles.len() as u64, limits.triangles)?;
    }
    Ok(MeshFile { parts, up })
}

fn plain(mesh: Mesh) -> Part {
    Part { mesh: Arc::new(mesh), base_colour: None }
}

/// Loads a texture image (PNG or JPEG) with the default [`Limits`].
pub fn texture(path: &Path) -> Result<Texture> {
    texture_with(path, &Limits::default())
}

/// Loads a texture image (PNG or JPEG).
pub fn texture_with(path: &Path, limits: &Limits) -> Result<Texture> {
    image::load(path, limits)
}

/// The draw calls for one mesh file placed with `material` and `world`.
/// A `texture` given here replaces any the file carries; `diffuse_given`
/// keeps the material's m_d over a glTF base colour factor.
fn objects(
    file: &MeshFile,
    material: Material,
    diffuse_given: bool,
    texture: Option<&Arc<Texture>>,
    world: DMat4,
    options: ObjectOptions,
) -> Vec<Object> {
    file.parts
        .iter()
        .map(|part| {
            let mut material = material;
            let mut tex = texture.cloned();
            if let Some(bc) = &part.base_colour {
                if !diffuse_given {
                    material.diffuse = bc.factor;
                }
                if tex.is_none() {
                    tex = bc.texture.clone();
                }
            }
            Object {
                // texture coordinates are needed to use a texture at all
                texture: tex.filter(|_| part.mesh.has_texcoords()),
                mesh: part.mesh.clone(),
                world,
                material,
                options,
            }
        })
        .collect()
}

/// Reads a scene file and everything it names with the default [`Limits`].
pub fn scene(path: &Path) -> Result<Scene> {
    scene_with(path, &Limits::default())
}

/// Reads a scene file and loads every mesh and texture it names (each file
/// once, however many objects use it), then checks the whole against
/// `limits` ([`Limits::check_scene`]).
pub fn scene_with(path: &Path, limits: &Limits) -> Result<Scene> {
    let desc = file::read(path, limits)?;
    let mut meshes: HashMap<PathBuf, MeshFile> = HashMap::new();
    let mut textures: HashMap<PathBuf, Arc<Texture>> = HashMap::new();
    let mut objects_out = Vec::new();
    for (k, ob) in desc.objects.iter().enumerate() {
        // a file the scene names is named in its errors, and so is the scene
        let named_by = |e: Error| e.named_by(&format!("object {} of {}", k + 1, path.display()));
        if !meshes.contains_key(&ob.mesh) {
            meshes.insert(ob.mesh.clone(), mesh_with(&ob.mesh, limits).map_err(named_by)?);
        }
        let tex = match &ob.diffuse_texture {
            None => None,
            Some(t) => {
                if !textures.contains_key(t) {
                    textures.insert(t.clone(), Arc::new(texture_with(t, limits).map_err(named_by)?));
                }
                textures.get(t).cloned()
            }
        };
        objects_out.extend(objects(
            &meshes[&ob.mesh],
            ob.material,
            ob.diffuse_given,
            tex.as_ref(),
            ob.world,
            ob.options,
        ));
    }
    let scene = Scene { output: desc.output, camera: desc.camera, objects: objects_out, lights: desc.lights };
    limits.check_scene(&scene, path)?;
    for o in &scene.objects {
        if let (Some(t), Some(crate::texture::Filter::Trilinear)) = (&o.texture, o.options.filter) {
            t.prepare_mipmaps(); // once, at load
        }
    }
    Ok(scene)
}

/// [`mesh_scene_with`] with the default [`Limits`].
pub fn mesh_scene(path: &Path, width: u32, height: u32) -> Result<Scene> {
    mesh_scene_with(path, width, height, &Limits::default())
}

/// A scene around a mesh file alone: the default material, the camera framed
/// on its bounding box, one light from the viewer's upper front right.
pub fn mesh_scene_with(path: &Path, width: u32, height: u32, limits: &Limits) -> Result<Scene> {
    let file = mesh_with(path, limits)?;
    let objects = objects(&file, Material::default(), false, None, DMat4::IDENTITY, ObjectOptions::default());
    let scene = Scene::framing(objects, file.up, width, height);
    limits.check_scene(&scene, path)?;
    Ok(scene)
}
