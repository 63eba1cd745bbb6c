//! A scene as a scene file (`docs/scene-format.md`) that reads back to the
//! same scene, so that `phong render` of it writes the same bytes: the
//! viewer's "Save scene".
//!
//! Every number is written as the exact decimal of the value the renderer
//! holds (an f32 as its f64, which reads back to the same f32), and where
//! reading applies a function (a light's direction is normalised, a spot's
//! angles become cosines) the value written is one that the function takes
//! to exactly what is held. Objects must come from mesh files the format
//! can name (OBJ, STL, PLY; one object per file) with their textures' files
//! known; anything else is refused with a message that says what.

use std::fmt::Write;

use glam::{DVec3, Vec3};

use super::ground::Ground;
use super::{Object, Scene};
use crate::lighting::{Light, LightKind, Material, ShadowMode, SpecularModel};
use crate::options::{ColourSpace, Cull, Filter, Shading, ToneMap};

/// The scene file of `scene` (file paths as the objects name them).
pub fn to_toml(scene: &Scene) -> Result<String, String> {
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
    let _ = writeln!(
        t,
        "\n[camera]\neye = {}\ntarget = {}\nup = {}\nfov_y_deg = {:?}\nnear = {:?}\nfar = {:?}",
        d3(c.eye),
        d3(c.target),
        d3(c.up),
        c.fov_y_deg,
        c.near,
        c.far
    );
    // (the ground, the last object where there is one, is its table)
    for (k, object) in scene.models().iter().enumerate() {
        write_object(&mut t, k, object, scene)?;
    }
    for light in &scene.lights {
        write_light(&mut t, light);
    }
    if let Some(g) = &scene.ground {
        write_ground(&mut t, g);
    }
    Ok(t)
}

fn write_object(t: &mut String, k: usize, ob: &Object, scene: &Scene) -> Result<(), String> {
    let mesh =
        ob.source.as_deref().ok_or_else(|| format!("object {k}: its mesh is not from a file: no file to name"))?;
    // (the demo's meshes are built in; a file opened in a browser is named
    // as it was given, to be put beside the scene file)
    if mesh.starts_with("demo: ") {
        return Err(format!("object {k}: its mesh ({mesh}) is not from a file: no file to name"));
    }
    let ext = std::path::Path::new(mesh).extension().and_then(|e| e.to_str()).unwrap_or("").to_ascii_lowercase();
    if !matches!(ext.as_str(), "obj" | "stl" | "ply") {
        return Err(format!(
            "object {k} ({mesh}): saving a scene takes OBJ, STL and PLY meshes (a glTF file's materials and parts are not written back yet)"
        ));
    }
    if scene.objects.iter().filter(|o| o.source.as_deref() == Some(mesh)).count() > 1 {
        return Err(format!("object {k} ({mesh}): the file is used by several objects (written back once each only)"));
    }
    if ob.maps.specular.is_some() || ob.maps.emissive.is_some() || ob.maps.normal.is_some() {
        return Err(format!("object {k} ({mesh}): texture maps are not written back yet"));
    }
    let _ = writeln!(t, "\n[[object]]\nmesh = {}", string(&absolute(mesh)));
    match (&ob.texture, &ob.texture_source) {
        (Some(_), Some(path)) => {
            let _ = writeln!(t, "diffuse_texture = {}", string(&absolute(path)));
        }
        (Some(_), None) => return Err(format!("object {k} ({mesh}): its texture's file is not known")),
        (None, _) => {}
    }
    let m = &ob.material;
    write_material(t, m);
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
    std::path::absolute(path).map(|p| p.display().to_string()).unwrap_or_else(|_| path.to_string())
}

fn string(s: &str) -> String {
    // a TOML basic string: quotes and backslashes escaped
    format!("\"{}\"", s.replace('\\', "\\\\").replace('"', "\\\""))
}
