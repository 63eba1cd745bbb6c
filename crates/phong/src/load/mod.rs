//! File loading, outside the renderer's core: scene files, meshes (OBJ, glTF,
//! STL, PLY) and textures (PNG, JPEG), each through a well-kept crate, each
//! refusing a bad file with an [`Error`] that names it.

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
use crate::mesh::Mesh;
use crate::scene::{file, Object, Scene};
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

/// Loads a mesh file, its format chosen by the file name's extension.
pub fn mesh(path: &Path) -> Result<MeshFile> {
    let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("").to_ascii_lowercase();
    let (parts, up) = match ext.as_str() {
        "obj" => (vec![plain(obj::load(path)?)], DVec3::Y),
        "gltf" | "glb" => (gltf::load(path)?, DVec3::Y),
        "stl" => (vec![plain(stl::load(path)?)], DVec3::Z),
        "ply" => (vec![plain(ply::load(path)?)], DVec3::Y),
        _ => {
            return Err(Error::input(
                path,
                "unknown mesh format: expected a file ending in .obj, .gltf, .glb, .stl or .ply",
            ))
        }
    };
    for p in &parts {
        p.mesh.validate().map_err(|m| Error::input(path, m))?;
    }
    Ok(MeshFile { parts, up })
}

fn plain(mesh: Mesh) -> Part {
    Part { mesh: Arc::new(mesh), base_colour: None }
}

/// Loads a texture image (PNG or JPEG).
pub fn texture(path: &Path) -> Result<Texture> {
    image::load(path)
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
            }
        })
        .collect()
}

/// Reads a scene file and loads every mesh and texture it names (each file
/// once, however many objects use it).
pub fn scene(path: &Path) -> Result<Scene> {
    let desc = file::read(path)?;
    let mut meshes: HashMap<PathBuf, MeshFile> = HashMap::new();
    let mut textures: HashMap<PathBuf, Arc<Texture>> = HashMap::new();
    let mut objects_out = Vec::new();
    for ob in &desc.objects {
        if !meshes.contains_key(&ob.mesh) {
            meshes.insert(ob.mesh.clone(), mesh(&ob.mesh)?);
        }
        let tex = match &ob.diffuse_texture {
            None => None,
            Some(t) => {
                if !textures.contains_key(t) {
                    textures.insert(t.clone(), Arc::new(texture(t)?));
                }
                textures.get(t).cloned()
            }
        };
        objects_out.extend(objects(&meshes[&ob.mesh], ob.material, ob.diffuse_given, tex.as_ref(), ob.world));
    }
    Ok(Scene { output: desc.output, camera: desc.camera, objects: objects_out, lights: desc.lights })
}

/// A scene around a mesh file alone: the default material, the camera framed
/// on its bounding box, one light from the viewer's upper front right.
pub fn mesh_scene(path: &Path, width: u32, height: u32) -> Result<Scene> {
    let file = mesh(path)?;
    let objects = objects(&file, Material::default(), false, None, DMat4::IDENTITY);
    Ok(Scene::framing(objects, file.up, width, height))
}
