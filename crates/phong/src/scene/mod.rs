//! The scene in memory: what the pipeline draws. [`file`](mod@file) reads it from the
//! TOML scene format; [`Scene::framing`] builds one around a bare mesh, and
//! [`look`] places its camera from the command line.

#[cfg(feature = "clap")]
pub mod args;
pub mod file;
pub mod ground;
pub mod look;
pub mod source;
pub mod write;

use std::sync::Arc;

use glam::{DMat4, DVec3, Vec3};

use crate::camera;
use crate::lighting::{Light, Material};
use crate::mesh::Mesh;
use crate::options::Cull;
use crate::options::Filter;
use crate::options::OutputTransform;
use crate::options::Shading;
use crate::texture::Texture;

/// The `[output]` table.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Output {
    /// Pixels across.
    pub width: u32,
    /// Pixels down.
    pub height: u32,
    /// The clear colour: pixels no triangle covers (it goes through the same
    /// output transform as shaded pixels).
    pub background: Vec3,
    /// Exposure, tone map and colour space (beyond the chapter; the
    /// default changes nothing).
    pub transform: OutputTransform,
    /// Coverage samples a pixel: 1 (the chapter's), 2, 4 or 8.
    pub samples: u32,
}

impl Output {
    /// An image of `width` × `height` cleared to `background`, with the
    /// chapter's (identity) output transform.
    pub fn new(width: u32, height: u32, background: Vec3) -> Output {
        Output { width, height, background, transform: OutputTransform::default(), samples: 1 }
    }
}

/// The `[camera]` table: gluLookAt and gluPerspective's arguments.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    /// EYE, the shaders' `eyePos`.
    pub eye: DVec3,
    /// The point looked at.
    pub target: DVec3,
    /// Which way is up.
    pub up: DVec3,
    /// The vertical field of view, in degrees.
    pub fov_y_deg: f64,
    /// The near clip plane's distance.
    pub near: f64,
    /// The far clip plane's distance.
    pub far: f64,
    /// A calibrated camera's intrinsics (OpenCV's K), which replace
    /// gluPerspective's symmetric frustum: beyond the chapter, for
    /// rendering what a real camera saw. `fov_y_deg` is then the vertical
    /// field of view they give, for framing and the viewer.
    pub intrinsics: Option<Intrinsics>,
}

/// A pinhole camera's intrinsics in pixels, as OpenCV's K gives them: the
/// focal lengths fx, fy and the principal point (cx, cy), for an image of
/// `width` × `height` whose pixel centres lie at whole numbers (pixel
/// (0, 0)'s centre is (0, 0)): a point at (X, Y, Z) in the camera's frame
/// (x right, y down, z forward) lands at u = fx X/Z + cx, v = fy Y/Z + cy.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Intrinsics {
    /// Focal length along x, in pixels.
    pub fx: f64,
    /// Focal length along y, in pixels.
    pub fy: f64,
    /// The principal point's column.
    pub cx: f64,
    /// The principal point's row.
    pub cy: f64,
    /// The image width they are given for.
    pub width: u32,
    /// The image height they are given for.
    pub height: u32,
}

impl Intrinsics {
    /// The same frustum for an image of `width` × `height` (a resized
    /// render): pixels scaled about the image's corner, not its centres.
    pub fn for_size(&self, width: u32, height: u32) -> Intrinsics {
        if (width, height) == (self.width, self.height) {
            return *self;
        }
        let (sx, sy) = (width as f64 / self.width as f64, height as f64 / self.height as f64);
        Intrinsics {
            fx: self.fx * sx,
            fy: self.fy * sy,
            cx: (self.cx + 0.5) * sx - 0.5,
            cy: (self.cy + 0.5) * sy - 0.5,
            width,
            height,
        }
    }

    /// The vertical field of view they give, in degrees (through the
    /// image's full height, wherever the principal point is).
    pub fn fov_y_deg(&self) -> f64 {
        let h = self.height as f64;
        ((self.cy + 0.5) / self.fy).atan().to_degrees() + ((h - 0.5 - self.cy) / self.fy).atan().to_degrees()
    }
}

impl Camera {
    /// `viewMat`.
    pub fn view_matrix(&self) -> DMat4 {
        camera::look_at(self.eye, self.target, self.up)
    }

    /// `projMat` for an image of `width` × `height`: gluPerspective's, or
    /// the intrinsics' frustum.
    pub fn projection_matrix(&self, width: u32, height: u32) -> DMat4 {
        match self.intrinsics {
            None => camera::perspective(self.fov_y_deg, width as f64 / height as f64, self.near, self.far),
            Some(k) => {
                let k = k.for_size(width, height);
                camera::from_intrinsics(k.fx, k.fy, k.cx, k.cy, width, height, self.near, self.far)
            }
        }
    }
}

/// One draw call: a mesh placed by `worldMat`, with its material and texture.
#[derive(Clone, Debug)]
pub struct Object {
    /// Its mesh, shared by objects that name the same file.
    pub mesh: Arc<Mesh>,
    /// `worldMat`.
    pub world: DMat4,
    /// Its material.
    pub material: Material,
    /// `s_tex0`, giving m_d; only used when the mesh has texture coordinates.
    pub texture: Option<Arc<Texture>>,
    /// Its choices beyond the chapter.
    pub options: ObjectOptions,
    /// Texture maps beyond the chapter's one.
    pub maps: Maps,
    /// Where its mesh came from (a file's path, or a name), for messages
    /// and `explain`.
    pub source: Option<String>,
    /// The file `texture` was read from, where a scene file named it.
    pub texture_source: Option<String>,
    /// Its material's name in the mesh file (an OBJ's `usemtl`, a glTF
    /// material's name), for `explain`.
    pub material_name: Option<String>,
    /// Which part of its mesh file it is, where it came from one.
    pub part: Option<PartOf>,
}

/// Which part of its mesh file an object is, and what the file alone gives
/// it: a saved scene names the part (`part = N`) where the object still
/// draws the file's own texture and maps.
#[derive(Clone, Debug)]
pub struct PartOf {
    /// Its index among the file's parts (a glTF file's primitives in the
    /// order drawn, an OBJ's materials in the order of first use).
    pub index: usize,
    /// How many parts the file has.
    pub parts: usize,
    /// The diffuse texture the file gives it.
    pub texture: Option<Arc<Texture>>,
    /// The maps the file gives it.
    pub maps: Maps,
}

/// Texture maps beyond `s_tex0` (m_d), read at the same texture
/// coordinates.
#[derive(Clone, Debug, Default)]
pub struct Maps {
    /// glTF's alpha mask: fragments below its cutoff are discarded (used
    /// without `gltf_maps`: it is the shape of leaves and fences).
    pub alpha: Option<Arc<crate::texture::AlphaMask>>,
    /// A blended surface's opacity (glTF BLEND, an MTL's `d` < 1): drawn
    /// after the opaque objects, back to front, blended over them.
    pub opacity: Option<Arc<crate::texture::Opacity>>,
    /// m_s is multiplied by the map's grey level (the mean of r, g, b).
    pub specular: Option<Arc<Texture>>,
    /// m_e is multiplied by the map.
    pub emissive: Option<Arc<Texture>>,
    /// Tangent-space normals: (r, g, b) = (x, y, z), 128 being 0; the
    /// tangent frame comes from the screen-space derivatives of position and
    /// texture coordinates (no precomputed tangents).
    pub normal: Option<Arc<Texture>>,
}

impl Object {
    /// A draw call with the chapter's options.
    pub fn new(mesh: Arc<Mesh>, world: DMat4, material: Material, texture: Option<Arc<Texture>>) -> Object {
        Object {
            mesh,
            world,
            material,
            texture,
            options: ObjectOptions::default(),
            maps: Maps::default(),
            source: None,
            texture_source: None,
            material_name: None,
            part: None,
        }
    }

    /// Whether its fragments take m_d from the mesh's vertex colours: asked
    /// for, and the mesh has them.
    pub fn draws_colours(&self) -> bool {
        self.options.vertex_colours && self.mesh.has_colours()
    }
}

/// Per-object choices beyond the chapter; each default is the chapter's.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ObjectOptions {
    /// Where lighting is computed: per fragment (the chapter), per vertex
    /// (Gouraud) or per fragment with face normals (flat).
    pub shading: Shading,
    /// Which faces are not drawn.
    pub cull: Cull,
    /// Light back faces with n flipped.
    pub two_sided: bool,
    /// The texture filter; `None` takes the render's (bilinear by default).
    pub filter: Option<Filter>,
    /// Use a glTF material's emissive and normal maps (off by default, so
    /// that a glTF file renders as the chapter's model: base colour only).
    pub gltf_maps: bool,
    /// Whether it is drawn into the shadow maps (on by default; the ground
    /// receives shadows only).
    pub casts_shadows: bool,
    /// Draw the mesh's vertex colours: m_d = colour ⊗ (the texture, or
    /// `diffuse`), the colour interpolated perspective-correctly like a
    /// texture coordinate. Off by default in scene files (the chapter has
    /// none); on for a bare mesh file that has them.
    pub vertex_colours: bool,
    /// Use an OBJ file's MTL materials (on by default; `mtl = false` in a
    /// scene file draws its faces as one part with the scene's material).
    pub mtl: bool,
}

impl Default for ObjectOptions {
    fn default() -> ObjectOptions {
        ObjectOptions {
            shading: Shading::default(),
            cull: Cull::default(),
            two_sided: false,
            filter: None,
            gltf_maps: false,
            casts_shadows: true,
            vertex_colours: false,
            mtl: true,
        }
    }
}

/// Everything one frame needs.
#[derive(Clone, Debug)]
pub struct Scene {
    /// The image.
    pub output: Output,
    /// The camera.
    pub camera: Camera,
    /// The objects, in draw order.
    pub objects: Vec<Object>,
    /// The lights, summed in this order.
    pub lights: Vec<Light>,
    /// What the files held that is not drawn (a glTF file's points and
    /// lines), one line each, for the program to say once.
    pub notes: Vec<String>,
    /// The ground under the objects, if any: then the last object is its
    /// square ([`Scene::set_ground`]).
    pub ground: Option<ground::Ground>,
}

impl Scene {
    /// The objects but the ground: what framing and the shadow maps are
    /// fitted to.
    pub fn models(&self) -> &[Object] {
        &self.objects[..self.objects.len() - self.ground.is_some() as usize]
    }
}

/// The centre and radius of a sphere around the objects' bounding box in
/// world space (every mesh's box corners through its world matrix); the
/// unit sphere at the origin where no object has a vertex.
pub fn bounding_sphere(objects: &[Object]) -> (DVec3, f64) {
    bounding_sphere_of(objects)
}

/// [`bounding_sphere`] of any objects (the shadow maps': those that cast
/// shadows).
pub fn bounding_sphere_of<'a>(objects: impl IntoIterator<Item = &'a Object>) -> (DVec3, f64) {
    bounding_sphere_with(objects, |mesh| mesh.bounds())
}

/// [`bounding_sphere_of`], with each mesh's box from `bounds` (such as
/// [`crate::mesh::KnownBounds::of`], which finds it once per mesh).
pub fn bounding_sphere_with<'a>(
    objects: impl IntoIterator<Item = &'a Object>,
    mut bounds: impl FnMut(&Arc<Mesh>) -> Option<(Vec3, Vec3)>,
) -> (DVec3, f64) {
    let (lo, hi) = objects
        .into_iter()
        .filter_map(|o| {
            let (lo, hi) = bounds(&o.mesh)?;
            // the eight corners of the box, in world space
            let corners = (0..8).map(move |k| {
                let c = DVec3::new(
                    if k & 1 == 0 { lo.x } else { hi.x } as f64,
                    if k & 2 == 0 { lo.y } else { hi.y } as f64,
                    if k & 4 == 0 { lo.z } else { hi.z } as f64,
                );
                o.world.transform_point3(c)
            });
            Some(corners.fold((DVec3::INFINITY, DVec3::NEG_INFINITY), |(a, b), p| (a.min(p), b.max(p))))
        })
        .fold((DVec3::INFINITY, DVec3::NEG_INFINITY), |(a, b), (l, h)| (a.min(l), b.max(h)));
    if lo.is_finite() && hi.is_finite() {
        ((lo + hi) * 0.5, ((hi - lo).length() * 0.5).max(1e-6))
    } else {
        (DVec3::ZERO, 1.0)
    }
}
