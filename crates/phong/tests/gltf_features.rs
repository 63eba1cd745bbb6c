//! glTF beyond plain triangles, on small files written here: sparse
//! accessors, morph targets' default weights, skins in their static pose,
//! KHR_texture_transform, KHR_materials_emissive_strength, COLOR_0 and
//! the alpha modes. Each is compared with what the specification says the
//! vertices (or the pixels) are.

use std::path::{Path, PathBuf};

use base64::Engine;
use glam::{Vec2, Vec3};
use phong::load;

/// A glTF file under construction: one buffer (a data URI), a view per
/// accessor.
#[derive(Default)]
struct Gltf {
    bin: Vec<u8>,
    views: Vec<String>,
    accessors: Vec<String>,
}

const FLOAT: u32 = 5126;
const UBYTE: u32 = 5121;
const USHORT: u32 = 5123;
const UINT: u32 = 5125;

impl Gltf {
    /// A buffer view over `bytes` (4-byte aligned).
    fn view(&mut self, bytes: &[u8]) -> usize {
        while !self.bin.len().is_multiple_of(4) {
            self.bin.push(0);
        }
        self.views.push(format!(r#"{{"buffer":0,"byteOffset":{},"byteLength":{}}}"#, self.bin.len(), bytes.len()));
        self.bin.extend_from_slice(bytes);
        self.views.len() - 1
    }

    /// An accessor; `view` None for a sparse one without a base; `more`
    /// more JSON members (with a leading comma).
    fn accessor(&mut self, view: Option<usize>, component: u32, count: usize, ty: &str, more: &str) -> usize {
        let view = view.map(|v| format!(r#""bufferView":{v},"#)).unwrap_or_default();
        self.accessors.push(format!(r#"{{{view}"componentType":{component},"count":{count},"type":"{ty}"{more}}}"#));
        self.accessors.len() - 1
    }

    fn floats(&mut self, values: &[f32], ty: &str, more: &str) -> usize {
        let per = match ty {
            "SCALAR" => 1,
            "VEC2" => 2,
            "VEC3" => 3,
            "VEC4" => 4,
            "MAT4" => 16,
            _ => unreachable!(),
        };
        let bytes: Vec<u8> = values.iter().flat_map(|v| v.to_le_bytes()).collect();
        let v = self.view(&bytes);
        self.accessor(Some(v), FLOAT, values.len() / per, ty, more)
    }

    fn positions(&mut self, p: &[Vec3]) -> usize {
        let (lo, hi) = p.iter().fold((Vec3::INFINITY, Vec3::NEG_INFINITY), |(a, b), &v| (a.min(v), b.max(v)));
        let flat: Vec<f32> = p.iter().flat_map(|v| v.to_array()).collect();
        let more = format!(r#","min":[{},{},{}],"max":[{},{},{}]"#, lo.x, lo.y, lo.z, hi.x, hi.y, hi.z);
        self.floats(&flat, "VEC3", &more)
    }

    fn indices(&mut self, t: &[[u32; 3]]) -> usize {
        let bytes: Vec<u8> = t.iter().flatten().flat_map(|i| i.to_le_bytes()).collect();
        let v = self.view(&bytes);
        self.accessor(Some(v), UINT, t.len() * 3, "SCALAR", "")
    }

    /// The file: `rest` gives meshes, nodes and the like (with a leading
    /// comma), the scene's roots `roots`.
    fn write(&self, path: &Path, roots: &str, rest: &str) {
        let uri = base64::engine::general_purpose::STANDARD.encode(&self.bin);
        let json = format!(
            r#"{{"asset":{{"version":"2.0"}},"scene":0,"scenes":[{{"nodes":{roots}}}],
"buffers":[{{"uri":"data:application/octet-stream;base64,{uri}","byteLength":{}}}],
"bufferViews":[{}],"accessors":[{}]{rest}}}"#,
            self.bin.len(),
            self.views.join(","),
            self.accessors.join(",")
        );
        std::fs::write(path, json).unwrap();
    }
}

fn dir(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join("gltf-features").join(name);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A 3 × 2 grid of vertices in z = 0, two quads.
fn grid() -> (Vec<Vec3>, Vec<[u32; 3]>) {
    let p = (0..6).map(|i| Vec3::new((i % 3) as f32, (i / 3) as f32, 0.0)).collect();
    (p, vec![[0, 1, 4], [0, 4, 3], [1, 2, 5], [1, 5, 4]])
}

fn loaded(path: &Path) -> phong::Mesh {
    let file = load::mesh(path).unwrap_or_else(|e| panic!("{e}"));
    std::sync::Arc::unwrap_or_clone(file.parts[0].mesh.clone())
}

fn close(a: &[Vec3], b: &[Vec3]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| (*x - *y).abs().max_element() < 1e-5)
}

/// A sparse accessor's indices (`component`) and values, as the JSON
/// member `,"sparse":{…}`.
fn sparse(g: &mut Gltf, indices: &[u32], component: u32, values: &[f32]) -> String {
    let ib: Vec<u8> = match component {
        UBYTE => indices.iter().map(|&i| i as u8).collect(),
        USHORT => indices.iter().flat_map(|&i| (i as u16).to_le_bytes()).collect(),
        _ => indices.iter().flat_map(|i| i.to_le_bytes()).collect(),
    };
    let vb: Vec<u8> = values.iter().flat_map(|v| v.to_le_bytes()).collect();
    let (iv, vv) = (g.view(&ib), g.view(&vb));
    format!(
        r#","sparse":{{"count":{},"indices":{{"bufferView":{iv},"componentType":{component}}},"values":{{"bufferView":{vv}}}}}"#,
        indices.len()
    )
}

#[test]
fn sparse_accessors_replace_the_elements_they_name() {
    let d = dir("sparse");
    let (p, t) = grid();
    for component in [UBYTE, USHORT, UINT] {
        let mut g = Gltf::default();
        // vertices 1 and 5 lifted to z = 1 and 2
        let flat: Vec<f32> = p.iter().flat_map(|v| v.to_array()).collect();
        let base = g.view(&flat.iter().flat_map(|v| v.to_le_bytes()).collect::<Vec<u8>>());
        let s = sparse(&mut g, &[1, 5], component, &[1.0, 0.0, 1.0, 2.0, 1.0, 2.0]);
        let pos = g.accessor(Some(base), FLOAT, 6, "VEC3", &format!(r#","min":[0,0,0],"max":[2,1,2]{s}"#));
        let ind = g.indices(&t);
        let path = d.join(format!("sparse-{component}.gltf"));
        let mesh = format!(
            r#","meshes":[{{"primitives":[{{"attributes":{{"POSITION":{pos}}},"indices":{ind}}}]}}],"nodes":[{{"mesh":0}}]"#
        );
        g.write(&path, "[0]", &mesh);
        let mut want = p.clone();
        want[1].z = 1.0;
        want[5] = Vec3::new(2.0, 1.0, 2.0);
        let got = loaded(&path).positions;
        assert!(close(&got, &want), "{component}: {got:?}");
    }
    // indices out of order, or past the count: refused, named
    for (name, indices) in [("order", [5u32, 1]), ("range", [1, 6])] {
        let mut g = Gltf::default();
        let flat: Vec<f32> = p.iter().flat_map(|v| v.to_array()).collect();
        let base = g.view(&flat.iter().flat_map(|v| v.to_le_bytes()).collect::<Vec<u8>>());
        let s = sparse(&mut g, &indices, USHORT, &[0.0; 6]);
        let pos = g.accessor(Some(base), FLOAT, 6, "VEC3", &format!(r#","min":[0,0,0],"max":[2,1,0]{s}"#));
        let ind = g.indices(&t);
        let path = d.join(format!("bad-{name}.gltf"));
        let mesh = format!(
            r#","meshes":[{{"primitives":[{{"attributes":{{"POSITION":{pos}}},"indices":{ind}}}]}}],"nodes":[{{"mesh":0}}]"#
        );
        g.write(&path, "[0]", &mesh);
        let e = load::mesh(&path).expect_err("refused").to_string();
        assert!(e.contains("accessor 0: sparse: index 1") && e.contains("rising"), "{e}");
    }
}

#[test]
fn morph_targets_are_blended_by_the_default_weights_node_first() {
    let d = dir("morph");
    let (p, t) = grid();
    for (node_weights, mesh_weights, want_z) in
        [("", "[0.5, 2.0]", 0.5 + 2.0 * 0.25), (r#","weights":[1.0, 0.0]"#, "[0.5, 2.0]", 1.0)]
    {
        let mut g = Gltf::default();
        let pos = g.positions(&p);
        let ind = g.indices(&t);
        // target 0 lifts vertex 4 by 1 (a plain array), target 1 by 0.25
        // (a sparse accessor without a base: zeros elsewhere)
        let mut lift = vec![0.0f32; 18];
        lift[4 * 3 + 2] = 1.0;
        let t0 = g.floats(&lift, "VEC3", "");
        let s = sparse(&mut g, &[4], UBYTE, &[0.0, 0.0, 0.25]);
        let t1 = g.accessor(None, FLOAT, 6, "VEC3", &s);
        let mesh = format!(
            r#","meshes":[{{"primitives":[{{"attributes":{{"POSITION":{pos}}},"indices":{ind},
"targets":[{{"POSITION":{t0}}},{{"POSITION":{t1}}}]}}],"weights":{mesh_weights}}}],"nodes":[{{"mesh":0{node_weights}}}]"#
        );
        let path = d.join("morph.gltf");
        g.write(&path, "[0]", &mesh);
        let mut want = p.clone();
        want[4].z = want_z;
        let got = loaded(&path).positions;
        assert!(close(&got, &want), "node weights `{node_weights}`: {got:?}");
    }
}

#[test]
fn a_skinned_mesh_is_drawn_where_its_joints_put_it() {
    let d = dir("skin");
    let (p, t) = grid();
    let mut g = Gltf::default();
    let pos = g.positions(&p);
    let ind = g.indices(&t);
    // column 0 on joint 0, column 2 on joint 1, column 1 half and half
    let joints: Vec<u8> = (0..6).flat_map(|i| if i % 3 == 2 { [1, 0, 0, 0] } else { [0, 1, 0, 0] }).collect();
    let jv = g.view(&joints);
    let ja = g.accessor(Some(jv), UBYTE, 6, "VEC4", "");
    let w: Vec<f32> = (0..6)
        .flat_map(|i| match i % 3 {
            1 => [0.5, 0.5, 0.0, 0.0],
            _ => [1.0, 0.0, 0.0, 0.0],
        })
        .collect();
    let wa = g.floats(&w, "VEC4", "");
    // joint 1 sits at x = 2 (its inverse bind matrix undoes that) and is
    // turned a quarter about z; joint 0 is raised by 3 in z
    let mut ibm = Vec::new();
    ibm.extend_from_slice(&glam::Mat4::IDENTITY.to_cols_array());
    ibm.extend_from_slice(&glam::Mat4::from_translation(Vec3::new(-2.0, 0.0, 0.0)).to_cols_array());
    let ia = g.floats(&ibm, "MAT4", "");
    let rest = format!(
        r#","meshes":[{{"primitives":[{{"attributes":{{"POSITION":{pos},"JOINTS_0":{ja},"WEIGHTS_0":{wa}}},"indices":{ind}}}]}}],
"skins":[{{"joints":[1,2],"inverseBindMatrices":{ia}}}],
"nodes":[{{"mesh":0,"skin":0,"translation":[100,100,100]}},{{"translation":[0,0,3],"children":[2]}},
{{"translation":[2,0,-3],"rotation":[0,0,0.70710678,0.70710678]}}]"#
    );
    let path = d.join("skin.gltf");
    g.write(&path, "[0, 1]", &rest);
    let got = loaded(&path).positions;
    let j0 = glam::DMat4::from_translation(glam::DVec3::new(0.0, 0.0, 3.0));
    let j1 = j0
        * glam::DMat4::from_translation(glam::DVec3::new(2.0, 0.0, -3.0))
        * glam::DMat4::from_rotation_z(std::f64::consts::FRAC_PI_2)
        * glam::DMat4::from_translation(glam::DVec3::new(-2.0, 0.0, 0.0));
    let want: Vec<Vec3> = p
        .iter()
        .enumerate()
        .map(|(i, &v)| {
            let m = match i % 3 {
                0 => j0,
                1 => (j0 + j1) * 0.5,
                _ => j1,
            };
            m.transform_point3(v.as_dvec3()).as_vec3()
        })
        .collect();
    assert!(close(&got, &want), "{got:?}\nvs {want:?}");
    // a joint index past the skin's joints: refused, named
    let bad: Vec<u8> = (0..6).flat_map(|_| [2u8, 0, 0, 0]).collect();
    let mut g2 = Gltf { ..Default::default() };
    let pos = g2.positions(&p);
    let ind = g2.indices(&t);
    let jv = g2.view(&bad);
    let ja = g2.accessor(Some(jv), UBYTE, 6, "VEC4", "");
    let wa = g2.floats(&w, "VEC4", "");
    let rest = format!(
        r#","meshes":[{{"primitives":[{{"attributes":{{"POSITION":{pos},"JOINTS_0":{ja},"WEIGHTS_0":{wa}}},"indices":{ind}}}]}}],
"skins":[{{"joints":[1,2]}}],"nodes":[{{"mesh":0,"skin":0}},{{}},{{}}]"#
    );
    let path = d.join("bad-joint.gltf");
    g2.write(&path, "[0, 1, 2]", &rest);
    let e = load::mesh(&path).expect_err("refused").to_string();
    assert!(e.contains("joint 2 of 2"), "{e}");
}

/// A textured quad whose base colour (and emissive) texture infos carry
/// `info` JSON members.
fn textured(g: &mut Gltf, uv: &[Vec2], base_info: &str, material_more: &str) -> String {
    let (p, t) = grid();
    let pos = g.positions(&p);
    let ind = g.indices(&t);
    let flat: Vec<f32> = uv.iter().flat_map(|v| v.to_array()).collect();
    let ta = g.floats(&flat, "VEC2", "");
    // a 1×1 white PNG
    let png = {
        let mut out = Vec::new();
        image::RgbaImage::from_pixel(1, 1, image::Rgba([255, 255, 255, 255]))
            .write_to(&mut std::io::Cursor::new(&mut out), image::ImageFormat::Png)
            .unwrap();
        out
    };
    let iv = g.view(&png);
    format!(
        r#","meshes":[{{"primitives":[{{"attributes":{{"POSITION":{pos},"TEXCOORD_0":{ta}}},"indices":{ind},"material":0}}]}}],
"materials":[{{"pbrMetallicRoughness":{{"baseColorTexture":{{"index":0{base_info}}}}}{material_more}}}],
"textures":[{{"source":0}}],"images":[{{"bufferView":{iv},"mimeType":"image/png"}}],"nodes":[{{"mesh":0}}]"#
    )
}

#[test]
fn texture_transforms_move_the_coordinates_and_emissive_strength_scales_m_e() {
    let d = dir("transform");
    let uv: Vec<Vec2> = (0..6).map(|i| Vec2::new((i % 3) as f32 * 0.5, (i / 3) as f32)).collect();
    let cases = [
        (
            r#"{"offset":[0.1,0.2],"scale":[2,3]}"#,
            Box::new(|u: Vec2| Vec2::new(2.0 * u.x + 0.1, 3.0 * u.y + 0.2)) as Box<dyn Fn(Vec2) -> Vec2>,
        ),
        // a quarter turn: (u, v) → (v, −u)
        (r#"{"rotation":1.5707963268}"#, Box::new(|u: Vec2| Vec2::new(u.y, -u.x))),
    ];
    for (k, (transform, f)) in cases.into_iter().enumerate() {
        let mut g = Gltf::default();
        let info = format!(r#","extensions":{{"KHR_texture_transform":{transform}}}"#);
        let more =
            r#","emissiveFactor":[1,0.5,0],"extensions":{"KHR_materials_emissive_strength":{"emissiveStrength":4}}"#;
        let rest = textured(&mut g, &uv, &info, more);
        let rest = format!(
            r#"{rest},"extensionsUsed":["KHR_texture_transform","KHR_materials_emissive_strength"],"extensionsRequired":["KHR_texture_transform"]"#
        );
        let path = d.join(format!("t{k}.gltf"));
        g.write(&path, "[0]", &rest);
        let file = load::mesh(&path).unwrap_or_else(|e| panic!("{e}"));
        let got = &file.parts[0].mesh.texcoords;
        // glTF's (u, v), transformed, then v flipped to GL's origin
        let want: Vec<Vec2> = uv.iter().map(|&u| f(u)).map(|u| Vec2::new(u.x, 1.0 - u.y)).collect();
        assert!(
            got.iter().zip(&want).all(|(a, b)| (*a - *b).abs().max_element() < 1e-5),
            "{transform}: {got:?} vs {want:?}"
        );
        let e = file.parts[0].emissive.as_ref().expect("m_e");
        assert_eq!(e.factor, Vec3::new(4.0, 2.0, 0.0));
    }
}

#[test]
fn colour_0_is_read_as_normalised_integers_or_floats() {
    let d = dir("colour");
    let (p, t) = grid();
    for (component, ty) in [(UBYTE, "VEC4"), (USHORT, "VEC3"), (FLOAT, "VEC3")] {
        let mut g = Gltf::default();
        let pos = g.positions(&p);
        let ind = g.indices(&t);
        let per = if ty == "VEC4" { 4 } else { 3 };
        let values: Vec<f32> = (0..6).flat_map(|i| [i as f32 / 5.0, 1.0, 0.0, 1.0][..per].to_vec()).collect();
        let col = match component {
            FLOAT => g.floats(&values, ty, ""),
            UBYTE => {
                let b: Vec<u8> = values.iter().map(|v| (v * 255.0).round() as u8).collect();
                let v = g.view(&b);
                g.accessor(Some(v), UBYTE, 6, ty, r#","normalized":true"#)
            }
            _ => {
                let b: Vec<u8> = values.iter().flat_map(|v| ((v * 65535.0).round() as u16).to_le_bytes()).collect();
                let v = g.view(&b);
                g.accessor(Some(v), USHORT, 6, ty, r#","normalized":true"#)
            }
        };
        let rest = format!(
            r#","meshes":[{{"primitives":[{{"attributes":{{"POSITION":{pos},"COLOR_0":{col}}},"indices":{ind}}}]}}],"nodes":[{{"mesh":0}}]"#
        );
        let path = d.join(format!("c{component}.gltf"));
        g.write(&path, "[0]", &rest);
        let got = loaded(&path).colours;
        let want: Vec<Vec3> = (0..6).map(|i| Vec3::new(i as f32 / 5.0, 1.0, 0.0)).collect();
        assert!(
            got.len() == 6 && got.iter().zip(&want).all(|(a, b)| (*a - *b).abs().max_element() < 3e-3),
            "{component} {ty}: {got:?}"
        );
    }
}

/// A quad in z = `z` from (-1, -1) to (1, 1), texture coordinates (0, 0) to
/// (1, 1): positions, uv, indices accessors.
fn quad(g: &mut Gltf, z: f32) -> (usize, usize, usize) {
    let p = [Vec3::new(-1.0, -1.0, z), Vec3::new(1.0, -1.0, z), Vec3::new(1.0, 1.0, z), Vec3::new(-1.0, 1.0, z)];
    let pos = g.positions(&p);
    let uv = g.floats(&[0.0, 1.0, 1.0, 1.0, 1.0, 0.0, 0.0, 0.0], "VEC2", "");
    let ind = g.indices(&[[0, 1, 2], [0, 2, 3]]);
    (pos, uv, ind)
}

/// A masked (or `mode`) quad in front of an opaque red one; its texture's
/// alpha is 0 on the left half and 255 on the right.
fn masked_quads(path: &Path, mode: &str) {
    let mut g = Gltf::default();
    let (p0, uv0, i0) = quad(&mut g, 0.0);
    let (p1, uv1, i1) = quad(&mut g, -0.5);
    let png = {
        let mut img = image::RgbaImage::new(4, 1);
        for (x, _, px) in img.enumerate_pixels_mut() {
            *px = image::Rgba([200, 200, 255, if x < 2 { 0 } else { 255 }]);
        }
        let mut out = Vec::new();
        img.write_to(&mut std::io::Cursor::new(&mut out), image::ImageFormat::Png).unwrap();
        out
    };
    let iv = g.view(&png);
    let rest = format!(
        r#","meshes":[{{"primitives":[{{"attributes":{{"POSITION":{p0},"TEXCOORD_0":{uv0}}},"indices":{i0},"material":0}}]}},
{{"primitives":[{{"attributes":{{"POSITION":{p1},"TEXCOORD_0":{uv1}}},"indices":{i1},"material":1}}]}}],
"materials":[{{"pbrMetallicRoughness":{{"baseColorTexture":{{"index":0}}}},"alphaMode":"{mode}","alphaCutoff":0.5}},
{{"pbrMetallicRoughness":{{"baseColorFactor":[1,0,0,1]}}}}],
"textures":[{{"source":0}}],"images":[{{"bufferView":{iv},"mimeType":"image/png"}}],"nodes":[{{"mesh":0}},{{"mesh":1}}]"#
    );
    g.write(path, "[0, 1]", &rest);
}

#[test]
fn alpha_mask_discards_fragments_so_what_is_behind_shows_and_blend_blends() {
    let d = dir("alpha");
    let (masked, opaque, blend) = (d.join("mask.gltf"), d.join("opaque.gltf"), d.join("blend.gltf"));
    masked_quads(&masked, "MASK");
    masked_quads(&opaque, "OPAQUE");
    masked_quads(&blend, "BLEND");
    let options = phong::RenderOptions::default();
    let grid: Vec<(u32, u32)> = (0..16).flat_map(|i| (0..12).map(move |j| (5 + i * 10, 5 + j * 10))).collect();
    let winners = |path: &Path| {
        let scene = load::mesh_scene(path, 160, 120).unwrap_or_else(|e| panic!("{e}"));
        let found = phong::explain::explain(&scene, &options, &grid).unwrap();
        let (mut front, mut behind, mut masked) = (0, 0, 0);
        for e in &found {
            let Some(f) = &e.fragment else { continue };
            assert_eq!(f.computed_rgb8, e.rgb8, "the image and the explanation differ");
            masked += e.others.iter().any(|o| o.lost == "alpha mask") as usize;
            // the front quad is the textured one
            if let Some([u, _]) = f.texcoord {
                // kept: alpha ≥ 0.5, where the right half's texels weigh in
                assert!(!path.ends_with("mask.gltf") || u > 0.3, "a fragment at u = {u} was kept");
                front += 1;
            } else {
                behind += 1;
            }
        }
        (front, behind, masked, scene)
    };
    let (front, behind, masked_count, scene) = winners(&masked);
    assert!(
        front > 20 && masked_count > 10 && masked_count <= behind,
        "{front} in front, {behind} behind, {masked_count}"
    );
    let (front_o, behind_o, masked_o, _) = winners(&opaque);
    assert!(
        front_o > front && behind_o == behind - masked_count && masked_o == 0,
        "opaque: {front_o} {behind_o} {masked_o}"
    );
    // four samples: the discarded pixels show the quad behind, as with one
    let mut four = scene.clone();
    four.output.samples = 4;
    let (one, four) = (phong::render(&scene, &options), phong::render(&four, &options));
    let found = phong::explain::explain(&scene, &options, &grid).unwrap();
    let mut same = 0;
    for e in found.iter().filter(|e| e.fragment.as_ref().is_some_and(|f| f.texcoord.is_none())) {
        let (x, y) = (e.x, e.y);
        let interior =
            (x.saturating_sub(2)..=x + 2).all(|x| (y - 2..=y + 2).all(|y| one.pixel(x, y) == one.pixel(e.x, e.y)));
        if interior {
            assert_eq!(four.pixel(x, y), one.pixel(x, y), "({x}, {y}) with 4 samples");
            same += 1;
        }
    }
    assert!(same >= 5, "{same} interior pixels compared");
    // BLEND: blended (tests/blend.rs holds it to the blend equation), not
    // drawn opaque, and nothing to say
    let blended = load::mesh_scene(&blend, 160, 120).unwrap();
    assert!(blended.notes.is_empty(), "{:?}", blended.notes);
    assert!(blended.objects.iter().any(|o| o.maps.opacity.is_some()));
    let opaque_image = phong::render(&load::mesh_scene(&opaque, 160, 120).unwrap(), &options).rgb;
    assert!(phong::render(&blended, &options).rgb != opaque_image);
}
