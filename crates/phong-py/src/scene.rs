//! `phong.Scene`: a scene built from Python (meshes from arrays, lights, a
//! camera, an OpenCV camera), or loaded from a file; written as a scene
//! file that `phong render` renders to the same bytes; pickled whole.
//!
//! Materials, lights and cameras are checked by the scene file's own
//! parser (each given as the table a scene file would hold), so that a
//! Scene holds exactly what a scene file can say, with the same limits and
//! the same messages.

use std::path::Path;
use std::sync::Arc;

use glam::{DMat4, DVec3};
use phong::scene::source::SourceOptions;
use phong::scene::{Object, Output};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict, PyString, PyTuple};

use crate::options::repr;
use crate::{arrays, error, phong_error};

/// What a scene file with one `[[object]]` and one `[[light]]` of the
/// given keys parses to: the parser's checks, for a Scene's parts.
fn parse_tables(output: &str, camera: &str, object: &str, light: &str) -> PyResult<phong::scene::file::SceneDesc> {
    let text = format!(
        "[output]\n{output}\n[camera]\n{camera}\n[[object]]\nmesh = \"m.ply\"\n{object}\n[[light]]\n{}\n",
        if light.is_empty() { "direction = [0, 0, 1]" } else { light }
    );
    phong::scene::file::parse(&text, Path::new("scene")).map_err(|e| {
        // `scene: [[light]] #1 direction: …` → `direction: …`
        let m = e.to_string();
        let m = m.strip_prefix("scene: ").unwrap_or(&m);
        let m = ["[[object]] #1 ", "[[light]] #1 ", "[camera] ", "[output] "]
            .iter()
            .find_map(|p| m.strip_prefix(p))
            .unwrap_or(m);
        error(m)
    })
}

/// A Python value as a TOML value: a bool, a number (finite), a string, or
/// a list of numbers.
fn toml_value(name: &str, v: &Bound<'_, PyAny>) -> PyResult<String> {
    if let Ok(b) = v.extract::<bool>() {
        return Ok(b.to_string());
    }
    if let Ok(s) = v.cast::<PyString>() {
        let s = s.to_cow()?;
        return Ok(format!("\"{}\"", s.replace('\\', "\\\\").replace('"', "\\\"")));
    }
    let number = |x: f64| -> PyResult<String> {
        if x.is_finite() {
            Ok(format!("{x:?}"))
        } else {
            Err(error(format!("{name}={x}: expected finite numbers")))
        }
    };
    if let Ok(x) = v.extract::<f64>() {
        return number(x);
    }
    let list: Vec<f64> = arrays::f64_list(v)
        .map_err(|_| error(format!("{name}={}: expected a number or a list of numbers", repr(v))))?;
    Ok(format!("[{}]", list.into_iter().map(number).collect::<PyResult<Vec<_>>>()?.join(", ")))
}

/// `v` where it is given and not None.
fn given<'a, 'py>(v: Option<&'a Bound<'py, PyAny>>) -> Option<&'a Bound<'py, PyAny>> {
    v.filter(|v| !v.is_none())
}

/// `key = value` lines of the given keyword arguments that are not None.
fn keys(args: &[(&str, Option<&Bound<'_, PyAny>>)]) -> PyResult<String> {
    let mut t = String::new();
    for (k, v) in args {
        if let Some(v) = given(*v) {
            t += &format!("{k} = {}\n", toml_value(k, v)?);
        }
    }
    Ok(t)
}

/// A scene: meshes, lights and a camera. Built with ``add_mesh``,
/// ``add_light`` and ``set_camera`` (or ``set_camera_opencv``), or read with
/// ``Scene.load(path)``. Without a camera it is framed as a mesh file alone
/// is (the whole model in view, a little above and to the right); without
/// a light it has the framed scene's one.
#[pyclass(module = "phong", name = "Scene")]
#[derive(Clone)]
pub struct Scene {
    pub(crate) scene: phong::Scene,
    /// The camera was set (otherwise each render frames the objects).
    pub(crate) camera_set: bool,
    /// Lights were added (otherwise the framed scene's light).
    pub(crate) lights_set: bool,
    /// Where it came from, for messages.
    pub(crate) name: String,
}

impl Scene {
    /// An empty scene of the framed scene's defaults.
    pub(crate) fn empty() -> Scene {
        let (w, h) = phong::scene::source::DEFAULT_SIZE;
        let framed = phong::Scene::framing(Vec::new(), DVec3::Y, w, h);
        Scene {
            scene: phong::Scene { lights: Vec::new(), ..framed },
            camera_set: false,
            lights_set: false,
            name: "Scene".into(),
        }
    }

    /// A loaded scene (a file's), its camera and lights its own.
    pub(crate) fn of(scene: phong::Scene, name: String) -> Scene {
        Scene { scene, camera_set: true, lights_set: true, name }
    }

    /// The scene drawn for `options`: framed where no camera was set, the
    /// size, samples and look options applied, checked against the limits.
    pub(crate) fn for_options(&self, options: &SourceOptions) -> Result<phong::Scene, phong::Error> {
        if self.scene.objects.is_empty() {
            return Err(phong::Error::Invalid(format!("{}: no objects: expected add_mesh(...) first", self.name)));
        }
        let s = &self.scene;
        let (w, h) = options.size_or(s.output.width, s.output.height)?;
        let name = Path::new(&self.name);
        // framed only where a camera or a light is wanted (the bounding box
        // walks every vertex)
        let framed =
            (!self.camera_set || !self.lights_set).then(|| phong::Scene::framing(s.models().to_vec(), DVec3::Y, w, h));
        let mut scene = match (&framed, self.camera_set) {
            (Some(f), false) => phong::Scene { ground: None, ..f.clone() },
            _ => s.clone(),
        };
        scene.output = Output { width: w, height: h, ..s.output };
        if let (Some(f), false) = (framed, self.lights_set) {
            scene.lights = f.lights;
        }
        if !self.camera_set {
            scene.set_ground(s.ground);
        }
        phong::scene::source::finish_framed(scene, options, !self.camera_set, !self.lights_set, name)
    }

    /// The scene as `phong render` of its file would draw it.
    fn complete(&self) -> PyResult<phong::Scene> {
        self.for_options(&SourceOptions::default()).map_err(phong_error)
    }
}

#[pymethods]
impl Scene {
    #[new]
    #[pyo3(signature = (width = 1280, height = 720, background = None))]
    fn new(width: u32, height: u32, background: Option<&Bound<'_, PyAny>>) -> PyResult<Scene> {
        let mut s = Scene::empty();
        s.set_size(width, height)?;
        if let Some(b) = background {
            s.set_background(b)?;
        }
        Ok(s)
    }

    /// Adds a mesh drawn with the given material; returns its index (the
    /// ``object_id`` of its pixels).
    ///
    /// vertices (N, 3) and faces (M, 3) (counter-clockwise triangles of
    /// vertex indices) are required; normals (N, 3) (smooth, area-weighted
    /// normals where not given), uvs (N, 2) and colors (N, 3 or 4; floats
    /// in 0–1 or uint8) are per vertex; texture (H, W, 3 or 4, uint8, rows
    /// from the top) gives m_d through the uvs. diffuse, specular, ambient,
    /// emissive (r, g, b) and shininess are m_d, m_s, m_a, m_e and sh (the
    /// scene format's defaults: 0.8, 0.5, 0.2, 0 and 32; white m_d under
    /// vertex colours). transform: a 4×4 world matrix (row-major, as NumPy
    /// writes it).
    #[pyo3(signature = (vertices, faces, normals = None, uvs = None, colors = None, texture = None,
        diffuse = None, specular = None, ambient = None, emissive = None, shininess = None, transform = None))]
    #[allow(clippy::too_many_arguments)]
    fn add_mesh(
        &mut self,
        vertices: &Bound<'_, PyAny>,
        faces: &Bound<'_, PyAny>,
        normals: Option<&Bound<'_, PyAny>>,
        uvs: Option<&Bound<'_, PyAny>>,
        colors: Option<&Bound<'_, PyAny>>,
        texture: Option<&Bound<'_, PyAny>>,
        diffuse: Option<&Bound<'_, PyAny>>,
        specular: Option<&Bound<'_, PyAny>>,
        ambient: Option<&Bound<'_, PyAny>>,
        emissive: Option<&Bound<'_, PyAny>>,
        shininess: Option<&Bound<'_, PyAny>>,
        transform: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<usize> {
        let positions = arrays::vec3s("vertices", vertices, None)?;
        if positions.is_empty() {
            return Err(error("vertices: the mesh has no vertices: expected shape (N, 3) with N > 0"));
        }
        let n = positions.len();
        let triangles = arrays::faces("faces", faces, n)?;
        if triangles.is_empty() {
            return Err(error("faces: the mesh has no triangles: expected shape (M, 3) with M > 0"));
        }
        let normals = match given(normals) {
            Some(v) => arrays::vec3s("normals", v, Some(n))?,
            None => phong::mesh::smooth_normals(&positions, &triangles),
        };
        let texcoords = match given(uvs) {
            Some(v) => arrays::vec2s("uvs", v, n)?,
            None => Vec::new(),
        };
        let colours = match given(colors) {
            Some(v) => arrays::colours("colors", v, n)?,
            None => Vec::new(),
        };
        let texture = match given(texture) {
            Some(_) if texcoords.is_empty() => {
                return Err(error("texture: the mesh has no uvs: expected uvs= (N, 2) with a texture"))
            }
            Some(v) => Some(Arc::new(arrays::texture("texture", v)?)),
            None => None,
        };
        let world = match given(transform) {
            Some(v) => arrays::matrix4("transform", v)?,
            None => DMat4::IDENTITY,
        };
        if !world.is_finite() {
            return Err(error("transform: expected finite numbers"));
        }
        // the material, checked as a scene file's [[object]] is
        let white =
            (!colours.is_empty() && given(diffuse).is_none()).then(|| "diffuse = [1.0, 1.0, 1.0]\n".to_string());
        let table = keys(&[
            ("diffuse", diffuse),
            ("specular", specular),
            ("ambient", ambient),
            ("emissive", emissive),
            ("shininess", shininess),
        ])? + white.as_deref().unwrap_or("");
        let desc = parse_tables("", "", &table, "")?;
        let mesh = phong::Mesh { positions, normals, texcoords, triangles, colours };
        let k = self.scene.models().len();
        let mut object = Object::new(Arc::new(mesh), world, desc.objects[0].material, texture);
        object.options.vertex_colours = object.mesh.has_colours();
        object.source = Some(format!("add_mesh #{k}"));
        // (before the ground, which stays last)
        self.scene.objects.insert(k, object);
        Ok(k)
    }

    /// Adds a light; returns its index. kind: "directional" (direction
    /// toward the light, the chapter's), "point" (position; constant,
    /// linear, quadratic attenuation) or "spot" (position, direction the
    /// cone's axis, inner_deg, outer_deg). diffuse, specular, ambient:
    /// s_d, s_s, s_a. shadow: "hard" or "pcf" (shadow_resolution,
    /// shadow_bias), or None. The first light added replaces the framed
    /// scene's.
    #[pyo3(signature = (direction = None, kind = None, position = None, diffuse = None, specular = None,
        ambient = None, shadow = None, constant = None, linear = None, quadratic = None, inner_deg = None,
        outer_deg = None, shadow_resolution = None, shadow_bias = None))]
    #[allow(clippy::too_many_arguments)]
    fn add_light(
        &mut self,
        direction: Option<&Bound<'_, PyAny>>,
        kind: Option<&Bound<'_, PyAny>>,
        position: Option<&Bound<'_, PyAny>>,
        diffuse: Option<&Bound<'_, PyAny>>,
        specular: Option<&Bound<'_, PyAny>>,
        ambient: Option<&Bound<'_, PyAny>>,
        shadow: Option<&Bound<'_, PyAny>>,
        constant: Option<&Bound<'_, PyAny>>,
        linear: Option<&Bound<'_, PyAny>>,
        quadratic: Option<&Bound<'_, PyAny>>,
        inner_deg: Option<&Bound<'_, PyAny>>,
        outer_deg: Option<&Bound<'_, PyAny>>,
        shadow_resolution: Option<&Bound<'_, PyAny>>,
        shadow_bias: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<usize> {
        let table = keys(&[
            ("kind", kind),
            ("direction", direction),
            ("position", position),
            ("diffuse", diffuse),
            ("specular", specular),
            ("ambient", ambient),
            ("constant", constant),
            ("linear", linear),
            ("quadratic", quadratic),
            ("inner_deg", inner_deg),
            ("outer_deg", outer_deg),
            ("shadow", shadow),
            ("shadow_resolution", shadow_resolution),
            ("shadow_bias", shadow_bias),
        ])?;
        if given(direction).is_none() && given(kind).is_none() {
            return Err(error("add_light: a directional light needs direction=(x, y, z), toward the light"));
        }
        let light = parse_tables("", "", "", &table)?.lights[0];
        let shadowing = self.scene.lights.iter().filter(|l| l.shadow.is_on()).count() + light.shadow.is_on() as usize;
        let most = phong::lighting::MAX_SHADOWED_LIGHTS;
        if self.lights_set && shadowing > most {
            return Err(error(format!("shadow: at most {most} lights cast shadows")));
        }
        if !self.lights_set {
            self.scene.lights.clear();
            self.lights_set = true;
        }
        self.scene.lights.push(light);
        Ok(self.scene.lights.len() - 1)
    }

    /// The camera as gluLookAt and gluPerspective place it: eye, target,
    /// up, the vertical field of view in degrees, the near and far planes.
    #[pyo3(signature = (eye, target, up = None, fov_y_deg = None, near = None, far = None))]
    fn set_camera(
        &mut self,
        eye: &Bound<'_, PyAny>,
        target: &Bound<'_, PyAny>,
        up: Option<&Bound<'_, PyAny>>,
        fov_y_deg: Option<&Bound<'_, PyAny>>,
        near: Option<&Bound<'_, PyAny>>,
        far: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        let table = keys(&[
            ("eye", Some(eye)),
            ("target", Some(target)),
            ("up", up),
            ("fov_y_deg", fov_y_deg),
            ("near", near),
            ("far", far),
        ])?;
        self.scene.camera = parse_tables("", &table, "", "")?.camera;
        self.camera_set = true;
        Ok(())
    }

    /// A calibrated camera, as OpenCV has it: K the 3×3 intrinsics (fx, fy,
    /// cx, cy in pixels; pixel centres at whole numbers), R (3×3) and t (3)
    /// world → camera (x right, y down, z forward), for an image of width ×
    /// height (which becomes the scene's size); near and far clip the depth.
    #[pyo3(signature = (K, R, t, width, height, near = 0.1, far = 100.0))]
    #[allow(non_snake_case, clippy::too_many_arguments)]
    fn set_camera_opencv(
        &mut self,
        K: &Bound<'_, PyAny>,
        R: &Bound<'_, PyAny>,
        t: &Bound<'_, PyAny>,
        width: u32,
        height: u32,
        near: f64,
        far: f64,
    ) -> PyResult<()> {
        let k = arrays::f64s("K", K, (3, 3))?;
        let r = arrays::f64s("R", R, (3, 3))?;
        let t = arrays::f64s("t", t, (3, 0))?;
        for (i, want) in [(1, 0.0), (3, 0.0), (6, 0.0), (7, 0.0), (8, 1.0)] {
            if k[i] != want {
                let what = if i == 1 {
                    "the skew, which phong's cameras do not have"
                } else {
                    "K = [[fx, 0, cx], [0, fy, cy], [0, 0, 1]]"
                };
                return Err(error(format!("K[{}, {}] = {}: expected {want} ({what})", i / 3, i % 3, k[i])));
            }
        }
        let (fx, fy, cx, cy) = (k[0], k[4], k[2], k[5]);
        let rows = [DVec3::new(r[0], r[1], r[2]), DVec3::new(r[3], r[4], r[5]), DVec3::new(r[6], r[7], r[8])];
        let m = glam::DMat3::from_cols(rows[0], rows[1], rows[2]).transpose();
        let orthonormal = (m.transpose() * m).abs_diff_eq(glam::DMat3::IDENTITY, 1e-6);
        if !orthonormal || m.determinant() < 0.0 {
            return Err(error("R: expected a rotation (orthonormal rows, determinant +1)"));
        }
        // the camera's centre and axes in the world: C = −Rᵀt, rows of R
        let eye = -(m.transpose() * DVec3::new(t[0], t[1], t[2]));
        let (forward, down) = (rows[2], rows[1]);
        // (the parser gives the intrinsics the [output] size below)
        let v = |p: DVec3| format!("[{:?}, {:?}, {:?}]", p.x, p.y, p.z);
        let camera = format!(
            "eye = {}\ntarget = {}\nup = {}\nnear = {near:?}\nfar = {far:?}\nintrinsics = [{fx:?}, {fy:?}, {cx:?}, {cy:?}]\n",
            v(eye),
            v(eye + forward),
            v(-down)
        );
        let desc = parse_tables(&format!("width = {width}\nheight = {height}"), &camera, "", "")?;
        self.scene.camera = desc.camera;
        self.scene.output.width = width;
        self.scene.output.height = height;
        self.camera_set = true;
        Ok(())
    }

    /// A scene file, or a mesh file as the scene ``phong render`` draws for
    /// it (framed camera, default light), or "demo".
    #[staticmethod]
    fn load(py: Python<'_>, path: &Bound<'_, PyAny>) -> PyResult<Scene> {
        let path = crate::source::path_of(path)?;
        let source = phong::scene::source::Source::named(&path);
        let options = SourceOptions::default();
        let scene = py.detach(|| phong::scene::source::load(&source, &options)).map_err(phong_error)?;
        crate::source::warn_notes(py, &scene.notes)?;
        Ok(Scene::of(scene, path.display().to_string()))
    }

    /// The scene file that ``phong render`` renders to this scene's image
    /// (with no options), naming the mesh and texture files it came from.
    /// A mesh made from arrays has no file: ``save(path)`` writes it beside
    /// the scene file.
    fn to_toml(&self) -> PyResult<String> {
        phong::scene::write::to_toml(&self.complete()?).map_err(|e| error(format!("{}: {e}", self.name)))
    }

    /// Writes the scene file at ``path``, and beside it, as PLY and PNG
    /// files named after it, the meshes and textures that no file holds.
    fn save(&self, path: &Bound<'_, PyAny>) -> PyResult<()> {
        let path = crate::source::path_of(path)?;
        let mut companions = phong::scene::write::Folder::beside(&path);
        let text = phong::scene::write::to_toml_with(&self.complete()?, &mut companions)
            .map_err(|e| error(format!("{}: {e}", path.display())))?;
        phong::write_atomically(&path, |w| std::io::Write::write_all(w, text.as_bytes()))
            .map_err(|e| error(format!("{}: cannot write the scene file: {e}", path.display())))
    }

    /// Pixels across.
    #[getter]
    fn width(&self) -> u32 {
        self.scene.output.width
    }

    #[setter]
    fn set_width(&mut self, w: u32) -> PyResult<()> {
        self.set_size(w, self.scene.output.height)
    }

    /// Pixels down.
    #[getter]
    fn height(&self) -> u32 {
        self.scene.output.height
    }

    #[setter]
    fn set_height(&mut self, h: u32) -> PyResult<()> {
        self.set_size(self.scene.output.width, h)
    }

    /// The clear colour (r, g, b).
    #[getter]
    fn background(&self) -> (f32, f32, f32) {
        self.scene.output.background.into()
    }

    #[setter]
    fn set_background(&mut self, v: &Bound<'_, PyAny>) -> PyResult<()> {
        let table = format!("background = {}", toml_value("background", v)?);
        self.scene.output.background = parse_tables(&table, "", "", "")?.output.background;
        Ok(())
    }

    /// The camera: eye, target, up, fov_y_deg, near, far (and fx, fy, cx,
    /// cy where it is calibrated); None until set (framed at each render).
    #[getter]
    fn camera<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        if !self.camera_set {
            return Ok(None);
        }
        let c = &self.scene.camera;
        let d = PyDict::new(py);
        d.set_item("eye", c.eye.to_array())?;
        d.set_item("target", c.target.to_array())?;
        d.set_item("up", c.up.to_array())?;
        d.set_item("fov_y_deg", c.fov_y_deg)?;
        d.set_item("near", c.near)?;
        d.set_item("far", c.far)?;
        if let Some(k) = c.intrinsics {
            d.set_item("K", [[k.fx, 0.0, k.cx], [0.0, k.fy, k.cy], [0.0, 0.0, 1.0]])?;
        }
        Ok(Some(d))
    }

    /// Objects (draw calls).
    fn __len__(&self) -> usize {
        self.scene.models().len()
    }

    fn __repr__(&self) -> String {
        let triangles: usize = self.scene.objects.iter().map(|o| o.mesh.triangles.len()).sum();
        format!(
            "<phong.Scene {}×{}: {} objects, {triangles} triangles, {} lights{}>",
            self.scene.output.width,
            self.scene.output.height,
            self.scene.models().len(),
            if self.lights_set { self.scene.lights.len() } else { 1 },
            if self.camera_set { "" } else { ", framed" }
        )
    }

    /// (scene file, companion files, camera set, lights set): the whole
    /// scene, its meshes and textures as PLY and PNG bytes.
    fn __getstate__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let mut embedded = phong::scene::write::Embedded::default();
        let text = if self.scene.objects.is_empty() {
            String::new()
        } else {
            phong::scene::write::to_toml_with(&self.complete()?, &mut embedded)
                .map_err(|e| error(format!("{}: {e}", self.name)))?
        };
        let files = PyDict::new(py);
        for name in embedded.files.names() {
            let bytes = embedded.files.bytes(name).unwrap_or_default();
            files.set_item(name.display().to_string(), PyBytes::new(py, &bytes))?;
        }
        (
            text,
            files,
            self.camera_set,
            self.lights_set,
            self.name.clone(),
            self.scene.output.width,
            self.scene.output.height,
        )
            .into_pyobject(py)
    }

    fn __setstate__(&mut self, state: &Bound<'_, PyTuple>) -> PyResult<()> {
        let (text, files, camera_set, lights_set, name, width, height): (
            String,
            Bound<'_, PyDict>,
            bool,
            bool,
            String,
            u32,
            u32,
        ) = state.extract()?;
        let mut memory = phong::load::InMemory::new();
        for (k, v) in files.iter() {
            let k: String = k.extract()?;
            let v: Vec<u8> = v.cast::<PyBytes>()?.as_bytes().to_vec();
            memory.insert(k, v);
        }
        let mut s = Scene::empty();
        if !text.is_empty() {
            memory.insert("scene.toml", text.into_bytes());
            let limits = phong::Limits::default();
            s.scene = phong::load::scene_from(Path::new("scene.toml"), &memory, &limits).map_err(phong_error)?;
        }
        s.scene.output.width = width;
        s.scene.output.height = height;
        s.camera_set = camera_set;
        s.lights_set = lights_set;
        s.name = name;
        *self = s;
        Ok(())
    }
}

impl Scene {
    fn set_size(&mut self, w: u32, h: u32) -> PyResult<()> {
        let size = SourceOptions { width: Some(w), height: Some(h), ..Default::default() };
        size.size_or(w, h).map_err(|e| error(crate::options::pythonic(&e.to_string())))?;
        if let Some(k) = &mut self.scene.camera.intrinsics {
            *k = k.for_size(w, h);
        }
        self.scene.output.width = w;
        self.scene.output.height = h;
        Ok(())
    }
}
