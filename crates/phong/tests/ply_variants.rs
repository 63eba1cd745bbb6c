//! PLY as scanners and tools write it: one small mesh written by a PLY
//! writer here in every variant (ASCII, binary little- and big-endian,
//! float and double coordinates, every list count and index type,
//! `vertex_index`, extra properties in any order, comments and obj_info,
//! texture coordinates under their three names, faces or triangle strips)
//! loads to the same triangles and renders to the same bytes.

use std::path::{Path, PathBuf};

/// A quad (two triangles) and a third triangle, with texture coordinates.
const POSITIONS: [[f64; 3]; 5] = [[0., 0., 0.], [1., 0., 0.], [0., 1., 0.], [1., 1., 0.2], [0.5, 1.5, 0.4]];
const UVS: [[f64; 2]; 5] = [[0., 0.], [1., 0.], [0., 1.], [1., 1.], [0.5, 1.]];
/// As faces: the strip 0 1 2 3 gives (0 1 2) and (2 1 3); then 2 3 4.
const FACES: [[u32; 3]; 3] = [[0, 1, 2], [2, 1, 3], [2, 3, 4]];
/// As strips: 0 1 2 3, a restart, 2 3 4, and a degenerate run 4 4 2.
const STRIPS: [i64; 11] = [0, 1, 2, 3, -1, 2, 3, 4, 4, 4, 2];

#[derive(Clone, Copy)]
struct Variant {
    format: &'static str, // ascii, binary_little_endian, binary_big_endian
    coord: &'static str,  // float, double
    count: &'static str,  // uchar, ushort, int, uint
    index: &'static str,  // int, uint
    list_name: &'static str,
    uv: (&'static str, &'static str),
    strips: bool,
}

fn scalar(out: &mut Vec<u8>, ty: &str, v: f64, format: &str) {
    if format == "ascii" {
        out.extend_from_slice(format!("{v} ").as_bytes());
        return;
    }
    let big = format == "binary_big_endian";
    macro_rules! put {
        ($t:ty) => {{
            let x = v as $t;
            out.extend_from_slice(&if big { x.to_be_bytes() } else { x.to_le_bytes() });
        }};
    }
    match ty {
        "float" => put!(f32),
        "double" => put!(f64),
        "uchar" => put!(u8),
        "ushort" => put!(u16),
        "int" => put!(i32),
        "uint" => put!(u32),
        "short" => put!(i16),
        _ => panic!("{ty}"),
    }
}

fn write_ply(v: Variant) -> Vec<u8> {
    let mut h = format!("ply\nformat {} 1.0\ncomment written by phong's tests\nobj_info a scan\n", v.format);
    h += "element vertex 5\nproperty uchar red\n";
    for c in ["x", "y", "z"] {
        h += &format!("property {} {c}\n", v.coord);
    }
    h += &format!("property float confidence\nproperty float {}\nproperty float {}\n", v.uv.0, v.uv.1);
    let index_type = if v.strips { "int" } else { v.index };
    if v.strips {
        h += &format!("element tristrips 1\nproperty list {} {index_type} {}\n", v.count, v.list_name);
    } else {
        h += &format!("element face 3\nproperty uchar flags\nproperty list {} {index_type} {}\n", v.count, v.list_name);
    }
    h += "end_header\n";
    let mut out = h.into_bytes();
    for (p, uv) in POSITIONS.iter().zip(UVS) {
        scalar(&mut out, "uchar", 200.0, v.format);
        for &c in p {
            scalar(&mut out, v.coord, c, v.format);
        }
        scalar(&mut out, "float", 0.5, v.format);
        scalar(&mut out, "float", uv[0], v.format);
        scalar(&mut out, "float", uv[1], v.format);
        if v.format == "ascii" {
            out.push(b'\n');
        }
    }
    let lists: Vec<Vec<i64>> = if v.strips {
        vec![STRIPS.to_vec()]
    } else {
        FACES.iter().map(|f| f.iter().map(|&i| i as i64).collect()).collect()
    };
    for list in lists {
        if !v.strips {
            scalar(&mut out, "uchar", 1.0, v.format);
        }
        scalar(&mut out, v.count, list.len() as f64, v.format);
        for i in list {
            scalar(&mut out, index_type, i as f64, v.format);
        }
        if v.format == "ascii" {
            out.push(b'\n');
        }
    }
    out
}

fn dir() -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join("ply-variants");
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn every_variant_loads_the_same_triangles_and_renders_the_same_bytes() {
    let base = Variant {
        format: "ascii",
        coord: "float",
        count: "uchar",
        index: "int",
        list_name: "vertex_indices",
        uv: ("s", "t"),
        strips: false,
    };
    let mut variants = Vec::new();
    for format in ["ascii", "binary_little_endian", "binary_big_endian"] {
        for coord in ["float", "double"] {
            for (count, index) in [("uchar", "int"), ("ushort", "uint"), ("int", "int"), ("uint", "uint")] {
                for strips in [false, true] {
                    variants.push(Variant { format, coord, count, index, strips, ..base });
                }
            }
        }
    }
    variants.push(Variant { list_name: "vertex_index", ..base });
    variants.push(Variant { uv: ("u", "v"), ..base });
    variants.push(Variant { uv: ("texture_u", "texture_v"), ..base });
    variants.push(Variant { list_name: "vertex_index", strips: true, format: "binary_big_endian", ..base });
    let d = dir();
    let mut reference = None;
    for (k, v) in variants.iter().enumerate() {
        let path = d.join(format!("v{k}.ply"));
        std::fs::write(&path, write_ply(*v)).unwrap();
        let mesh = phong::load::mesh(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let mesh = &mesh.parts[0].mesh;
        assert_eq!(mesh.triangles, FACES.to_vec(), "variant {k}: the strip's winding and restarts");
        assert_eq!(mesh.texcoords.len(), 5, "variant {k}: texture coordinates {:?}", v.uv);
        let scene = phong::load::mesh_scene(&path, 64, 48).unwrap();
        let image = phong::render(&scene, &phong::RenderOptions::default());
        match &reference {
            None => reference = Some(image),
            Some(r) => assert!(*r == image, "variant {k} renders differently"),
        }
    }
}

#[test]
fn a_strip_index_out_of_range_is_named() {
    let d = dir();
    let path = d.join("bad-strip.ply");
    let text = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n\
                element tristrips 1\nproperty list int int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n4 0 1 2 7\n";
    std::fs::write(&path, text).unwrap();
    let e = phong::load::mesh(&path).unwrap_err().to_string();
    assert!(e.contains("tristrips 0: vertex index 7 is out of range: expected 0 ..= 2 or −1"), "{e}");
    let path = d.join("no-faces.ply");
    std::fs::write(&path, "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\nend_header\n0 0 0\n").unwrap();
    let e = phong::load::mesh(&path).unwrap_err().to_string();
    assert!(e.contains("no `face` or `tristrips` element"), "{e}");
}
