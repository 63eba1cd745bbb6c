//! The scene file format, version 1 (`docs/scene-format.md`): TOML text
//! parsed with serde, every table closed to unknown keys, every value
//! checked. It names the files it needs; `crate::load` opens them.

use std::path::{Path, PathBuf};

use glam::{DMat4, DVec3, Vec3};
use serde::Deserialize;

use super::ground::Ground;
use super::{Camera, ObjectOptions, Output};
use crate::error::{Error, Result};
use crate::lighting::{Light, Material, Shadow, ShadowMode, SpecularModel, MAX_SHADOWED_LIGHTS};
use crate::options::Cull;
use crate::options::Filter;
use crate::options::Shading;
use crate::options::{ColourSpace, OutputTransform, ToneMap};

/// The largest width or height the format allows.
pub const MAX_SIZE: u32 = crate::limits::MAX_OUTPUT_SIZE;

#[derive(Deserialize, Debug, Default)]
#[serde(deny_unknown_fields)]
struct OutputTable {
    width: Option<u32>,
    height: Option<u32>,
    background: Option<[f64; 3]>,
    // beyond the chapter
    samples: Option<u32>,
    color: Option<String>,
    exposure: Option<f64>,
    tone_map: Option<String>,
}

#[derive(Deserialize, Debug, Default)]
#[serde(deny_unknown_fields)]
struct CameraTable {
    eye: Option<[f64; 3]>,
    target: Option<[f64; 3]>,
    up: Option<[f64; 3]>,
    fov_y_deg: Option<f64>,
    near: Option<f64>,
    far: Option<f64>,
    // beyond the chapter: a calibrated camera, OpenCV's fx, fy, cx, cy
    intrinsics: Option<[f64; 4]>,
}

#[derive(Deserialize, Debug, Default)]
#[serde(deny_unknown_fields)]
struct TransformTable {
    translate: Option<[f64; 3]>,
    rotate_deg: Option<[f64; 3]>,
    scale: Option<[f64; 3]>,
    matrix: Option<[f64; 16]>,
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
struct ObjectTable {
    mesh: PathBuf,
    diffuse_texture: Option<PathBuf>,
    diffuse: Option<[f64; 3]>,
    specular: Option<[f64; 3]>,
    ambient: Option<[f64; 3]>,
    emissive: Option<[f64; 3]>,
    shininess: Option<f64>,
    transform: Option<TransformTable>,
    // beyond the chapter (docs/scene-format.md, "Extensions")
    specular_texture: Option<PathBuf>,
    emissive_texture: Option<PathBuf>,
    normal_texture: Option<PathBuf>,
    shading: Option<String>,
    specular_model: Option<String>,
    gate_specular: Option<bool>,
    cull: Option<String>,
    two_sided: Option<bool>,
    filter: Option<String>,
    gltf_maps: Option<bool>,
    casts_shadows: Option<bool>,
    vertex_colors: Option<bool>,
    mtl: Option<bool>,
    opacity: Option<f64>,
    opacity_texture: Option<PathBuf>,
    alpha_cutoff: Option<f64>,
    part: Option<PartName>,
}

/// Which part of a mesh file an `[[object]]` draws: `part = 2` (its index
/// among the file's parts) or `part = "Glass"` (a glTF node's or mesh's
/// name, or a material's name: an OBJ's `usemtl`, a glTF material's).
#[derive(Clone, Debug, Deserialize, PartialEq, Eq)]
#[serde(untagged)]
pub enum PartName {
    /// The part's index, from 0.
    Index(usize),
    /// A name the part has.
    Name(String),
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
struct LightTable {
    kind: Option<String>,
    direction: Option<[f64; 3]>,
    position: Option<[f64; 3]>,
    constant: Option<f64>,
    linear: Option<f64>,
    quadratic: Option<f64>,
    inner_deg: Option<f64>,
    outer_deg: Option<f64>,
    diffuse: Option<[f64; 3]>,
    specular: Option<[f64; 3]>,
    ambient: Option<[f64; 3]>,
    // beyond the chapter
    shadow: Option<String>,
    shadow_resolution: Option<u32>,
    shadow_bias: Option<[f64; 2]>,
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
struct GroundTable {
    size: Option<f64>,
    offset: Option<f64>,
    up: Option<[f64; 3]>,
    diffuse: Option<[f64; 3]>,
    specular: Option<[f64; 3]>,
    ambient: Option<[f64; 3]>,
    emissive: Option<[f64; 3]>,
    shininess: Option<f64>,
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
struct SceneTable {
    output: Option<OutputTable>,
    camera: Option<CameraTable>,
    #[serde(default)]
    object: Vec<ObjectTable>,
    #[serde(default)]
    light: Vec<LightTable>,
    ground: Option<GroundTable>,
}

/// One `[[object]]` as the file gives it, its paths resolved against the
/// scene file's folder but not yet loaded.
#[derive(Clone, Debug, PartialEq)]
pub struct ObjectDesc {
    /// The mesh file.
    pub mesh: PathBuf,
    /// The diffuse texture file, if any.
    pub diffuse_texture: Option<PathBuf>,
    /// The material.
    pub material: Material,
    /// Which of the material's keys the file set itself (a glTF or MTL
    /// material yields to each of them).
    pub given: Given,
    /// The world matrix.
    pub world: DMat4,
    /// Shading, culling, filtering.
    pub options: super::ObjectOptions,
    /// The maps beyond m_d's texture: m_s (grey) and m_e.
    pub specular_texture: Option<PathBuf>,
    /// The emissive map file, if any.
    pub emissive_texture: Option<PathBuf>,
    /// The normal map file, if any.
    pub normal_texture: Option<PathBuf>,
    /// The opacity factor, where the file gives one (blended below 1).
    pub opacity: Option<f32>,
    /// The opacity map file (its alpha, or its grey level), if any.
    pub opacity_texture: Option<PathBuf>,
    /// Where given, the opacity cuts the surface out (glTF's MASK: kept
    /// where α ≥ the cutoff) instead of blending it.
    pub alpha_cutoff: Option<f32>,
    /// One part of the mesh file, where given; else every part.
    pub part: Option<PartName>,
}

/// Which material keys an `[[object]]` sets itself: a mesh file's own
/// material (glTF's, an OBJ's MTL) gives the others.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Given {
    /// `diffuse` (m_d).
    pub diffuse: bool,
    /// `specular` (m_s).
    pub specular: bool,
    /// `ambient` (m_a).
    pub ambient: bool,
    /// `emissive` (m_e).
    pub emissive: bool,
    /// `shininess` (sh).
    pub shininess: bool,
}

/// A scene file read and checked, before its meshes and textures are loaded.
#[derive(Clone, Debug, PartialEq)]
pub struct SceneDesc {
    /// The image.
    pub output: Output,
    /// The camera.
    pub camera: Camera,
    /// The objects, in draw order.
    pub objects: Vec<ObjectDesc>,
    /// The lights.
    pub lights: Vec<Light>,
    /// The `[ground]` table, if any.
    pub ground: Option<super::ground::Ground>,
}

/// The key whose value starts at byte `offset`, with its table
/// (`[output] width`), for errors that serde gives without one.
fn key_at(text: &str, offset: usize) -> Option<String> {
    let line_start = text[..offset].rfind('\n').map_or(0, |i| i + 1);
    let line = text[line_start..].lines().next()?;
    let (key, _) = line.split_once('=')?;
    let key = key.trim();
    if key.is_empty() || key.starts_with('#') || key.starts_with('[') {
        return None;
    }
    let table = text[..line_start].lines().rev().map(str::trim).find(|l| l.starts_with('['));
    Some(match table {
        Some(t) => format!("{t} {key}"),
        None => key.to_string(),
    })
}

/// Parses scene text; `path` names it in errors and anchors its relative
/// paths.
pub fn parse(text: &str, path: &Path) -> Result<SceneDesc> {
    let table: SceneTable = toml::from_str(text).map_err(|e| {
        let start = e.span().map(|s| s.start.min(text.len()));
        let line = start.map(|s| text[..s].matches('\n').count() + 1);
        let message = match start.and_then(|s| key_at(text, s)) {
            Some(key) => format!("{key}: {}", e.message()),
            None => e.message().to_string(),
        };
        Error::Input { path: path.to_owned(), line, message }
    })?;
    let base = path.parent().unwrap_or(Path::new(""));
    let bad = |key: &str, message: String| Error::input(path, format!("{key}: {message}"));

    let o = table.output.unwrap_or_default();
    let size = |key: &str, v: Option<u32>, default: u32| -> Result<u32> {
        let v = v.unwrap_or(default);
        if (1..=MAX_SIZE).contains(&v) {
            Ok(v)
        } else {
            Err(bad(key, format!("{v} is out of range: expected 1 ..= {MAX_SIZE}")))
        }
    };
    let exposure = number(&bad, "[output] exposure", o.exposure.unwrap_or(1.0))?;
    if !(exposure > 0.0 && exposure <= MAX_MAGNITUDE) {
        return Err(bad(
            "[output] exposure",
            format!("{exposure} is out of range: expected 0 < exposure <= {MAX_MAGNITUDE:e}"),
        ));
    }
    let samples = o.samples.unwrap_or(1);
    if ![1, 2, 4, 8].contains(&samples) {
        return Err(bad("[output] samples", format!("{samples} is not a sample count: expected 1, 2, 4 or 8")));
    }
    let output = Output {
        samples,
        width: size("[output] width", o.width, 1280)?,
        height: size("[output] height", o.height, 720)?,
        background: colour(&bad, "[output] background", o.background, [0.0; 3])?,
        transform: OutputTransform {
            exposure: exposure as f32,
            tone_map: choice(
                &bad,
                "[output] tone_map",
                o.tone_map.as_deref(),
                &[("none", ToneMap::None), ("reinhard", ToneMap::Reinhard), ("aces", ToneMap::Aces)],
            )?,
            colour: choice(
                &bad,
                "[output] color",
                o.color.as_deref(),
                &[("linear", ColourSpace::Linear), ("srgb", ColourSpace::Srgb)],
            )?,
        },
    };

    let c = table.camera.unwrap_or_default();
    let eye = vector(&bad, "[camera] eye", c.eye.unwrap_or([0.0, 0.0, 3.0]))?;
    let target = vector(&bad, "[camera] target", c.target.unwrap_or([0.0; 3]))?;
    let up = vector(&bad, "[camera] up", c.up.unwrap_or([0.0, 1.0, 0.0]))?;
    let fov_y_deg = number(&bad, "[camera] fov_y_deg", c.fov_y_deg.unwrap_or(45.0))?;
    let near = number(&bad, "[camera] near", c.near.unwrap_or(0.1))?;
    let far = number(&bad, "[camera] far", c.far.unwrap_or(100.0))?;
    if !(fov_y_deg > 0.0 && fov_y_deg < 180.0) {
        return Err(bad("[camera] fov_y_deg", format!("{fov_y_deg} is out of range: expected degrees in (0, 180)")));
    }
    if !(near > 0.0 && near < far) {
        return Err(bad("[camera] near", format!("near = {near}, far = {far}: expected 0 < near < far")));
    }
    let forward = target - eye;
    if forward.length() == 0.0 {
        return Err(bad("[camera] target", "equals eye: expected a point the camera looks at".into()));
    }
    if up.length() == 0.0 || forward.normalize().cross(up.normalize()).length() < 1e-9 {
        return Err(bad(
            "[camera] up",
            "is zero or parallel to the view direction: expected a vector across it".into(),
        ));
    }
    let intrinsics = match c.intrinsics {
        None => None,
        Some(_) if c.fov_y_deg.is_some() => {
            return Err(bad(
                "[camera] intrinsics",
                "with fov_y_deg: expected one or the other (the intrinsics give the field of view)".into(),
            ))
        }
        Some([fx, fy, cx, cy]) => {
            let key = "[camera] intrinsics";
            for v in [fx, fy, cx, cy] {
                number(&bad, key, v)?;
            }
            if !(fx > 0.0 && fy > 0.0 && fx <= MAX_MAGNITUDE && fy <= MAX_MAGNITUDE) {
                return Err(bad(key, format!("fx = {fx}, fy = {fy}: expected focal lengths above 0, in pixels")));
            }
            if cx.abs() > MAX_MAGNITUDE || cy.abs() > MAX_MAGNITUDE {
                return Err(bad(
                    key,
                    format!("cx = {cx}, cy = {cy}: expected a principal point within ±{MAX_MAGNITUDE:e} pixels"),
                ));
            }
            Some(super::Intrinsics { fx, fy, cx, cy, width: output.width, height: output.height })
        }
    };
    let fov_y_deg = intrinsics.map_or(fov_y_deg, |k| k.fov_y_deg());
    let camera = Camera { eye, target, up, fov_y_deg, near, far, intrinsics };

    if table.object.is_empty() {
        return Err(Error::input(path, "no [[object]]: expected one or more"));
    }
    let mut objects = Vec::with_capacity(table.object.len());
    for (i, ob) in table.object.into_iter().enumerate() {
        let key = |k: &str| format!("[[object]] #{} {k}", i + 1);
        let defaults = Material::default();
        let material = Material {
            diffuse: colour(&bad, &key("diffuse"), ob.diffuse, defaults.diffuse.to_array().map(f64::from))?,
            // with a map, the factor defaults to 1: the map gives the value
            specular: colour(
                &bad,
                &key("specular"),
                ob.specular,
                if ob.specular_texture.is_some() { [1.0; 3] } else { defaults.specular.to_array().map(f64::from) },
            )?,
            ambient: colour(&bad, &key("ambient"), ob.ambient, defaults.ambient.to_array().map(f64::from))?,
            emissive: colour(
                &bad,
                &key("emissive"),
                ob.emissive,
                if ob.emissive_texture.is_some() { [1.0; 3] } else { [0.0; 3] },
            )?,
            shininess: shininess(&bad, &key("shininess"), ob.shininess.unwrap_or(32.0))?,
            specular_model: choice(
                &bad,
                &key("specular_model"),
                ob.specular_model.as_deref(),
                &[("phong", SpecularModel::Phong), ("blinn-phong", SpecularModel::BlinnPhong)],
            )?,
            gate_specular: ob.gate_specular.unwrap_or(false),
        };
        let options = ObjectOptions {
            shading: choice(
                &bad,
                &key("shading"),
                ob.shading.as_deref(),
                &[("phong", Shading::Phong), ("gouraud", Shading::Gouraud), ("flat", Shading::Flat)],
            )?,
            cull: choice(
                &bad,
                &key("cull"),
                ob.cull.as_deref(),
                &[("none", Cull::None), ("back", Cull::Back), ("front", Cull::Front)],
            )?,
            two_sided: ob.two_sided.unwrap_or(false),
            gltf_maps: ob.gltf_maps.unwrap_or(false),
            casts_shadows: ob.casts_shadows.unwrap_or(true),
            vertex_colours: ob.vertex_colors.unwrap_or(false),
            mtl: ob.mtl.unwrap_or(true),
            filter: match ob.filter.as_deref() {
                None => None,
                Some(f) => Some(choice(
                    &bad,
                    &key("filter"),
                    Some(f),
                    &[("nearest", Filter::Nearest), ("bilinear", Filter::Bilinear), ("trilinear", Filter::Trilinear)],
                )?),
            },
        };
        let world = match ob.transform {
            None => DMat4::IDENTITY,
            Some(t) => transform(&bad, &key("transform"), t)?,
        };
        if ob.mesh.as_os_str().is_empty() {
            return Err(bad(&key("mesh"), "is empty: expected a mesh file's path".into()));
        }
        objects.push(ObjectDesc {
            mesh: base.join(&ob.mesh),
            diffuse_texture: ob.diffuse_texture.map(|t| base.join(t)),
            material,
            given: Given {
                diffuse: ob.diffuse.is_some(),
                specular: ob.specular.is_some(),
                ambient: ob.ambient.is_some(),
                emissive: ob.emissive.is_some(),
                shininess: ob.shininess.is_some(),
            },
            world,
            options,
            specular_texture: ob.specular_texture.map(|t| base.join(t)),
            emissive_texture: ob.emissive_texture.map(|t| base.join(t)),
            normal_texture: ob.normal_texture.map(|t| base.join(t)),
            opacity: ob.opacity.map(|a| fraction(&bad, &key("opacity"), a)).transpose()?,
            opacity_texture: ob.opacity_texture.map(|t| base.join(t)),
            part: ob.part,
            alpha_cutoff: ob.alpha_cutoff.map(|c| fraction(&bad, &key("alpha_cutoff"), c)).transpose()?,
        });
    }

    if table.light.is_empty() {
        return Err(Error::input(path, "no [[light]]: expected one or more"));
    }
    let mut lights = Vec::with_capacity(table.light.len());
    for (i, l) in table.light.into_iter().enumerate() {
        let key = |k: &str| format!("[[light]] #{} {k}", i + 1);
        let diffuse = colour(&bad, &key("diffuse"), l.diffuse, [1.0; 3])?;
        let specular = colour(&bad, &key("specular"), l.specular, [1.0; 3])?;
        let ambient = colour(&bad, &key("ambient"), l.ambient, [0.2; 3])?;
        let kind = l.kind.as_deref().unwrap_or("directional");
        let required = |name: &str, v: Option<[f64; 3]>| -> Result<DVec3> {
            let v = v.ok_or_else(|| bad(&key(name), format!("is missing: a {kind} light needs one")))?;
            let v = vector(&bad, &key(name), v)?;
            if v.abs().max_element() > 1e30 {
                return Err(bad(&key(name), format!("{v} is out of range: expected components within ±1e30")));
            }
            Ok(v)
        };
        let refuse = |name: &str, given: bool| -> Result<()> {
            if given {
                return Err(bad(&key(name), format!("is not used by a {kind} light: expected no `{name}`")));
            }
            Ok(())
        };
        // attenuation: 1 / (constant + linear·d + quadratic·d²), GL's defaults
        let attenuation = || -> Result<Vec3> {
            let term = |name: &str, v: Option<f64>, default: f64| -> Result<f32> {
                let v = number(&bad, &key(name), v.unwrap_or(default))?;
                if !(0.0..=MAX_MAGNITUDE).contains(&v) {
                    return Err(bad(&key(name), format!("{v} is out of range: expected 0 ..= {MAX_MAGNITUDE:e}")));
                }
                Ok(v as f32)
            };
            let a = Vec3::new(
                term("constant", l.constant, 1.0)?,
                term("linear", l.linear, 0.0)?,
                term("quadratic", l.quadratic, 0.0)?,
            );
            if a == Vec3::ZERO {
                return Err(bad(
                    &key("constant"),
                    "constant, linear and quadratic are all 0: expected one above 0".into(),
                ));
            }
            Ok(a)
        };
        let unattenuated = l.constant.is_none() && l.linear.is_none() && l.quadratic.is_none();
        let light = match kind {
            "directional" => {
                refuse("position", l.position.is_some())?;
                refuse("constant, linear, quadratic", !unattenuated)?;
                refuse("inner_deg, outer_deg", l.inner_deg.is_some() || l.outer_deg.is_some())?;
                let direction = required("direction", l.direction)?;
                Light::directional(direction.as_vec3(), diffuse, specular, ambient)
                    .ok_or_else(|| bad(&key("direction"), "is zero: expected the direction toward the light".into()))?
            }
            "point" => {
                refuse("direction", l.direction.is_some())?;
                refuse("inner_deg, outer_deg", l.inner_deg.is_some() || l.outer_deg.is_some())?;
                let position = required("position", l.position)?;
                Light::point(position.as_vec3(), attenuation()?, diffuse, specular, ambient)
            }
            "spot" => {
                let position = required("position", l.position)?;
                let direction = required("direction", l.direction)?;
                let outer = number(&bad, &key("outer_deg"), l.outer_deg.unwrap_or(30.0))?;
                let inner = number(&bad, &key("inner_deg"), l.inner_deg.unwrap_or(outer.min(25.0)))?;
                if !(outer > 0.0 && outer <= 90.0) {
                    return Err(bad(
                        &key("outer_deg"),
                        format!("{outer} is out of range: expected 0 < outer_deg <= 90"),
                    ));
                }
                if !(0.0..=outer).contains(&inner) {
                    return Err(bad(
                        &key("inner_deg"),
                        format!("{inner} is out of range: expected 0 <= inner_deg <= outer_deg"),
                    ));
                }
                Light::spot(
                    position.as_vec3(),
                    direction.as_vec3(),
                    inner as f32,
                    outer as f32,
                    attenuation()?,
                    diffuse,
                    specular,
                    ambient,
                )
                .ok_or_else(|| bad(&key("direction"), "is zero: expected the spot's axis".into()))?
            }
            other => {
                return Err(bad(
                    &key("kind"),
                    format!("unknown kind \"{other}\": expected \"directional\", \"point\" or \"spot\""),
                ))
            }
        };
        let shadow = shadow(&bad, &key, &l, lights.iter().filter(|l: &&Light| l.shadow.is_on()).count())?;
        lights.push(Light { shadow, ..light });
    }
    let ground = table.ground.map(|g| ground(&bad, g)).transpose()?;
    Ok(SceneDesc { output, camera, objects, lights, ground })
}

type Bad<'a> = dyn Fn(&str, String) -> Error + 'a;

/// The largest shadow map side the format allows (64 MiB of depth).
pub const MAX_SHADOW_RESOLUTION: u32 = 4096;

/// A light's `shadow`, `shadow_resolution` and `shadow_bias`; `before`:
/// how many earlier lights cast shadows.
fn shadow(bad: &Bad, key: &dyn Fn(&str) -> String, l: &LightTable, before: usize) -> Result<Shadow> {
    let mode = choice(
        bad,
        &key("shadow"),
        l.shadow.as_deref(),
        &[("none", ShadowMode::None), ("hard", ShadowMode::Hard), ("pcf", ShadowMode::Pcf)],
    )?;
    let mut s = Shadow::new(mode);
    if let Some(r) = l.shadow_resolution {
        if !(16..=MAX_SHADOW_RESOLUTION).contains(&r) {
            return Err(bad(
                &key("shadow_resolution"),
                format!("{r} is out of range: expected 16 ..= {MAX_SHADOW_RESOLUTION} texels"),
            ));
        }
        s.resolution = r;
    }
    if let Some(b) = l.shadow_bias {
        for v in b {
            let v = number(bad, &key("shadow_bias"), v)?;
            if !(0.0..=1000.0).contains(&v) {
                return Err(bad(
                    &key("shadow_bias"),
                    format!("{v} is out of range: expected [constant, slope] in texels, each 0 ..= 1000"),
                ));
            }
        }
        s.bias = [b[0] as f32, b[1] as f32];
    }
    if s.is_on() && before == MAX_SHADOWED_LIGHTS {
        return Err(bad(
            &key("shadow"),
            format!("a light beyond the first {MAX_SHADOWED_LIGHTS} that cast shadows: expected at most {MAX_SHADOWED_LIGHTS}"),
        ));
    }
    Ok(s)
}

/// The `[ground]` table.
fn ground(bad: &Bad, g: GroundTable) -> Result<Ground> {
    let d = Ground::default();
    let length = |name: &str, v: Option<f64>| -> Result<Option<f64>> {
        let Some(v) = v else { return Ok(None) };
        let v = number(bad, &format!("[ground] {name}"), v)?;
        if !(0.0..=MAX_MAGNITUDE).contains(&v) {
            return Err(bad(
                &format!("[ground] {name}"),
                format!("{v} is out of range: expected 0 ..= {MAX_MAGNITUDE:e}"),
            ));
        }
        Ok(Some(v))
    };
    let c = |name: &str, v: Option<[f64; 3]>, default: Vec3| {
        colour(bad, &format!("[ground] {name}"), v, default.as_dvec3().to_array())
    };
    let m = d.material;
    Ok(Ground {
        size: length("size", g.size)?,
        offset: length("offset", g.offset)?,
        up: match g.up {
            None => None,
            Some(v) => {
                let up = vector(bad, "[ground] up", v)?;
                if !(up.length() > 1e-12 && up.abs().max_element() <= MAX_MAGNITUDE) {
                    return Err(bad("[ground] up", format!("{up} is out of range: expected a direction, not 0")));
                }
                Some(up)
            }
        },
        material: Material {
            diffuse: c("diffuse", g.diffuse, m.diffuse)?,
            specular: c("specular", g.specular, m.specular)?,
            ambient: c("ambient", g.ambient, m.ambient)?,
            emissive: c("emissive", g.emissive, m.emissive)?,
            shininess: match g.shininess {
                Some(v) => shininess(bad, "[ground] shininess", v)?,
                None => m.shininess,
            },
            ..m
        },
    })
}

/// One of the names in `options` (the first is the default when missing).
fn choice<T: Copy>(bad: &Bad, key: &str, v: Option<&str>, options: &[(&str, T)]) -> Result<T> {
    let Some(v) = v else {
        return Ok(options[0].1);
    };
    match options.iter().find(|(name, _)| *name == v) {
        Some((_, t)) => Ok(*t),
        None => {
            let names: Vec<String> = options.iter().map(|(n, _)| format!("\"{n}\"")).collect();
            Err(bad(key, format!("unknown value \"{v}\": expected {}", names.join(", "))))
        }
    }
}

/// A finite number in 0 ..= 1 (an opacity, a cutoff).
fn fraction(bad: &Bad, key: &str, v: f64) -> Result<f32> {
    let v = number(bad, key, v)?;
    if !(0.0..=1.0).contains(&v) {
        return Err(bad(key, format!("{v} is out of range: expected 0 ..= 1")));
    }
    Ok(v as f32)
}

fn number(bad: &Bad, key: &str, v: f64) -> Result<f64> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(bad(key, format!("{v} is not a finite number")))
    }
}

fn vector(bad: &Bad, key: &str, v: [f64; 3]) -> Result<DVec3> {
    for x in v {
        number(bad, key, x)?;
    }
    Ok(DVec3::from_array(v))
}

/// The largest magnitude of a colour component or of `shininess`: far past
/// any real light or material, and small enough that no sum or product of
/// the model's terms can overflow f32 (so every colour computed is finite).
pub const MAX_MAGNITUDE: f64 = 1e6;

fn colour(bad: &Bad, key: &str, v: Option<[f64; 3]>, default: [f64; 3]) -> Result<Vec3> {
    let c = vector(bad, key, v.unwrap_or(default))?;
    if c.abs().max_element() > MAX_MAGNITUDE {
        return Err(bad(key, format!("{c} is out of range: expected components within ±{MAX_MAGNITUDE:e}")));
    }
    Ok(c.as_vec3())
}

/// sh: 0 (no falloff: pow(x, 0) = 1) up to [`MAX_MAGNITUDE`].
fn shininess(bad: &Bad, key: &str, v: f64) -> Result<f32> {
    let v = number(bad, key, v)?;
    if !(0.0..=MAX_MAGNITUDE).contains(&v) {
        return Err(bad(key, format!("{v} is out of range: expected 0 ..= {MAX_MAGNITUDE:e}")));
    }
    Ok(v as f32)
}

/// `worldMat` = T · Rz · Ry · Rx · S, or `matrix` as given (column-major).
fn transform(bad: &Bad, key: &str, t: TransformTable) -> Result<DMat4> {
    if let Some(m) = t.matrix {
        if t.translate.is_some() || t.rotate_deg.is_some() || t.scale.is_some() {
            return Err(bad(key, "has `matrix` and translate/rotate_deg/scale: expected one or the other".into()));
        }
        for x in m {
            number(bad, &format!("{key}.matrix"), x)?;
        }
        return Ok(DMat4::from_cols_array(&m));
    }
    let tr = vector(bad, &format!("{key}.translate"), t.translate.unwrap_or([0.0; 3]))?;
    let r = vector(bad, &format!("{key}.rotate_deg"), t.rotate_deg.unwrap_or([0.0; 3]))?;
    let s = vector(bad, &format!("{key}.scale"), t.scale.unwrap_or([1.0; 3]))?;
    Ok(DMat4::from_translation(tr)
        * DMat4::from_rotation_z(r.z.to_radians())
        * DMat4::from_rotation_y(r.y.to_radians())
        * DMat4::from_rotation_x(r.x.to_radians())
        * DMat4::from_scale(s))
}

#[cfg(test)]
mod tests {
    use super::*;

    const MINIMAL: &str = "[[object]]\nmesh = \"m.obj\"\n[[light]]\ndirection = [0, 0, 2]\n";

    #[test]
    fn defaults_are_the_formats() {
        let s = parse(MINIMAL, Path::new("dir/s.toml")).unwrap();
        assert_eq!(s.output.width, 1280);
        assert_eq!(s.objects[0].mesh, Path::new("dir/m.obj"));
        assert_eq!(s.objects[0].material, Material::default());
        assert_eq!(s.lights[0].direction, Vec3::Z);
        assert_eq!(s.camera.eye, DVec3::new(0.0, 0.0, 3.0));
    }

    #[test]
    fn errors_name_the_place() {
        let e = parse(&format!("{MINIMAL}[output]\nwidht = 3\n"), Path::new("s.toml")).unwrap_err().to_string();
        assert!(e.starts_with("s.toml:6: [output] widht: unknown field `widht`"), "{e}");
        let e = parse(&format!("{MINIMAL}[output]\nwidth = 0\n"), Path::new("s.toml")).unwrap_err().to_string();
        assert_eq!(e, "s.toml: [output] width: 0 is out of range: expected 1 ..= 16384");
        let e =
            parse(&format!("{MINIMAL}[camera]\nnear = 2.0\nfar = 1.0\n"), Path::new("s.toml")).unwrap_err().to_string();
        assert!(e.contains("expected 0 < near < far"), "{e}");
        let e = parse("[[light]]\ndirection = [0, 0, 1]\n", Path::new("s.toml")).unwrap_err().to_string();
        assert!(e.contains("no [[object]]"), "{e}");
        let e = parse(&MINIMAL.replace("[0, 0, 2]", "[0, 0, 0]"), Path::new("s.toml")).unwrap_err().to_string();
        assert!(e.contains("[[light]] #1 direction: is zero"), "{e}");
        let e = parse(&MINIMAL.replace("[0, 0, 2]", "[0, nan, 2]"), Path::new("s.toml")).unwrap_err().to_string();
        assert!(e.contains("not a finite number"), "{e}");
        let e = parse(&MINIMAL.replace("\"m.obj\"", "3"), Path::new("s.toml")).unwrap_err().to_string();
        assert!(e.starts_with("s.toml:2: [[object]] mesh: invalid type"), "{e}");
    }

    #[test]
    fn transform_order_is_t_rz_ry_rx_s() {
        let text = format!(
            "{MINIMAL}[object.transform]\ntranslate = [1, 0, 0]\nrotate_deg = [90, 0, 90]\nscale = [2, 2, 2]\n"
        );
        let text = text.replace("[[light]]\ndirection = [0, 0, 2]\n", "") + "[[light]]\ndirection = [0, 0, 2]\n";
        let s = parse(&text, Path::new("s.toml")).unwrap();
        // (0, 1, 0): scale → (0,2,0); Rx 90° → (0,0,2); Ry 0; Rz 90° → (0,0,2); T → (1,0,2)
        let p = s.objects[0].world.transform_point3(DVec3::Y);
        assert!((p - DVec3::new(1.0, 0.0, 2.0)).length() < 1e-12, "{p}");
        // (1, 0, 0): scale → (2,0,0); Rx leaves it; Rz 90° → (0,2,0); T → (1,2,0).
        // Rotating about z before x would give (1, 0, 2) instead.
        let q = s.objects[0].world.transform_point3(DVec3::X);
        assert!((q - DVec3::new(1.0, 2.0, 0.0)).length() < 1e-12, "{q}");
    }
}
