//! File loading, outside the renderer's core: scene files, meshes (OBJ, glTF,
//! STL, PLY) and textures (PNG, JPEG), each through a well-kept crate, each
//! refusing a bad file with an [`Error`] that names it, and every one
//! within the [`Limits`] (sizes are checked before memory is allocated).
//!
//! The loaders read bytes through [`Files`]: [`FileSystem`] for the program
//! (paths, each file's size checked from its metadata before it is opened),
//! [`InMemory`] for files already read (a web page's dropped files), so that
//! a scene file, a glTF file and the buffers and images they name load the
//! same way from either.

pub mod gltf;
pub mod image;
pub mod mtl;
pub mod obj;
pub mod ply;
pub mod stl;

use std::collections::HashMap;
use std::io::Read;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use glam::{DMat4, DVec3, Vec3};

use crate::error::{Error, Result};
use crate::lighting::Material;
use crate::limits::{over, Limits};
use crate::mesh::Mesh;
use crate::scene::{file, Maps, Object, ObjectOptions, Scene};
use crate::texture::Texture;

/// One piece of a mesh file with a single material (a glTF primitive; the
/// whole mesh for the other formats).
#[derive(Clone, Debug)]
pub struct Part {
    /// Shared by every object drawn with it.
    pub mesh: Arc<Mesh>,
    /// glTF's base colour, which gives m_d unless the scene says otherwise.
    pub base_colour: Option<BaseColour>,
    /// glTF's emissive factor and texture, which give m_e unless the scene
    /// says otherwise.
    pub emissive: Option<Emissive>,
    /// glTF's normal texture, unless the scene gives one.
    pub normal_map: Option<Arc<Texture>>,
    /// glTF's `alphaMode` MASK.
    pub alpha_mask: Option<Arc<crate::texture::AlphaMask>>,
    /// glTF's `alphaMode` BLEND (an MTL's `d` below 1, its `map_d`).
    pub opacity: Option<Arc<crate::texture::Opacity>>,
    /// Its material's name in the file (an OBJ's `usemtl`), for `explain`.
    pub name: Option<String>,
    /// A glTF part's node (else mesh) name, as a scene file's `part` names it.
    pub node: Option<String>,
    /// An OBJ's material from its MTL file.
    pub mtl: Option<Arc<mtl::MtlMaterial>>,
}

impl Part {
    /// A mesh with no material of its own.
    pub fn plain(mesh: Mesh) -> Part {
        Part {
            mesh: Arc::new(mesh),
            base_colour: None,
            emissive: None,
            normal_map: None,
            alpha_mask: None,
            opacity: None,
            name: None,
            node: None,
            mtl: None,
        }
    }
}

/// A glTF material's emissive colour: factor ⊗ texture.
#[derive(Clone, Debug)]
pub struct Emissive {
    /// glTF `emissiveFactor`.
    pub factor: Vec3,
    /// The emissive texture it multiplies, if any.
    pub texture: Option<Arc<Texture>>,
}

/// A glTF material's base colour: factor × texture.
#[derive(Clone, Debug)]
pub struct BaseColour {
    /// glTF `baseColorFactor` (RGB).
    pub factor: Vec3,
    /// The base colour texture with the factor already multiplied in.
    pub texture: Option<Arc<Texture>>,
}

/// The parts of one mesh file, and which way is up in it.
#[derive(Clone, Debug)]
pub struct MeshFile {
    /// The file's meshes, each with its material.
    pub parts: Vec<Part>,
    /// +y for OBJ, glTF and PLY; +z for STL, the 3D-printing convention.
    pub up: DVec3,
    /// What the file holds that is not drawn, one line each.
    pub notes: Vec<String>,
}

/// Where the loaders' files come from.
pub trait Files {
    /// The bytes of the file at `path` (at most the `file-bytes` limit);
    /// `what` names it in errors ("mesh", "texture", ...).
    fn read(&self, path: &Path, limits: &Limits, what: &str) -> Result<Vec<u8>>;

    /// The file's length in bytes, where known without reading it.
    fn len(&self, path: &Path) -> Option<u64>;
}

/// The file system: paths as they are.
#[derive(Clone, Copy, Debug, Default)]
pub struct FileSystem;

impl Files for FileSystem {
    fn read(&self, path: &Path, limits: &Limits, what: &str) -> Result<Vec<u8>> {
        let file = open(path, limits, what)?;
        let mut bytes = Vec::new();
        file.take(limits.file_bytes.saturating_add(1))
            .read_to_end(&mut bytes)
            .map_err(|e| Error::input(path, format!("cannot read the {what}: {e}")))?;
        over(path, "file-bytes", "bytes in the file", bytes.len() as u64, limits.file_bytes)?;
        Ok(bytes)
    }

    fn len(&self, path: &Path) -> Option<u64> {
        std::fs::metadata(path).ok().map(|m| m.len())
    }
}

/// Files held in memory by name: a path is looked up whole, then by its
/// file name alone (a scene or glTF file names its files relative to its
/// own folder; dropped files have no folder).
#[derive(Clone, Debug, Default)]
pub struct InMemory {
    files: HashMap<PathBuf, Arc<Vec<u8>>>,
}

impl InMemory {
    /// No files.
    pub fn new() -> InMemory {
        InMemory::default()
    }

    /// Adds (or replaces) the file `name`.
    pub fn insert(&mut self, name: impl Into<PathBuf>, bytes: Vec<u8>) {
        self.files.insert(name.into(), Arc::new(bytes));
    }

    /// The bytes of the file `name`, if held.
    pub fn bytes(&self, name: &Path) -> Option<Vec<u8>> {
        self.find(name).map(|b| b.as_ref().clone())
    }

    /// The names held, sorted.
    pub fn names(&self) -> Vec<&Path> {
        let mut names: Vec<&Path> = self.files.keys().map(PathBuf::as_path).collect();
        names.sort();
        names
    }
}

impl Files for InMemory {
    fn read(&self, path: &Path, limits: &Limits, what: &str) -> Result<Vec<u8>> {
        let bytes = self.find(path).ok_or_else(|| {
            Error::input(path, format!("cannot read the {what}: not among the files given (drop it with the others)"))
        })?;
        over(path, "file-bytes", "bytes in the file", bytes.len() as u64, limits.file_bytes)?;
        Ok(bytes.as_ref().clone())
    }

    fn len(&self, path: &Path) -> Option<u64> {
        self.find(path).map(|b| b.len() as u64)
    }
}

impl InMemory {
    fn find(&self, path: &Path) -> Option<&Arc<Vec<u8>>> {
        self.files.get(path).or_else(|| path.file_name().and_then(|n| self.files.get(Path::new(n))))
    }
}

/// Opens a file to read, after checking that it is a file within the size
/// limit; `what` names it in errors ("mesh", "texture", ...).
pub fn open(path: &Path, limits: &Limits, what: &str) -> Result<std::fs::File> {
    let cannot = |e: &dyn std::fmt::Display| Error::input(path, format!("cannot read the {what}: {e}"));
    // checked before opening: opening a FIFO would wait for a writer, and a
    // device such as /dev/zero never ends
    let meta = std::fs::metadata(path).map_err(|e| cannot(&e))?;
    if !meta.is_file() {
        return Err(cannot(&"not a regular file"));
    }
    let file = std::fs::File::open(path).map_err(|e| cannot(&e))?;
    over(path, "file-bytes", "bytes in the file", meta.len(), limits.file_bytes)?;
    Ok(file)
}

/// Loads a mesh file with the default [`Limits`].
pub fn mesh(path: &Path) -> Result<MeshFile> {
    mesh_with(path, &Limits::default())
}

/// Loads a mesh file, its format chosen by the file name's extension.
pub fn mesh_with(path: &Path, limits: &Limits) -> Result<MeshFile> {
    mesh_from(path, &FileSystem, limits)
}

/// Loads a mesh file from `files`, its format chosen by the file name's
/// extension (an OBJ file's materials read from its MTL files).
pub fn mesh_from(path: &Path, files: &dyn Files, limits: &Limits) -> Result<MeshFile> {
    mesh_file(path, files, limits, true)
}

/// [`mesh_from`], an OBJ file's MTL files read only with `mtl` (else its
/// faces are one part, as the scene format's `mtl = false` asks).
pub fn mesh_file(path: &Path, files: &dyn Files, limits: &Limits, mtl: bool) -> Result<MeshFile> {
    let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("").to_ascii_lowercase();
    let bytes = || files.read(path, limits, "mesh");
    let mut notes = Vec::new();
    let (parts, up) = match ext.as_str() {
        "obj" if mtl => {
            (mtl::parts(path, obj::load_file(path, &bytes()?, limits)?, files, limits, &mut notes)?, DVec3::Y)
        }
        "obj" => (vec![plain(obj::load(path, &bytes()?, limits)?)], DVec3::Y),
        "gltf" | "glb" => (gltf::load(path, files, limits, &mut notes)?, DVec3::Y),
        "stl" => (vec![plain(stl::load(path, &bytes()?, limits)?)], DVec3::Z),
        "ply" => (vec![plain(ply::load(path, &bytes()?, limits)?)], DVec3::Y),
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
    // (a note said once, however many materials it comes from)
    let mut said = std::collections::HashSet::new();
    notes.retain(|n| said.insert(n.clone()));
    Ok(MeshFile { parts, up, notes })
}

fn plain(mesh: Mesh) -> Part {
    Part::plain(mesh)
}

/// Loads a texture image (PNG or JPEG) with the default [`Limits`].
pub fn texture(path: &Path) -> Result<Texture> {
    texture_with(path, &Limits::default())
}

/// Loads a texture image (PNG or JPEG).
pub fn texture_with(path: &Path, limits: &Limits) -> Result<Texture> {
    image::load(path, &FileSystem, limits)
}

/// How a scene places a mesh file: what it says about the material and
/// textures, where, and with which options.
struct Placement<'a> {
    material: Material,
    /// The material keys the scene set (each replaces a glTF or MTL
    /// material's value).
    given: file::Given,
    /// The scene's `diffuse_texture` (it replaces a glTF base colour texture).
    texture: Option<&'a Arc<Texture>>,
    /// Where that texture came from.
    texture_path: Option<&'a Path>,
    maps: Maps,
    world: DMat4,
    options: ObjectOptions,
}

impl Placement<'_> {
    /// A mesh file alone: the chapter's defaults.
    fn plain() -> Placement<'static> {
        Placement {
            material: Material::default(),
            given: file::Given::default(),
            texture: None,
            texture_path: None,
            maps: Maps::default(),
            world: DMat4::IDENTITY,
            options: ObjectOptions::default(),
        }
    }
}

/// The draw calls for one mesh file placed by `at`: the scene's choices
/// win over what a glTF or MTL material says. Each knows which part of
/// the file it is, and what the file alone gives it (so that a saved
/// scene can name the part rather than copy it).
fn objects(file: &MeshFile, at: &Placement, source: &Path) -> Vec<Object> {
    let alone = Placement { options: at.options, ..Placement::plain() };
    file.parts
        .iter()
        .enumerate()
        .map(|(index, part)| {
            let own = object(part, &alone, source);
            let mut o = object(part, at, source);
            o.part =
                Some(crate::scene::PartOf { index, parts: file.parts.len(), texture: own.texture, maps: own.maps });
            o
        })
        .collect()
}

/// The draw call for one part of a mesh file placed by `at`.
fn object(part: &Part, at: &Placement, source: &Path) -> Object {
    let mut material = at.material;
    let mut tex = at.texture.cloned();
    let mut maps = at.maps.clone();
    if let Some(m) = part.mtl.as_deref().filter(|_| at.options.mtl) {
        mtl_material(m, &at.given, &mut material, &mut tex, &mut maps);
    }
    if let Some(bc) = &part.base_colour {
        if !at.given.diffuse {
            material.diffuse = bc.factor;
        }
        if tex.is_none() {
            tex = bc.texture.clone();
        }
    }
    if at.options.gltf_maps && maps.normal.is_none() {
        maps.normal = part.normal_map.clone();
    }
    if let Some(e) = part.emissive.as_ref().filter(|_| at.options.gltf_maps) {
        if !at.given.emissive {
            material.emissive = e.factor;
        }
        if maps.emissive.is_none() {
            maps.emissive = e.texture.clone();
        }
    }
    // texture coordinates are needed to use a texture at all
    let uv = part.mesh.has_texcoords();
    if !uv {
        // (an opacity's factor needs none: only its texture goes)
        maps = Maps { opacity: maps.opacity.take(), alpha: maps.alpha.take(), ..Maps::default() };
    }
    // the scene's mask or opacity, else the file's (glTF MASK or
    // BLEND, an MTL's d)
    if maps.alpha.is_none() && maps.opacity.is_none() {
        let mtl_opacity = part.mtl.as_ref().filter(|_| at.options.mtl).and_then(|m| m.opacity());
        maps.alpha = part.alpha_mask.clone();
        maps.opacity = part.opacity.clone().or(mtl_opacity);
    }
    // a mask's or an opacity's texture needs the coordinates too; its factor not
    maps.alpha = maps.alpha.take().map(|m| match (&m.alpha, uv) {
        (Some(_), false) => Arc::new(crate::texture::AlphaMask { alpha: None, ..(*m).clone() }),
        _ => m,
    });
    maps.opacity = maps.opacity.take().map(|o| match (&o.alpha, uv) {
        (Some(_), false) => Arc::new(crate::texture::Opacity { alpha: None, ..(*o).clone() }),
        _ => o,
    });
    Object {
        texture: tex.filter(|_| uv),
        mesh: part.mesh.clone(),
        world: at.world,
        material,
        options: at.options,
        maps,
        source: Some(source.display().to_string()),
        texture_source: at.texture_path.filter(|_| uv && at.texture.is_some()).map(|p| p.display().to_string()),
        material_name: part.name.clone(),
        part: None,
    }
}

/// An MTL material's values and maps where the scene does not give its
/// own, key by key: `Kd` → m_d, `Ks` → m_s (0 under `illum 0|1`), `Ka` →
/// m_a, `Ke` → m_e, `Ns` → sh; `map_Kd` (× `Kd`) → `s_tex0`; `map_Ks`,
/// `map_Ke`, the normal map. A map's factor defaults to 1, as in a scene
/// file.
fn mtl_material(
    m: &mtl::MtlMaterial,
    given: &file::Given,
    material: &mut Material,
    tex: &mut Option<Arc<Texture>>,
    maps: &mut Maps,
) {
    let d = &m.desc;
    let or_one = |v: Option<Vec3>, map: &Option<Arc<Texture>>| v.or(map.as_ref().map(|_| Vec3::ONE));
    if !given.diffuse {
        material.diffuse = d.diffuse.unwrap_or(material.diffuse);
    }
    if !given.specular {
        let map = maps.specular.clone().or(m.specular_map.clone());
        material.specular =
            if d.no_specular() { Vec3::ZERO } else { or_one(d.specular, &map).unwrap_or(material.specular) };
    }
    if !given.ambient {
        material.ambient = d.ambient.unwrap_or(material.ambient);
    }
    if !given.emissive {
        let map = maps.emissive.clone().or(m.emissive_map.clone());
        material.emissive = or_one(d.emissive, &map).unwrap_or(material.emissive);
    }
    if !given.shininess {
        material.shininess = d.shininess.unwrap_or(material.shininess);
    }
    if tex.is_none() {
        // the scene's own m_d multiplies no map: the map is m_d, as the chapter has it
        *tex = if given.diffuse { m.diffuse_map.clone() } else { m.diffuse_map_kd.clone() };
    }
    maps.specular = maps.specular.take().or(m.specular_map.clone());
    maps.emissive = maps.emissive.take().or(m.emissive_map.clone());
    maps.normal = maps.normal.take().or(m.normal_map.clone());
}

/// Reads and checks the scene file at `path`; the image size is checked
/// against `limits` here, before anything is loaded.
fn read_scene_file(path: &Path, files: &dyn Files, limits: &Limits) -> Result<file::SceneDesc> {
    // (text parsed whole: held to the text limit before it is read)
    if let Some(len) = files.len(path) {
        over(path, "text-bytes", "bytes of text in the scene file", len, limits.text_bytes)?;
    }
    let bytes = files.read(path, limits, "scene file")?;
    over(path, "text-bytes", "bytes of text in the scene file", bytes.len() as u64, limits.text_bytes)?;
    let text = std::str::from_utf8(&bytes).map_err(|e| {
        let line = bytes[..e.valid_up_to()].iter().filter(|&&b| b == b'\n').count() + 1;
        Error::at_line(path, line, "the scene file is not UTF-8 text")
    })?;
    let desc = file::parse(text, path)?;
    let (w, h) = (desc.output.width as u64, desc.output.height as u64);
    over(path, "output-pixels", &format!("pixels in the image ({w}×{h})"), w * h, limits.output_pixels)?;
    Ok(desc)
}

/// Reads a scene file and everything it names with the default [`Limits`].
pub fn scene(path: &Path) -> Result<Scene> {
    scene_with(path, &Limits::default())
}

/// Reads a scene file and loads every mesh and texture it names (each file
/// once, however many objects use it), then checks the whole against
/// `limits` ([`crate::pipeline::limits::check_limits`]).
pub fn scene_with(path: &Path, limits: &Limits) -> Result<Scene> {
    scene_from(path, &FileSystem, limits)
}

/// [`scene_with`], the scene file and the files it names read from `files`.
pub fn scene_from(path: &Path, files: &dyn Files, limits: &Limits) -> Result<Scene> {
    let desc = read_scene_file(path, files, limits)?;
    let mut meshes: HashMap<(PathBuf, bool), MeshFile> = HashMap::new();
    let mut textures: HashMap<PathBuf, Arc<Texture>> = HashMap::new();
    let mut objects_out = Vec::new();
    for (k, ob) in desc.objects.iter().enumerate() {
        // a file the scene names is named in its errors, and so is the scene
        let named_by = |e: Error| e.named_by(&format!("object {} of {}", k + 1, path.display()));
        let key = (ob.mesh.clone(), ob.options.mtl);
        if !meshes.contains_key(&key) {
            meshes.insert(key.clone(), mesh_file(&ob.mesh, files, limits, ob.options.mtl).map_err(named_by)?);
        }
        let mut texture = |t: &Option<PathBuf>| -> Result<Option<Arc<Texture>>> {
            let Some(t) = t else { return Ok(None) };
            if !textures.contains_key(t) {
                textures.insert(t.clone(), Arc::new(image::load(t, files, limits).map_err(named_by)?));
            }
            Ok(textures.get(t).cloned())
        };
        let opacity_texture = |t: &Option<PathBuf>| -> Result<Option<Arc<Texture>>> {
            t.as_ref().map(|t| image::load_opacity(t, files, limits).map(Arc::new).map_err(named_by)).transpose()
        };
        let tex = texture(&ob.diffuse_texture)?;
        let maps = Maps {
            specular: texture(&ob.specular_texture)?,
            emissive: texture(&ob.emissive_texture)?,
            normal: texture(&ob.normal_texture)?,
            alpha: None,
            opacity: None,
        };
        let mut maps = maps;
        let (factor, alpha) = (ob.opacity, opacity_texture(&ob.opacity_texture)?);
        match ob.alpha_cutoff {
            Some(cutoff) => {
                let factor = factor.unwrap_or(1.0);
                maps.alpha = Some(Arc::new(crate::texture::AlphaMask { cutoff, factor, alpha }));
            }
            None if factor.is_some() || alpha.is_some() => {
                let factor = factor.unwrap_or(1.0);
                maps.opacity = Some(Arc::new(crate::texture::Opacity { factor, alpha }));
            }
            None => {}
        }
        let at = Placement {
            material: ob.material,
            given: ob.given,
            texture: tex.as_ref(),
            texture_path: ob.diffuse_texture.as_deref(),
            maps,
            world: ob.world,
            options: ob.options,
        };
        let mut made = objects(&meshes[&key], &at, &ob.mesh);
        if let Some(name) = &ob.part {
            let parts = &meshes[&key].parts;
            let at = format!("[[object]] #{} part", k + 1);
            let keep = |i: usize| match name {
                file::PartName::Index(n) => i == *n,
                file::PartName::Name(n) => {
                    parts[i].node.as_deref() == Some(n.as_str()) || parts[i].name.as_deref() == Some(n.as_str())
                }
            };
            made = made.into_iter().enumerate().filter(|&(i, _)| keep(i)).map(|(_, o)| o).collect();
            if made.is_empty() {
                let names: Vec<String> = parts
                    .iter()
                    .enumerate()
                    .map(|(i, p)| match p.node.as_deref().or(p.name.as_deref()) {
                        Some(n) => format!("{i} ({n})"),
                        None => i.to_string(),
                    })
                    .collect();
                let what = match name {
                    file::PartName::Index(n) => n.to_string(),
                    file::PartName::Name(n) => format!("{n:?}"),
                };
                return Err(Error::input(
                    path,
                    format!(
                        "{at} = {what}: {} has no such part: expected one of {}",
                        ob.mesh.display(),
                        names.join(", ")
                    ),
                ));
            }
        }
        objects_out.extend(made);
    }
    let notes = meshes.values().flat_map(|m| m.notes.iter().cloned()).collect();
    let mut scene = Scene {
        output: desc.output,
        camera: desc.camera,
        objects: objects_out,
        lights: desc.lights,
        notes,
        ground: None,
    };
    scene.set_ground(desc.ground);
    crate::pipeline::limits::check_limits(limits, &scene, path)?;
    for o in &scene.objects {
        if o.options.filter == Some(crate::options::Filter::Trilinear) {
            // once, at load; in an sRGB render colour maps are averaged in
            // linear light, data maps (specular grey, normals) never
            let srgb = scene.output.transform.colour == crate::options::ColourSpace::Srgb;
            let maps =
                [(&o.texture, srgb), (&o.maps.emissive, srgb), (&o.maps.specular, false), (&o.maps.normal, false)];
            for (t, linear_light) in maps {
                if let Some(t) = t {
                    t.prepare_mipmaps(linear_light);
                }
            }
        }
    }
    Ok(scene)
}

/// [`mesh_scene_with`] with the default [`Limits`] and the chapter's options.
pub fn mesh_scene(path: &Path, width: u32, height: u32) -> Result<Scene> {
    mesh_scene_with(path, width, height, &Limits::default(), ObjectOptions::default())
}

/// A scene around a mesh file alone: the default material, the camera framed
/// on its bounding box, one light from the viewer's upper front right. Its
/// vertex colours, where it has them, are drawn (m_d = colour ⊗ white, or
/// ⊗ a glTF base colour).
pub fn mesh_scene_with(path: &Path, width: u32, height: u32, limits: &Limits, options: ObjectOptions) -> Result<Scene> {
    mesh_scene_from(path, &FileSystem, width, height, limits, options)
}

/// [`mesh_scene_with`], the mesh (and a glTF file's buffers and images)
/// read from `files`.
pub fn mesh_scene_from(
    path: &Path,
    files: &dyn Files,
    width: u32,
    height: u32,
    limits: &Limits,
    options: ObjectOptions,
) -> Result<Scene> {
    let (objects, up, notes) = mesh_objects(path, files, limits, options)?;
    let mut scene = Scene::framing(objects, up, width, height);
    scene.notes = notes;
    crate::pipeline::limits::check_limits(limits, &scene, path)?;
    Ok(scene)
}

/// The objects of a mesh file alone, before they are framed: one per part,
/// the default material (or the file's base colour), and its vertex
/// colours, where it has them, drawn (m_d = colour ⊗ white, or ⊗ a glTF
/// base colour); with the file's up axis and its notes.
pub fn mesh_objects(
    path: &Path,
    files: &dyn Files,
    limits: &Limits,
    options: ObjectOptions,
) -> Result<(Vec<Object>, DVec3, Vec<String>)> {
    let file = mesh_from(path, files, limits)?;
    let mut objects = objects(&file, &Placement { options, ..Placement::plain() }, path);
    // a coloured scan is seen in its colours, as they are: white m_d
    // under them where the file gives no base colour
    for (o, part) in objects.iter_mut().zip(&file.parts) {
        if o.mesh.has_colours() {
            o.options.vertex_colours = true;
            if part.base_colour.is_none() && part.mtl.as_ref().is_none_or(|m| m.desc.diffuse.is_none()) {
                o.material.diffuse = glam::Vec3::ONE;
            }
        }
    }
    Ok((objects, file.up, file.notes))
}
