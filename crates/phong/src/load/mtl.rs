//! Wavefront MTL, an OBJ's material library: the Phong model as a file.
//!
//! `Ka`, `Kd`, `Ks`, `Ke` and `Ns` are the chapter's m_a, m_d, m_s, m_e and
//! sh; `illum 0` and `illum 1` are lighting without the specular term
//! (m_s = 0); `map_Kd` is `s_tex0` (multiplied by `Kd`, as three.js's
//! MTLLoader and f3d draw it), `map_Ks` the specular map, `map_Ke` the
//! emissive map, `norm`, `map_Bump` and `bump` the normal map; `d` (or
//! `Tr` = 1 − d) and `map_d` the opacity, as glTF's alpha.
//!
//! Read here, not by tobj: its MTL reader panics on a colour of fewer than
//! three numbers (`Kd 0.5`, which the format allows: g = b = r) and names no
//! line in its errors. Statements this reader does not use (`Ni`, `Tf`,
//! `sharpness`, `map_Ka`, `disp`, `refl`, the PBR extension's `Pr`, `Pm`
//! …) are skipped, as every MTL reader skips them; a malformed one that it
//! uses is an error naming the file and line.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use glam::Vec3;

use super::obj::ObjFile;
use super::{Files, Part};
use crate::error::{Error, Result};
use crate::limits::Limits;
use crate::texture::Texture;

/// The most materials one OBJ file may draw with (each is a draw call).
pub const MAX_MATERIALS: usize = 4096;

/// The largest colour component or shininess a file may give (the scene
/// format's bound: every term stays finite).
const MAX_MAGNITUDE: f32 = 1e6;

/// One `newmtl` as the file gives it, its texture names not yet resolved.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MtlDesc {
    /// Its name, as `usemtl` names it.
    pub name: String,
    /// `Kd`: m_d.
    pub diffuse: Option<Vec3>,
    /// `Ks`: m_s.
    pub specular: Option<Vec3>,
    /// `Ka`: m_a.
    pub ambient: Option<Vec3>,
    /// `Ke`: m_e.
    pub emissive: Option<Vec3>,
    /// `Ns`: sh.
    pub shininess: Option<f32>,
    /// `illum`: 0 and 1 drop the specular term.
    pub illum: Option<u32>,
    /// `d`, or 1 − `Tr`: the opacity, 1 opaque.
    pub opacity: Option<f32>,
    /// `map_Kd`.
    pub diffuse_map: Option<MapName>,
    /// `map_Ks`.
    pub specular_map: Option<MapName>,
    /// `map_Ke`.
    pub emissive_map: Option<MapName>,
    /// `norm`, `map_Bump` or `bump`.
    pub normal_map: Option<MapName>,
    /// `map_d`.
    pub opacity_map: Option<MapName>,
}

impl MtlDesc {
    /// Whether the specular term is dropped (`illum 0` or `illum 1`).
    pub fn no_specular(&self) -> bool {
        matches!(self.illum, Some(0 | 1))
    }
}

/// An MTL material with its texture files loaded: what a part of an OBJ
/// file is drawn with, unless the scene says otherwise key by key.
#[derive(Clone, Debug, Default)]
pub struct MtlMaterial {
    /// The values as the file gives them.
    pub desc: MtlDesc,
    /// `map_Kd` as stored: m_d where the scene gives `diffuse` itself.
    pub diffuse_map: Option<Arc<Texture>>,
    /// `map_Kd` × `Kd`: m_d from the file's own colour and map.
    pub diffuse_map_kd: Option<Arc<Texture>>,
    /// `map_Ks`.
    pub specular_map: Option<Arc<Texture>>,
    /// `map_Ke`.
    pub emissive_map: Option<Arc<Texture>>,
    /// `norm` / `map_Bump` / `bump`.
    pub normal_map: Option<Arc<Texture>>,
    /// `map_d`'s alpha (or, for an image without alpha, its grey level).
    pub opacity_map: Option<Arc<Texture>>,
}

impl MtlMaterial {
    /// Its opacity, where it is not opaque: `d` (or 1 − `Tr`) × `map_d`.
    pub fn opacity(&self) -> Option<Arc<crate::texture::Opacity>> {
        let factor = self.desc.opacity.unwrap_or(1.0);
        (factor < 1.0 || self.opacity_map.is_some())
            .then(|| Arc::new(crate::texture::Opacity { factor, alpha: self.opacity_map.clone() }))
    }
}

/// The parts of an OBJ file: one per material its `usemtl` lines name
/// (in the order of first use; triangles before any `usemtl` first), each
/// with its material from the libraries that `mtllib` names. A library or
/// texture that cannot be found is a note (the part keeps the default
/// material or goes without the map), as three.js and f3d warn; a library
/// that is there but malformed is an error.
pub fn parts(
    path: &Path,
    obj: ObjFile,
    files: &dyn Files,
    limits: &Limits,
    notes: &mut Vec<String>,
) -> Result<Vec<Part>> {
    let mut library: HashMap<String, Arc<MtlMaterial>> = HashMap::new();
    let mut textures: HashMap<(PathBuf, [u32; 3]), Arc<Texture>> = HashMap::new();
    let base = path.parent().unwrap_or(Path::new(""));
    for (name, line) in &obj.libraries {
        let Some(mtl) = find_library(base, name, files) else {
            notes.push(format!(
                "{}:{line}: material library {name} not found: its materials are drawn with the defaults",
                path.display()
            ));
            continue;
        };
        let bytes = files.read(&mtl, limits, "material library")?;
        for desc in parse(&mtl, &bytes)? {
            if library.contains_key(&desc.name) {
                continue; // the first definition is used, as tobj does
            }
            let material = load_maps(&mtl, desc, files, limits, &mut textures, notes)?;
            library.insert(material.desc.name.clone(), Arc::new(material));
        }
    }
    if obj.triangle_material.is_empty() {
        return Ok(vec![Part::plain(obj.mesh)]);
    }
    // one part per material the faces use, in the order of first use; the
    // faces before any `usemtl`, and those whose material no library
    // defines, are one part with the defaults
    let mut groups: Vec<Option<Arc<MtlMaterial>>> = Vec::new();
    let mut key: HashMap<Option<u32>, u32> = HashMap::new();
    let mut undefined: Vec<&str> = Vec::new();
    let mut group_of = Vec::with_capacity(obj.triangle_material.len());
    for &m in &obj.triangle_material {
        let g = match key.get(&m) {
            Some(&g) => g,
            None => {
                let name = m.map(|k| obj.materials[k as usize].as_str());
                let mtl = name.and_then(|n| library.get(n).cloned());
                if let (Some(n), None) = (name, &mtl) {
                    undefined.push(n);
                }
                let same = groups.iter().position(|g| match (g, &mtl) {
                    (Some(a), Some(b)) => Arc::ptr_eq(a, b),
                    (None, None) => true,
                    _ => false,
                });
                let g = match same {
                    Some(g) => g as u32,
                    None => {
                        if groups.len() >= MAX_MATERIALS {
                            return Err(Error::input(
                                path,
                                format!("more than {MAX_MATERIALS} materials used: expected at most {MAX_MATERIALS}"),
                            ));
                        }
                        groups.push(mtl);
                        groups.len() as u32 - 1
                    }
                };
                key.insert(m, g);
                g
            }
        };
        group_of.push(g);
    }
    if !undefined.is_empty() {
        let shown: Vec<&str> = undefined.iter().take(3).copied().collect();
        let more = if undefined.len() > 3 { format!(" and {} more", undefined.len() - 3) } else { String::new() };
        let s = if undefined.len() == 1 { "" } else { "s" };
        notes.push(format!(
            "{}: material{s} {}{more} not in its material libraries: drawn with the defaults",
            path.display(),
            shown.join(", ")
        ));
    }
    let meshes = super::obj::split(&obj.mesh, &group_of, groups.len());
    let parts: Vec<Part> = meshes
        .into_iter()
        .zip(groups)
        .map(|(mesh, mtl)| Part { name: mtl.as_ref().map(|m| m.desc.name.clone()), mtl, ..Part::plain(mesh) })
        .collect();
    Ok(parts)
}

/// The library file `name` names, beside the OBJ file; `mtllib a.mtl
/// b.mtl` names two where no file has the whole name.
fn find_library(base: &Path, name: &str, files: &dyn Files) -> Option<PathBuf> {
    let exists = |p: &Path| files.len(p).is_some();
    find(base, name, exists).or_else(|| {
        // (several names: the first found; the rest are read as notes say)
        name.split_whitespace().map(|n| base.join(n)).find(|p| exists(p))
    })
}

/// A material's texture files loaded (each file once per OBJ file, for
/// each factor it is multiplied by).
fn load_maps(
    mtl: &Path,
    desc: MtlDesc,
    files: &dyn Files,
    limits: &Limits,
    textures: &mut HashMap<(PathBuf, [u32; 3]), Arc<Texture>>,
    notes: &mut Vec<String>,
) -> Result<MtlMaterial> {
    let mut load = |map: &Option<MapName>, factor: Option<Vec3>, alpha: bool| -> Result<Option<Arc<Texture>>> {
        let Some(map) = map else { return Ok(None) };
        let base = mtl.parent().unwrap_or(Path::new(""));
        let Some(file) = find(base, &map.file, |p| files.len(p).is_some()) else {
            notes.push(format!(
                "{}:{}: texture {} not found: material {} is drawn without it",
                mtl.display(),
                map.line,
                map.file,
                desc.name
            ));
            return Ok(None);
        };
        for option in &map.unapplied {
            notes.push(format!("{}:{}: texture option `{option}` is not applied", mtl.display(), map.line));
        }
        // (NaN bits: the alpha's key, which no factor has)
        let key_factor = if alpha { [u32::MAX; 3] } else { factor.unwrap_or(Vec3::ONE).to_array().map(f32::to_bits) };
        let key = (file.clone(), key_factor);
        if let Some(t) = textures.get(&key) {
            return Ok(Some(t.clone()));
        }
        let texture = if alpha {
            super::image::load_opacity(&file, files, limits)?
        } else {
            let mut rgba = super::image::load_rgba(&file, files, limits)?;
            super::image::multiply(&mut rgba, factor.unwrap_or(Vec3::ONE));
            Texture::from_rgba8_top_down(rgba.width(), rgba.height(), rgba.as_raw())
                .ok_or_else(|| Error::input(&file, "the texture has no pixels"))?
        };
        let texture = Arc::new(texture);
        textures.insert(key, texture.clone());
        Ok(Some(texture))
    };
    let diffuse_map = load(&desc.diffuse_map, None, false)?;
    let diffuse_map_kd = match desc.diffuse {
        Some(kd) if diffuse_map.is_some() && kd != Vec3::ONE => load(&desc.diffuse_map, Some(kd), false)?,
        _ => diffuse_map.clone(),
    };
    Ok(MtlMaterial {
        diffuse_map,
        diffuse_map_kd,
        specular_map: load(&desc.specular_map, None, false)?,
        emissive_map: load(&desc.emissive_map, None, false)?,
        normal_map: load(&desc.normal_map, None, false)?,
        opacity_map: load(&desc.opacity_map, None, true)?,
        desc,
    })
}

/// A texture statement's file name, with its line for messages and the
/// options it gives that phong does not apply.
#[derive(Clone, Debug, PartialEq)]
pub struct MapName {
    /// The file name, as written (options removed).
    pub file: String,
    /// Its line in the MTL file.
    pub line: usize,
    /// Options such as `-o` or `-s` that change how the map is read, which
    /// phong does not apply (said in a note).
    pub unapplied: Vec<String>,
}

/// The materials of an MTL file's `bytes`, in the file's order.
pub fn parse(path: &Path, bytes: &[u8]) -> Result<Vec<MtlDesc>> {
    let mut materials: Vec<MtlDesc> = Vec::new();
    for (i, raw) in bytes.split(|&b| b == b'\n').enumerate() {
        let line = i + 1;
        let bad = |msg: String| Error::at_line(path, line, msg);
        // Latin-1 where it is not UTF-8 (older exporters' names)
        let text = match std::str::from_utf8(raw) {
            Ok(t) => std::borrow::Cow::Borrowed(t),
            Err(_) => std::borrow::Cow::Owned(raw.iter().map(|&b| b as char).collect::<String>()),
        };
        let statement = text.split('#').next().unwrap_or("").trim();
        let mut words = statement.split_whitespace();
        let Some(key) = words.next() else { continue };
        let rest = statement[key.len()..].trim();
        if key == "newmtl" {
            if rest.is_empty() {
                return Err(bad("`newmtl` without a name: expected `newmtl NAME`".into()));
            }
            materials.push(MtlDesc { name: rest.to_string(), ..MtlDesc::default() });
            continue;
        }
        let used = matches!(
            key,
            "Ka" | "Kd"
                | "Ks"
                | "Ke"
                | "Ns"
                | "illum"
                | "d"
                | "Tr"
                | "map_Kd"
                | "map_Ks"
                | "map_Ke"
                | "map_Bump"
                | "map_bump"
                | "bump"
                | "norm"
                | "map_d"
        );
        if !used {
            continue;
        }
        let Some(m) = materials.last_mut() else {
            return Err(bad(format!("`{key}` before any `newmtl`: expected `newmtl NAME` first")));
        };
        match key {
            "Ka" | "Kd" | "Ks" | "Ke" => {
                let Some(c) = colour(rest).map_err(|e| bad(format!("malformed `{key}`: {e}")))? else {
                    continue; // `spectral` and `xyz` colours: not read
                };
                let slot = match key {
                    "Ka" => &mut m.ambient,
                    "Kd" => &mut m.diffuse,
                    "Ks" => &mut m.specular,
                    _ => &mut m.emissive,
                };
                *slot = Some(c);
            }
            "Ns" => {
                let v = number(rest).map_err(|e| bad(format!("malformed `Ns`: {e}")))?;
                if !(0.0..=MAX_MAGNITUDE).contains(&v) {
                    return Err(bad(format!("`Ns {v}` is out of range: expected 0 ..= {MAX_MAGNITUDE:e}")));
                }
                m.shininess = Some(v);
            }
            "illum" => {
                let v: u32 = rest
                    .parse()
                    .ok()
                    .filter(|&v| v <= 10)
                    .ok_or_else(|| bad(format!("malformed `illum {rest}`: expected a whole number 0 ..= 10")))?;
                m.illum = Some(v);
            }
            "d" | "Tr" => {
                // `d -halo 0.5`: the halo form, read as the plain one
                let value = rest.strip_prefix("-halo").map(str::trim).unwrap_or(rest);
                let v = number(value).map_err(|e| bad(format!("malformed `{key}`: {e}")))?;
                if !(0.0..=1.0).contains(&v) {
                    return Err(bad(format!("`{key} {v}` is out of range: expected 0 ..= 1")));
                }
                m.opacity = Some(if key == "d" { v } else { 1.0 - v });
            }
            _ => {
                let map = map_name(rest, line).map_err(|e| bad(format!("malformed `{key}`: {e}")))?;
                let slot = match key {
                    "map_Kd" => &mut m.diffuse_map,
                    "map_Ks" => &mut m.specular_map,
                    "map_Ke" => &mut m.emissive_map,
                    "map_d" => &mut m.opacity_map,
                    // `norm` is the normal map; `bump` (as Blender and
                    // others write normal maps) only where `norm` is not given
                    "norm" => {
                        m.normal_map = Some(map);
                        continue;
                    }
                    _ if m.normal_map.is_some() => continue,
                    _ => &mut m.normal_map,
                };
                *slot = Some(map);
            }
        }
    }
    Ok(materials)
}

/// A number, finite.
fn number(s: &str) -> std::result::Result<f32, String> {
    let mut words = s.split_whitespace();
    let (Some(w), None) = (words.next(), words.next()) else {
        return Err(format!("`{s}`: expected one number"));
    };
    match w.parse::<f32>() {
        Ok(v) if v.is_finite() => Ok(v),
        _ => Err(format!("`{w}` is not a finite number")),
    }
}

/// `r [g b]` (g = b = r where only r is given); `None` for the `spectral`
/// and `xyz` forms, which phong does not read.
fn colour(s: &str) -> std::result::Result<Option<Vec3>, String> {
    let words: Vec<&str> = s.split_whitespace().collect();
    if matches!(words.first(), Some(&"spectral" | &"xyz")) {
        return Ok(None);
    }
    let values: Vec<f32> = words
        .iter()
        .map(|w| w.parse::<f32>().ok().filter(|v| v.is_finite() && v.abs() <= MAX_MAGNITUDE))
        .collect::<Option<_>>()
        .ok_or_else(|| format!("`{s}`: expected 1 or 3 numbers within ±{MAX_MAGNITUDE:e}"))?;
    match values[..] {
        [r] => Ok(Some(Vec3::splat(r))),
        [r, g, b] => Ok(Some(Vec3::new(r, g, b))),
        _ => Err(format!("`{s}`: expected 1 or 3 numbers")),
    }
}

/// A texture statement's options and file name: `[-opt args…]… file`.
fn map_name(s: &str, line: usize) -> std::result::Result<MapName, String> {
    let words: Vec<&str> = s.split_whitespace().collect();
    let mut i = 0;
    let mut unapplied = Vec::new();
    while i < words.len() && words[i].starts_with('-') && words[i].len() > 1 {
        let option = words[i];
        // how many arguments each option takes (-o, -s, -t: 1 to 3 numbers)
        let (min, max) = match option {
            "-blendu" | "-blendv" | "-cc" | "-clamp" | "-boost" | "-texres" | "-bm" | "-imfchan" | "-type" => (1, 1),
            "-mm" => (2, 2),
            "-o" | "-s" | "-t" => (1, 3),
            _ => return Err(format!("unknown option `{option}`: expected -blendu, -blendv, -bm, -boost, -cc, -clamp, -imfchan, -mm, -o, -s, -t, -texres or -type")),
        };
        let mut n = 0;
        while n < max && i + 1 + n < words.len() {
            let w = words[i + 1 + n];
            if n >= min && w.parse::<f32>().is_err() {
                break;
            }
            n += 1;
        }
        if n < min {
            return Err(format!("`{option}` without its value"));
        }
        let args = &words[i + 1..i + 1 + n];
        // options that change which texels are read, where not the default
        let default = match option {
            "-o" | "-t" => args.iter().all(|a| a.parse::<f32>() == Ok(0.0)),
            "-s" => args.iter().all(|a| a.parse::<f32>() == Ok(1.0)),
            "-clamp" => args == ["off"],
            "-mm" => args == ["0", "1"],
            _ => true,
        };
        if !default {
            unapplied.push(format!("{option} {}", args.join(" ")));
        }
        i += 1 + n;
    }
    if i >= words.len() {
        return Err("no file name: expected the texture's file".into());
    }
    Ok(MapName { file: words[i..].join(" "), line, unapplied })
}

/// Where a file that an OBJ or MTL file names is: in its folder `base` as
/// written, with Windows' `\` read as `/`, or by its file name alone (an
/// exporter's absolute path from another machine); `None` if not found.
pub fn find(base: &Path, name: &str, exists: impl Fn(&Path) -> bool) -> Option<PathBuf> {
    let slashed = name.replace('\\', "/");
    let file_name = Path::new(&slashed).file_name().map(PathBuf::from);
    [Some(base.join(name)), Some(base.join(&slashed)), file_name.map(|f| base.join(f))]
        .into_iter()
        .flatten()
        .find(|p| exists(p))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn one(text: &str) -> MtlDesc {
        parse(Path::new("m.mtl"), text.as_bytes()).unwrap().remove(0)
    }

    #[test]
    fn reads_the_phong_terms() {
        let m = one("newmtl red\nKa 0.1 0.2 0.3\nKd 0.5\nKs 1 1 1 # shiny\nKe 0 0 0.25\nNs 96\nillum 2\nTr 0.25\n");
        assert_eq!(m.name, "red");
        assert_eq!(m.ambient, Some(Vec3::new(0.1, 0.2, 0.3)));
        assert_eq!(m.diffuse, Some(Vec3::splat(0.5)));
        assert_eq!(m.specular, Some(Vec3::ONE));
        assert_eq!(m.emissive, Some(Vec3::new(0.0, 0.0, 0.25)));
        assert_eq!(m.shininess, Some(96.0));
        assert_eq!(m.opacity, Some(0.75));
        assert!(!m.no_specular());
        assert!(one("newmtl a\nillum 1").no_specular());
    }

    #[test]
    fn texture_options_are_skipped() {
        let m = one("newmtl t\nmap_Kd -s 2 2 1 -blendu off my texture.png\nmap_Bump -bm 0.5 n.png\nbump h.png\n");
        let d = m.diffuse_map.unwrap();
        assert_eq!(d.file, "my texture.png");
        assert_eq!(d.unapplied, vec!["-s 2 2 1".to_string()]);
        assert_eq!(m.normal_map.unwrap().file, "n.png");
        let m = one("newmtl t\nnorm n.png\nmap_Bump h.png\n");
        assert_eq!(m.normal_map.unwrap().file, "n.png");
    }

    #[test]
    fn malformed_lines_name_their_line() {
        for (text, want) in [
            ("newmtl a\nKd 0.5 0.5\n", "m.mtl:2: malformed `Kd`"),
            ("newmtl a\n\nNs inf\n", "m.mtl:3: malformed `Ns`"),
            ("Kd 1 1 1\n", "m.mtl:1: `Kd` before any `newmtl`"),
            ("newmtl a\nd 2\n", "m.mtl:2: `d 2` is out of range"),
            ("newmtl a\nmap_Kd -s 1\n", "m.mtl:2: malformed `map_Kd`: no file name"),
            ("newmtl a\nillum x\n", "m.mtl:2: malformed `illum x`"),
            ("newmtl\n", "m.mtl:1: `newmtl` without a name"),
        ] {
            let e = parse(Path::new("m.mtl"), text.as_bytes()).unwrap_err().to_string();
            assert!(e.starts_with(want), "{text:?}: {e}");
        }
    }

    #[test]
    fn a_texture_from_another_machine_is_found_by_its_name() {
        let here = |p: &Path| p == Path::new("models/wood.png");
        assert_eq!(find(Path::new("models"), "C:\\Users\\me\\wood.png", here), Some("models/wood.png".into()));
        assert_eq!(find(Path::new("models"), "wood.png", here), Some("models/wood.png".into()));
        assert_eq!(find(Path::new("models"), "stone.png", here), None);
    }
}
