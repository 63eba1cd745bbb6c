//! The loaders: one mesh saved as OBJ, STL, PLY and glTF renders the same
//! image; glTF node transforms apply; malformed files are refused with an
//! error naming them, never a panic.

mod common;

use std::path::{Path, PathBuf};

use common::*;
use glam::{DVec3, Vec3};
use phong::{load, render, RenderOptions};

fn dir(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join("loaders").join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// `text` written to `d/name` and loaded: its one mesh.
fn written_mesh(d: &Path, name: &str, text: impl AsRef<[u8]>) -> phong::Mesh {
    std::fs::write(d.join(name), text).unwrap();
    load::mesh(&d.join(name)).unwrap().parts.remove(0).mesh.as_ref().clone()
}

/// A bumpy height field: distinct positions, no normals, no texture
/// coordinates, so every format gets the same smooth normals.
fn bumps() -> (Vec<Vec3>, Vec<[u32; 3]>) {
    let n = 12;
    let mut p = Vec::new();
    for j in 0..=n {
        for i in 0..=n {
            let (x, y) = (i as f32 / n as f32 * 2.0 - 1.0, j as f32 / n as f32 * 2.0 - 1.0);
            p.push(Vec3::new(x, y, 0.3 * (3.0 * x).sin() * (2.0 * y).cos()));
        }
    }
    let mut t = Vec::new();
    for j in 0..n {
        for i in 0..n {
            let a = (j * (n + 1) + i) as u32;
            let (b, c, d) = (a + 1, a + n as u32 + 2, a + n as u32 + 1);
            t.push([a, b, c]);
            t.push([a, c, d]);
        }
    }
    (p, t)
}

fn write_obj(path: &Path, p: &[Vec3], t: &[[u32; 3]]) {
    let mut s = String::from("# bumps\no bumps\n");
    for v in p {
        s += &format!("v {:?} {:?} {:?}\n", v.x, v.y, v.z);
    }
    for f in t {
        s += &format!("f {} {} {}\n", f[0] + 1, f[1] + 1, f[2] + 1);
    }
    std::fs::write(path, s).unwrap();
}

fn write_binary_stl(path: &Path, p: &[Vec3], t: &[[u32; 3]]) {
    let mut b = vec![0u8; 80];
    b.extend_from_slice(&(t.len() as u32).to_le_bytes());
    for f in t {
        // facet normals deliberately wrong: they must be ignored
        for x in [0.0f32, 0.0, -1.0] {
            b.extend_from_slice(&x.to_le_bytes());
        }
        for &i in f {
            for x in p[i as usize].to_array() {
                b.extend_from_slice(&x.to_le_bytes());
            }
        }
        b.extend_from_slice(&[0, 0]);
    }
    std::fs::write(path, b).unwrap();
}

fn write_ply(path: &Path, p: &[Vec3], t: &[[u32; 3]]) {
    let mut s = format!(
        "ply\nformat ascii 1.0\nelement vertex {}\nproperty float x\nproperty float y\nproperty float z\nelement face {}\nproperty list uchar int vertex_indices\nend_header\n",
        p.len(),
        t.len()
    );
    for v in p {
        s += &format!("{:?} {:?} {:?}\n", v.x, v.y, v.z);
    }
    for f in t {
        s += &format!("3 {} {} {}\n", f[0], f[1], f[2]);
    }
    std::fs::write(path, s).unwrap();
}

/// A .gltf with its .bin: one mesh under `nodes` (a JSON list; node 0 is
/// the root, the mesh node is the last).
fn write_gltf(path: &Path, p: &[Vec3], t: &[[u32; 3]], nodes: &str) {
    let mut bin = Vec::new();
    for v in p {
        for x in v.to_array() {
            bin.extend_from_slice(&x.to_le_bytes());
        }
    }
    let index_offset = bin.len();
    for f in t {
        for i in f {
            bin.extend_from_slice(&i.to_le_bytes());
        }
    }
    let bin_name = path.with_extension("bin");
    std::fs::write(&bin_name, &bin).unwrap();
    let (lo, hi) = p.iter().fold((Vec3::INFINITY, Vec3::NEG_INFINITY), |(a, b), &v| (a.min(v), b.max(v)));
    let json = format!(
        r#"{{"asset":{{"version":"2.0"}},"scene":0,"scenes":[{{"nodes":[0]}}],"nodes":{nodes},
"meshes":[{{"primitives":[{{"attributes":{{"POSITION":0}},"indices":1}}]}}],
"buffers":[{{"uri":"{}","byteLength":{}}}],
"bufferViews":[{{"buffer":0,"byteOffset":0,"byteLength":{index_offset}}},{{"buffer":0,"byteOffset":{index_offset},"byteLength":{}}}],
"accessors":[{{"bufferView":0,"componentType":5126,"count":{},"type":"VEC3","min":[{:?},{:?},{:?}],"max":[{:?},{:?},{:?}]}},
{{"bufferView":1,"componentType":5125,"count":{},"type":"SCALAR"}}]}}"#,
        bin_name.file_name().unwrap().to_str().unwrap(),
        bin.len(),
        bin.len() - index_offset,
        p.len(),
        lo.x,
        lo.y,
        lo.z,
        hi.x,
        hi.y,
        hi.z,
        t.len() * 3
    );
    std::fs::write(path, json).unwrap();
}

fn render_file(path: &Path) -> phong::Framebuffer {
    let file = load::mesh(path).unwrap_or_else(|e| panic!("{e}"));
    let objects = file
        .parts
        .into_iter()
        .map(|p| object(std::sync::Arc::unwrap_or_clone(p.mesh), phong::Material::default()))
        .collect();
    let cam = camera(DVec3::new(0.5, -1.5, 3.0), DVec3::ZERO, 45.0, 0.5, 10.0);
    render(&scene(160, 120, cam, objects, vec![white_light(Vec3::new(0.3, 0.5, 1.0))]), &RenderOptions::default())
}

#[test]
fn the_same_mesh_in_every_format_renders_the_same_image() {
    let d = dir("formats");
    let (p, t) = bumps();
    write_obj(&d.join("m.obj"), &p, &t);
    write_binary_stl(&d.join("m.stl"), &p, &t);
    write_ply(&d.join("m.ply"), &p, &t);
    write_gltf(&d.join("m.gltf"), &p, &t, r#"[{"mesh":0}]"#);
    let reference = render_file(&d.join("m.obj"));
    let lit = reference.rgb.chunks(3).filter(|c| c != &[0, 0, 0]).count();
    assert!(lit > 5000, "the mesh must be in view: {lit} pixels");
    for f in ["m.stl", "m.ply", "m.gltf"] {
        assert!(render_file(&d.join(f)) == reference, "{f} renders differently from m.obj");
    }
}

#[test]
fn gltf_node_transforms_are_applied_down_the_hierarchy() {
    let d = dir("nodes");
    let (p, t) = bumps();
    // root scales by 2, its child translates by (1, 2, 3): p' = 2 (p + t)
    write_gltf(&d.join("n.gltf"), &p, &t, r#"[{"scale":[2,2,2],"children":[1]},{"translation":[1,2,3],"mesh":0}]"#);
    let file = load::mesh(&d.join("n.gltf")).unwrap();
    let (lo, hi) = file.parts[0].mesh.bounds().unwrap();
    let (plo, phi) = p.iter().fold((Vec3::INFINITY, Vec3::NEG_INFINITY), |(a, b), &v| (a.min(v), b.max(v)));
    let t = Vec3::new(1.0, 2.0, 3.0);
    assert!((lo - 2.0 * (plo + t)).length() < 1e-5, "{lo} vs {}", 2.0 * (plo + t));
    assert!((hi - 2.0 * (phi + t)).length() < 1e-5);
}

#[test]
fn obj_corners_keep_their_own_normals_and_texture_coordinates() {
    let d = dir("corners");
    let obj = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nvt 1 1\nvn 0 0 1\nvn 0 0 -1\nf 1/1/1 2/2/1 3/3/1\nf -3/-3/-1 -1/-1/-1 -2/-2/-1\n";
    let m = written_mesh(&d, "c.obj", obj);
    assert_eq!(m.triangles.len(), 2);
    // vertices 2 and 3 are shared by both faces but with different normals:
    // 3 + 3 distinct corners
    assert_eq!(m.positions.len(), 6);
    assert_eq!(m.texcoords.len(), 6);
    assert_eq!(m.normals[m.triangles[1][0] as usize], Vec3::new(0.0, 0.0, -1.0));
}

#[test]
fn obj_corners_without_vt_or_vn_get_0_0_and_the_smooth_normal_as_the_reference_reads_them() {
    // tobj fills a corner's missing vt or vn with the previous corner's; the
    // chapter's reference gives (0, 0) and the smooth normal of its v
    let d = dir("mixed-corners");
    let obj = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 1\nvt 0.5 0.25\nvt 1 0\nvt 0 1\nvn 0 0 1\no a\nf 1/1/1 2/2/1 3/3/1\ng b\nf 2/2 4 3//1\n";
    let m = written_mesh(&d, "m.obj", obj);
    assert_eq!(m.triangles.len(), 2);
    let corner = |t: usize, c: usize| m.triangles[t][c] as usize;
    // the second face: 2/2 (a vt, no vn), 4 (neither), 3//1 (a vn, no vt)
    assert_eq!(m.texcoords[corner(1, 0)], glam::Vec2::new(1.0, 0.0));
    assert_eq!(m.texcoords[corner(1, 1)], glam::Vec2::ZERO, "no vt: (0, 0), not the previous corner's");
    assert_eq!(m.texcoords[corner(1, 2)], glam::Vec2::ZERO);
    assert_eq!(m.normals[corner(1, 2)], Vec3::Z);
    // v 4's smooth normal: the second face's (unnormalised) cross product
    let (a, b, c) = (Vec3::new(1.0, 0.0, 0.0), Vec3::new(1.0, 1.0, 1.0), Vec3::new(0.0, 1.0, 0.0));
    let want = (b - a).cross(c - a).normalize();
    assert!((m.normals[corner(1, 1)] - want).length() < 1e-6, "{} vs {want}", m.normals[corner(1, 1)]);
    // v 2 in the second face has no vn: the smooth normal of v 2 (both faces)
    let n2 = m.normals[corner(1, 0)];
    let both = (Vec3::Z + (b - a).cross(c - a)).normalize();
    assert!((n2 - both).length() < 1e-6, "{n2} vs {both}");
    // vt and vn lines that no corner names are not used
    let unused = "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0.5 0.5\nvn 1 0 0\nf 1 2 3\n";
    let m = written_mesh(&d, "u.obj", unused);
    assert!(m.texcoords.is_empty(), "no corner names a vt");
    assert_eq!(m.normals, vec![Vec3::Z; 3], "smooth normals, not vn 1");
}

#[test]
fn obj_comments_after_statements_latin_1_and_one_coordinate_vt_are_read() {
    // what the chapter's reference reads and tobj alone refuses
    let d = dir("tidy");
    let plain = "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0.25 0\nvt 1 0\nvt 0.5 0\nf 1/1 2/2 3/3\n";
    let mut messy = b"# Cr\xe9\xe9 par un exporteur\r\nv 0 0 0 # coin\r\nv 1 0 0\r\nv 0 1 0\r\n".to_vec();
    messy.extend_from_slice(b"vt 0.25\r\nvt 1 # u only\r\nvt 0.5\r\ng t\xeate\r\nf 1/1 2/2 3/3 # the face\r\n");
    assert_eq!(written_mesh(&d, "messy.obj", &messy), written_mesh(&d, "plain.obj", plain));
    // line numbers are the file's: an error after the mended lines
    let mut bad = messy.clone();
    bad.extend_from_slice(b"f 1 2 x\r\n");
    std::fs::write(d.join("bad.obj"), &bad).unwrap();
    let e = load::mesh(&d.join("bad.obj")).unwrap_err().to_string();
    assert!(e.contains("bad.obj:10: malformed `f`"), "{e}");
}

/// Each malformed file gives an error that names the file, and no panic.
#[test]
fn malformed_files_are_refused_with_a_located_error() {
    let d = dir("malformed");
    let mut stl_truncated = vec![0u8; 80];
    stl_truncated.extend_from_slice(&10u32.to_le_bytes());
    stl_truncated.extend_from_slice(&[0u8; 60]);
    let cases: Vec<(&str, Vec<u8>, &str)> = vec![
        ("short_v.obj", b"v 1 2\nf 1 1 1\n".to_vec(), "short_v.obj:1: malformed `v`"),
        ("bad_f.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\n\nf 1 2 x\n".to_vec(), "bad_f.obj:5: malformed `f`"),
        (
            "index.obj",
            b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf 1 2 4\n".to_vec(),
            "index.obj:5: face index 4 is out of range",
        ),
        ("zero.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n".to_vec(), "zero.obj:4: face index 0"),
        ("empty.obj", b"v 0 0 0\n".to_vec(), "empty.obj: the mesh has no triangles"),
        ("trunc.stl", stl_truncated, "trunc.stl: malformed STL"),
        ("garbage.stl", b"solid x\nfacet nonsense\n".to_vec(), "garbage.stl: malformed STL"),
        (
            "noy.ply",
            b"ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nelement face 0\nproperty list uchar int vertex_indices\nend_header\n1\n".to_vec(),
            "noy.ply: vertex 0: no number `y`",
        ),
        (
            "index.ply",
            b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n".to_vec(),
            "index.ply: face 0: vertex index 7 is out of range",
        ),
        ("header.ply", b"ply\nformat ascii 9\nend_header\n".to_vec(), "header.ply: malformed PLY"),
        ("json.gltf", b"{ not json".to_vec(), "json.gltf: malformed glTF"),
        ("bytes.glb", b"glTF\x02\x00\x00\x00garbage".to_vec(), "bytes.glb: malformed glTF"),
        (
            "nomesh.gltf",
            br#"{"asset":{"version":"2.0"},"scenes":[{"nodes":[0]}],"nodes":[{}]}"#.to_vec(),
            "nomesh.gltf: no triangles",
        ),
        ("mesh.xyz", b"1 2 3".to_vec(), "mesh.xyz: unknown mesh format"),
        (
            "cycle.gltf",
            br#"{"asset":{"version":"2.0"},"scene":0,"scenes":[{"nodes":[0]}],"nodes":[{"children":[1,2]},{"children":[0,2]},{"children":[0,1]}]}"#.to_vec(),
            "node 0 is reached twice",
        ),
        (
            "past_end.gltf",
            format!(
                r#"{{"asset":{{"version":"2.0"}},"scene":0,"scenes":[{{"nodes":[0]}}],"nodes":[{{"mesh":0}}],"meshes":[{{"primitives":[{{"attributes":{{"POSITION":0}}}}]}}],"buffers":[{{"uri":"data:application/octet-stream;base64,{}","byteLength":36}}],"bufferViews":[{{"buffer":0,"byteLength":36}}],"accessors":[{{"bufferView":0,"componentType":5126,"count":1000,"type":"VEC3","min":[0,0,0],"max":[0,0,0]}}]}}"#,
                "A".repeat(48)
            )
            .into_bytes(),
            "past_end.gltf: accessor 0: 1000 elements need 12000 bytes of buffer view 0, which has 36",
        ),
    ];
    for (name, bytes, want) in cases {
        let path = d.join(name);
        std::fs::write(&path, bytes).unwrap();
        let err = load::mesh(&path).expect_err(name).to_string();
        assert!(err.contains(want), "{name}: got `{err}`, want `{want}`");
        assert!(!err.contains('\n'), "{name}: one line, got `{err}`");
    }
    let missing = load::mesh(&d.join("missing.obj")).unwrap_err().to_string();
    assert!(missing.contains("missing.obj: cannot read the mesh"), "{missing}");
}

#[test]
fn textures_load_bottom_row_first_and_bad_ones_are_refused() {
    let d = dir("textures");
    // 1×2 PNG: top row red, bottom row blue
    let img = image::RgbImage::from_raw(1, 2, vec![255, 0, 0, 0, 0, 255]).unwrap();
    img.save(d.join("t.png")).unwrap();
    let t = load::texture(&d.join("t.png")).unwrap();
    let s = t.sample(glam::Vec2::new(0.5, 0.25), phong::Filter::Nearest);
    assert_eq!(s, Vec3::new(0.0, 0.0, 1.0));
    std::fs::write(d.join("bad.png"), b"\x89PNG\r\n\x1a\nnot really").unwrap();
    let e = load::texture(&d.join("bad.png")).unwrap_err().to_string();
    assert!(e.contains("bad.png"), "{e}");
    std::fs::write(d.join("text.png"), b"hello").unwrap();
    let e = load::texture(&d.join("text.png")).unwrap_err().to_string();
    assert!(e.contains("text.png: not a PNG or JPEG"), "{e}");
    std::fs::write(d.join("notes.txt"), b"hello").unwrap();
    let e = load::texture(&d.join("notes.txt")).unwrap_err().to_string();
    assert!(e.contains("notes.txt: not a PNG or JPEG"), "{e}");
}

#[test]
fn gltf_emissive_and_normal_maps_are_used_only_when_asked() {
    let d = dir("gltf-maps");
    let (p, t) = bumps();
    let path = d.join("e.gltf");
    write_gltf(&path, &p, &t, "[{\"mesh\":0}]");
    // give the primitive a material with an emissive factor
    let mut json = std::fs::read_to_string(&path).unwrap().replace("\"indices\":1}", "\"indices\":1,\"material\":0}");
    assert_eq!(json.pop(), Some('}'));
    json.push_str(",\"materials\":[{\"emissiveFactor\":[0.5,0.25,0.0]}]}");
    std::fs::write(&path, &json).unwrap();
    let plain = load::mesh_scene(&path, 32, 24).unwrap_or_else(|e| panic!("{e}\n{json}"));
    assert_eq!(plain.objects[0].material.emissive, Vec3::ZERO, "the chapter's: no glTF emissive by default");
    let options = phong::scene::ObjectOptions { gltf_maps: true, ..Default::default() };
    let mapped = load::mesh_scene_with(&path, 32, 24, &phong::Limits::default(), options).unwrap();
    assert_eq!(mapped.objects[0].material.emissive, Vec3::new(0.5, 0.25, 0.0));
}

#[test]
fn obj_line_continuations_join_lines_and_errors_keep_the_files_line_numbers() {
    let d = dir("continuations");
    let plain = d.join("plain.obj");
    std::fs::write(&plain, "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").unwrap();
    let continued = d.join("continued.obj");
    std::fs::write(&continued, "v 0 0 0\nv 1 0 \\\n0\nv 0 1 0\nf 1 \\\r\n2 3\n").unwrap();
    let a = load::mesh(&plain).unwrap();
    let b = load::mesh(&continued).unwrap();
    assert_eq!(a.parts[0].mesh.positions, b.parts[0].mesh.positions);
    assert_eq!(a.parts[0].mesh.triangles, b.parts[0].mesh.triangles);
    let bad = d.join("bad.obj");
    std::fs::write(&bad, "v 0 0 0\nv 1 0 \\\n0\nv 0 1 0\nf 1 2 \\\n3\nf 1 2 x\n").unwrap();
    let e = load::mesh(&bad).unwrap_err().to_string();
    assert!(e.contains("bad.obj:7: malformed `f`"), "{e}");
    let out = d.join("out.obj");
    std::fs::write(&out, "v 0 0 \\\n0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n").unwrap();
    let e = load::mesh(&out).unwrap_err().to_string();
    assert!(e.contains("out.obj:5: face index 9 is out of range"), "{e}");
}

#[test]
fn obj_groups_without_normals_share_smooth_normals_across_their_seams() {
    let d = dir("groups");
    let (p, t) = bumps();
    let mut text = String::new();
    for v in &p {
        text += &format!("v {} {} {}\n", v.x, v.y, v.z);
    }
    let faces: Vec<String> = t.iter().map(|f| format!("f {} {} {}\n", f[0] + 1, f[1] + 1, f[2] + 1)).collect();
    let one = d.join("one.obj");
    std::fs::write(&one, format!("{text}{}", faces.concat())).unwrap();
    // the same faces in three groups (and a material change) that meet
    let (a, b) = faces.split_at(faces.len() / 3);
    let (b, c) = b.split_at(b.len() / 2);
    let grouped = d.join("grouped.obj");
    let body = format!("{text}o first\n{}g second\nusemtl x\n{}g third\n{}", a.concat(), b.concat(), c.concat());
    std::fs::write(&grouped, body).unwrap();
    let (img_one, img_grouped) = (render_file(&one), render_file(&grouped));
    let differ = img_one.rgb.chunks(3).zip(img_grouped.rgb.chunks(3)).filter(|(x, y)| x != y).count();
    assert_eq!(differ, 0, "{differ} pixels differ where the groups meet");
}
