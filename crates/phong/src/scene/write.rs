//! A scene as a scene file (`docs/scene-format.md`) that reads back to the
//! same scene, so that `phong render` of it writes the same bytes: the
//! viewer's "Save scene".
//!
//! Every number is written as the exact decimal of the value the renderer
//! holds (an f32 as its f64, which reads back to the same f32), and where
//! reading applies a function (a light's direction is normalised, a spot's
//! angles become cosines) the value written is one that the function takes
//! to exactly what is held. A mesh or texture that no file the format can
//! name holds (one made in memory, the demo's, a glTF file's part, a
//! texture map) is written beside the scene file as a companion, a PLY or
//! PNG file that reads back to it bit for bit ([`Companions`]); where no
//! companions can be written, it is refused with a message that says what.

use std::collections::HashMap;
use std::fmt::Write;
use std::path::{Path, PathBuf};

use glam::{DVec3, Vec3};

use super::ground::Ground;
use super::{Object, Scene};
use crate::lighting::{Light, LightKind, Material, ShadowMode, SpecularModel};
use crate::options::{ColourSpace, Cull, Filter, Shading, ToneMap};

/// Where a saved scene's companion files go: the meshes and textures that
/// no file the format can name holds, as PLY and PNG files named relative
/// to the scene file.
pub trait Companions {
    /// Whether every mesh and texture is written as a companion, those
    /// with files too (a scene carried whole to another machine).
    fn embed(&self) -> bool {
        false
    }

    /// Keeps `bytes` as the companion `name` (a plain file name); what
    /// the scene file names it, or why it cannot.
    fn write(&mut self, name: &str, bytes: Vec<u8>) -> Result<String, String>;
}

/// No companions: a scene that needs one is refused, saying what.
pub struct NoCompanions;

impl Companions for NoCompanions {
    fn write(&mut self, name: &str, _: Vec<u8>) -> Result<String, String> {
        Err(format!("it is not from a file, and this scene is written without companion files to hold it ({name})"))
    }
}

/// Companions written into a folder, each named `PREFIX-NAME`.
pub struct Folder {
    /// The scene file's folder.
    pub dir: PathBuf,
    /// The scene file's stem, so that two scenes saved side by side keep
    /// their own companions.
    pub prefix: String,
}

impl Folder {
    /// Companions beside the scene file `path`.
    pub fn beside(path: &Path) -> Folder {
        let dir = path.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new(".")).to_owned();
        let prefix = path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_else(|| "scene".into());
        Folder { dir, prefix }
    }
}

impl Companions for Folder {
    fn write(&mut self, name: &str, bytes: Vec<u8>) -> Result<String, String> {
        let file = format!("{}-{name}", self.prefix);
        let path = self.dir.join(&file);
        crate::write_atomically(&path, |w| std::io::Write::write_all(w, &bytes))
            .map_err(|e| format!("{}: cannot write it: {e}", path.display()))?;
        Ok(file)
    }
}

/// Companions held in memory, each named `PREFIX-NAME` as [`Folder`]
/// names them, only those that no file holds: a web page's download.
#[derive(Default)]
pub struct Beside {
    /// The scene file's stem.
    pub prefix: String,
    /// The companions by name.
    pub files: crate::load::InMemory,
}

impl Companions for Beside {
    fn write(&mut self, name: &str, bytes: Vec<u8>) -> Result<String, String> {
        let file = format!("{}-{name}", self.prefix);
        self.files.insert(file.as_str(), bytes);
        Ok(file)
    }
}

/// Every mesh and texture as a companion, in memory: a scene whole, as
/// text and bytes ([`crate::load::scene_from`] reads it back from them).
#[derive(Default)]
pub struct Embedded {
    /// The companions by name.
    pub files: crate::load::InMemory,
}

impl Companions for Embedded {
    fn embed(&self) -> bool {
        true
    }

    fn write(&mut self, name: &str, bytes: Vec<u8>) -> Result<String, String> {
        self.files.insert(name, bytes);
        Ok(name.to_string())
    }
}

/// The scene file of `scene` (file paths as the objects name them),
/// refusing what needs a companion file.
pub fn to_toml(scene: &Scene) -> Result<String, String> {
    to_toml_with(scene, &mut NoCompanions)
}

/// The scene file of `scene`, what no file holds written to `companions`.
pub fn to_toml_with(scene: &Scene, companions: &mut dyn Companions) -> Result<String, String> {
    let mut files = Written { companions, meshes: HashMap::new(), textures: HashMap::new() };
    let mut t = String::new();
    let o = &scene.output;
    let _ = writeln!(t, "# written by phong (the viewer's Save scene)");
    let _ = writeln!(t, "[output]\nwidth = {}\nheight = {}\nbackground = {}", o.width, o.height, v3(o.background));
    if o.samples != 1 {
        let _ = writeln!(t, "samples = {}", o.samples);
    }
    if o.transform.colour != ColourSpace::Linear {
        let _ = writeln!(t, "color = \"srgb\"");
    }
    if o.transform.exposure != 1.0 {
        let _ = writeln!(t, "exposure = {:?}", o.transform.exposure as f64);
    }
    match o.transform.tone_map {
        ToneMap::None => {}
        ToneMap::Reinhard => t.push_str("tone_map = \"reinhard\"\n"),
        ToneMap::Aces => t.push_str("tone_map = \"aces\"\n"),
    }
    let c = &scene.camera;
    let _ = writeln!(t, "\n[camera]\neye = {}\ntarget = {}\nup = {}", d3(c.eye), d3(c.target), d3(c.up));
    match c.intrinsics {
        // (for the image written: the file's intrinsics are its own size's)
        Some(k) => {
            let k = k.for_size(o.width, o.height);
            let _ = writeln!(t, "intrinsics = [{:?}, {:?}, {:?}, {:?}]", k.fx, k.fy, k.cx, k.cy);
        }
        None => {
            let _ = writeln!(t, "fov_y_deg = {:?}", c.fov_y_deg);
        }
    }
    let _ = writeln!(t, "near = {:?}\nfar = {:?}", c.near, c.far);
    // (the ground, the last object where there is one, is its table)
    for (k, object) in scene.models().iter().enumerate() {
        write_object(&mut t, k, object, scene, &mut files)?;
    }
    for light in &scene.lights {
        write_light(&mut t, light);
    }
    if let Some(g) = &scene.ground {
        write_ground(&mut t, g);
    }
    Ok(t)
}

/// The companions written so far, each mesh and texture once however many
/// objects share it.
struct Written<'a> {
    companions: &'a mut dyn Companions,
    meshes: HashMap<*const crate::Mesh, String>,
    textures: HashMap<*const crate::Texture, String>,
}

impl Written<'_> {
    /// How the scene file names `ob`'s mesh: its file, where the format
    /// can name it (OBJ, STL or PLY, one object per file), else a PLY
    /// companion.
    fn mesh(&mut self, k: usize, ob: &Object, scene: &Scene) -> Result<String, String> {
        if !self.companions.embed() {
            if let Some(file) = nameable_mesh(ob, scene) {
                return Ok(absolute(file));
            }
        }
        let key = std::sync::Arc::as_ptr(&ob.mesh);
        if let Some(name) = self.meshes.get(&key) {
            return Ok(name.clone());
        }
        let name =
            self.companions.write(&format!("object{k}.ply"), crate::load::ply::to_bytes(&ob.mesh)).map_err(|e| {
                match &ob.source {
                    Some(src) => format!("object {k} ({src}): {e}"),
                    None => format!("object {k}: {e}"),
                }
            })?;
        self.meshes.insert(key, name.clone());
        Ok(name)
    }

    /// How the scene file names a texture: `file` where known, else a PNG
    /// companion named after its object and `role`.
    fn texture(
        &mut self,
        k: usize,
        texture: &std::sync::Arc<crate::Texture>,
        file: Option<&str>,
        role: &str,
    ) -> Result<String, String> {
        if let (Some(file), false) = (file, self.companions.embed()) {
            return Ok(absolute(file));
        }
        let key = std::sync::Arc::as_ptr(texture);
        if let Some(name) = self.textures.get(&key) {
            return Ok(name.clone());
        }
        let mut png = Vec::new();
        let rgb: Vec<u8> = texture.top_down_rgb8();
        crate::encode_image(&rgb, texture.width(), texture.height(), crate::ImageFormat::Png, &mut png)
            .map_err(|e| format!("object {k}: its {role} texture cannot be encoded: {e}"))?;
        let name =
            self.companions.write(&format!("object{k}-{role}.png"), png).map_err(|e| format!("object {k}: {e}"))?;
        self.textures.insert(key, name.clone());
        Ok(name)
    }
}

/// `ob`'s mesh file, where a scene file can name it: an OBJ, STL or PLY
/// file that gives this one object.
fn nameable_mesh<'a>(ob: &'a Object, scene: &Scene) -> Option<&'a str> {
    let mesh = ob.source.as_deref()?;
    // (the demo's meshes are built in)
    if mesh.starts_with("demo: ") {
        return None;
    }
    let ext = Path::new(mesh).extension().and_then(|e| e.to_str()).unwrap_or("").to_ascii_lowercase();
    if !matches!(ext.as_str(), "obj" | "stl" | "ply") {
        return None;
    }
    // a file of several parts (an OBJ's groups) gives them all
    if scene.objects.iter().filter(|o| o.source.as_deref() == Some(mesh)).count() > 1 {
        return None;
    }
    Some(mesh)
}

/// `ob`'s mesh file and its part there, where the scene file can name the
/// part (`part = N`): a glTF file's, or one of an OBJ's materials, still
/// drawn with the texture and maps the file gives it (the file gives them
/// again when it is read back).
fn nameable_part<'a>(ob: &'a Object, files: &Written) -> Option<(&'a str, usize)> {
    let (file, part) = (ob.source.as_deref()?, ob.part.as_ref()?);
    let ext = Path::new(file).extension().and_then(|e| e.to_str()).unwrap_or("").to_ascii_lowercase();
    let several = part.parts > 1 && ext == "obj";
    if files.companions.embed() || file.starts_with("demo: ") || !(ext == "gltf" || ext == "glb" || several) {
        return None;
    }
    let (m, own) = (&ob.maps, &part.maps);
    let unchanged = same(&ob.texture, &part.texture)
        && same(&m.specular, &own.specular)
        && same(&m.emissive, &own.emissive)
        && same(&m.normal, &own.normal)
        && same(&m.alpha, &own.alpha)
        && same(&m.opacity, &own.opacity);
    unchanged.then_some((file, part.index))
}

/// Whether both are the same shared value, or both none.
fn same<T>(a: &Option<std::sync::Arc<T>>, b: &Option<std::sync::Arc<T>>) -> bool {
    match (a, b) {
        (Some(a), Some(b)) => std::sync::Arc::ptr_eq(a, b),
        (None, None) => true,
        _ => false,
    }
}

fn write_object(t: &mut String, k: usize, ob: &Object, scene: &Scene, files: &mut Written) -> Result<(), String> {
    if let Some((file, index)) = nameable_part(ob, files) {
        let _ = writeln!(t, "\n[[object]]\nmesh = {}\npart = {index}", string(&absolute(file)));
        // the texture and maps are the file's; under its texture, `diffuse`
        // would only change which of an MTL's maps is read (map_Kd × Kd, or as stored)
        let m = &ob.material;
        let diffuse = if ob.texture.is_some() { None } else { Some(m.diffuse) };
        write_material_keys(t, diffuse, m);
        return write_options(t, ob);
    }
    let mesh = files.mesh(k, ob, scene)?;
    let _ = writeln!(t, "\n[[object]]\nmesh = {}", string(&mesh));
    if let Some(texture) = &ob.texture {
        let name = files.texture(k, texture, ob.texture_source.as_deref(), "diffuse")?;
        let _ = writeln!(t, "diffuse_texture = {}", string(&name));
    }
    for (map, key, role) in [
        (&ob.maps.specular, "specular_texture", "specular"),
        (&ob.maps.emissive, "emissive_texture", "emissive"),
        (&ob.maps.normal, "normal_texture", "normal"),
    ] {
        if let Some(texture) = map {
            let name = files.texture(k, texture, None, role)?;
            let _ = writeln!(t, "{key} = {}", string(&name));
        }
    }
    // blended (glTF BLEND, an MTL's d), or cut out (glTF MASK)
    let mask = ob.maps.alpha.as_deref().map(|m| (m.factor, &m.alpha, Some(m.cutoff)));
    let blend = ob.maps.opacity.as_deref().map(|o| (o.factor, &o.alpha, None));
    if let Some((factor, alpha, cutoff)) = blend.or(mask) {
        let _ = writeln!(t, "opacity = {:?}", factor as f64);
        if let Some(alpha) = alpha {
            let name = files.texture(k, alpha, None, "opacity")?;
            let _ = writeln!(t, "opacity_texture = {}", string(&name));
        }
        if let Some(cutoff) = cutoff {
            let _ = writeln!(t, "alpha_cutoff = {:?}", cutoff as f64);
        }
    }
    write_material(t, &ob.material);
    write_options(t, ob)
}

/// `ob`'s transform and options.
fn write_options(t: &mut String, ob: &Object) -> Result<(), String> {
    let m = &ob.material;
    let w = ob.world.to_cols_array();
    if ob.world != glam::DMat4::IDENTITY {
        let numbers: Vec<String> = w.iter().map(|x| format!("{x:?}")).collect();
        let _ = writeln!(t, "transform = {{ matrix = [{}] }}", numbers.join(", "));
    }
    let opts = &ob.options;
    match opts.shading {
        Shading::Phong => {}
        Shading::Gouraud => t.push_str("shading = \"gouraud\"\n"),
        Shading::Flat => t.push_str("shading = \"flat\"\n"),
    }
    if m.specular_model == SpecularModel::BlinnPhong {
        t.push_str("specular_model = \"blinn-phong\"\n");
    }
    if m.gate_specular {
        t.push_str("gate_specular = true\n");
    }
    match opts.cull {
        Cull::None => {}
        Cull::Back => t.push_str("cull = \"back\"\n"),
        Cull::Front => t.push_str("cull = \"front\"\n"),
    }
    if opts.two_sided {
        t.push_str("two_sided = true\n");
    }
    if !opts.casts_shadows {
        t.push_str("casts_shadows = false\n");
    }
    if opts.vertex_colours {
        t.push_str("vertex_colors = true\n");
    }
    if !opts.mtl {
        t.push_str("mtl = false\n");
    }
    if opts.gltf_maps {
        t.push_str("gltf_maps = true\n");
    }
    match opts.filter {
        None => {}
        Some(Filter::Nearest) => t.push_str("filter = \"nearest\"\n"),
        Some(Filter::Bilinear) => t.push_str("filter = \"bilinear\"\n"),
        Some(Filter::Trilinear) => t.push_str("filter = \"trilinear\"\n"),
    }
    Ok(())
}

fn write_light(t: &mut String, l: &Light) {
    t.push_str("\n[[light]]\n");
    match l.kind {
        LightKind::Directional => {
            t.push_str("kind = \"directional\"\n");
            let _ = writeln!(t, "direction = {}", v3(preimage_of_unit(l.direction)));
        }
        LightKind::Point => {
            t.push_str("kind = \"point\"\n");
            let _ = writeln!(t, "position = {}", v3(l.position));
            attenuation(t, l);
        }
        LightKind::Spot => {
            t.push_str("kind = \"spot\"\n");
            let _ = writeln!(t, "position = {}\ndirection = {}", v3(l.position), v3(preimage_of_unit(l.direction)));
            let _ = writeln!(
                t,
                "inner_deg = {:?}\nouter_deg = {:?}",
                degrees_of_cos(l.cos_inner) as f64,
                degrees_of_cos(l.cos_outer) as f64
            );
            attenuation(t, l);
        }
    }
    let _ = writeln!(t, "diffuse = {}\nspecular = {}\nambient = {}", v3(l.diffuse), v3(l.specular), v3(l.ambient));
    let s = &l.shadow;
    match s.mode {
        ShadowMode::None => {}
        ShadowMode::Hard => t.push_str("shadow = \"hard\"\n"),
        ShadowMode::Pcf => t.push_str("shadow = \"pcf\"\n"),
    }
    if s.is_on() {
        let _ = writeln!(
            t,
            "shadow_resolution = {}\nshadow_bias = [{:?}, {:?}]",
            s.resolution, s.bias[0] as f64, s.bias[1] as f64
        );
    }
}

fn write_ground(t: &mut String, g: &Ground) {
    t.push_str("\n[ground]\n");
    if let Some(size) = g.size {
        let _ = writeln!(t, "size = {size:?}");
    }
    if let Some(offset) = g.offset {
        let _ = writeln!(t, "offset = {offset:?}");
    }
    if let Some(up) = g.up {
        let _ = writeln!(t, "up = {}", d3(up));
    }
    write_material(t, &g.material);
}

/// A material's m_s, m_a, m_e and sh, and m_d where given.
fn write_material_keys(t: &mut String, diffuse: Option<Vec3>, m: &Material) {
    if let Some(d) = diffuse {
        let _ = writeln!(t, "diffuse = {}", v3(d));
    }
    let _ = writeln!(
        t,
        "specular = {}\nambient = {}\nemissive = {}\nshininess = {:?}",
        v3(m.specular),
        v3(m.ambient),
        v3(m.emissive),
        m.shininess as f64
    );
}

/// A material's m_d, m_s, m_a, m_e and sh.
fn write_material(t: &mut String, m: &Material) {
    let _ = writeln!(
        t,
        "diffuse = {}\nspecular = {}\nambient = {}\nemissive = {}\nshininess = {:?}",
        v3(m.diffuse),
        v3(m.specular),
        v3(m.ambient),
        v3(m.emissive),
        m.shininess as f64
    );
}

fn attenuation(t: &mut String, l: &Light) {
    let a = l.attenuation;
    let _ = writeln!(t, "constant = {:?}\nlinear = {:?}\nquadratic = {:?}", a.x as f64, a.y as f64, a.z as f64);
}

/// A vector that normalising (as reading a direction does) takes to `u`
/// exactly: `u` itself where that holds, else the nearest neighbour that
/// does (a unit vector's length in f32 is not always exactly 1).
fn preimage_of_unit(u: Vec3) -> Vec3 {
    let normalised = |v: Vec3| v.try_normalize().map(|n| n.to_array().map(f32::to_bits));
    let want = Some(u.to_array().map(f32::to_bits));
    if normalised(u) == want {
        return u;
    }
    let step = |x: f32, k: i32| f32::from_bits((x.to_bits() as i32).wrapping_add(k) as u32);
    for k in [1, -1, 2, -2, 3, -3, 4, -4] {
        for scale in [1.0f32, 2.0, 0.5, 3.0] {
            for axis in 0..4 {
                let mut v = u * scale;
                if axis < 3 {
                    v[axis] = step(v[axis], k);
                } else {
                    v = Vec3::new(step(v.x, k), step(v.y, k), step(v.z, k));
                }
                if normalised(v) == want {
                    return v;
                }
            }
        }
    }
    u
}

/// Degrees whose `to_radians().cos()` in f32 (as reading a spot's angle
/// does) is `c` exactly, where one is found near acos(c).
fn degrees_of_cos(c: f32) -> f32 {
    let d = (c as f64).clamp(-1.0, 1.0).acos().to_degrees() as f32;
    let at = |k: i32| f32::from_bits((d.to_bits() as i32).wrapping_add(k) as u32);
    (0..64).flat_map(|k| [k, -k]).map(at).find(|x| x.to_radians().cos().to_bits() == c.to_bits()).unwrap_or(d)
}

fn v3(v: Vec3) -> String {
    format!("[{:?}, {:?}, {:?}]", v.x as f64, v.y as f64, v.z as f64)
}

fn d3(v: DVec3) -> String {
    format!("[{:?}, {:?}, {:?}]", v.x, v.y, v.z)
}

/// `path` made absolute (against the current folder), so that the file
/// can be saved anywhere.
fn absolute(path: &str) -> String {
    // (without `..` where the file is there to resolve it)
    std::fs::canonicalize(path)
        .or_else(|_| std::path::absolute(path))
        .map(|p| p.display().to_string())
        .unwrap_or_else(|_| path.to_string())
}

fn string(s: &str) -> String {
    // a TOML basic string: quotes and backslashes escaped
    format!("\"{}\"", s.replace('\\', "\\\\").replace('"', "\\\""))
}
