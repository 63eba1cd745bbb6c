//! Blended surfaces (glTF BLEND, an MTL's `d`, a scene's `opacity`): each
//! pixel is the blend equation c = α·src + (1 − α)·dst applied back to front
//! over the background, src being the surface's colour drawn opaque alone;
//! an opaque surface in front hides them; the file's order does not matter.

use std::path::{Path, PathBuf};

use phong::{load, RenderOptions, Renderer};

fn dir(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join("blend").join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A quad from (x0, y0) to (x1, y1) at depth z, facing +z.
fn quad(x0: f32, y0: f32, x1: f32, y1: f32, z: f32) -> String {
    format!(
        "v {x0} {y0} {z}\nv {x1} {y0} {z}\nv {x1} {y1} {z}\nv {x0} {y1} {z}\nvn 0.1 0.2 1\nvn -0.1 0.1 1\nvn 0 -0.2 1\nvn 0.2 0 1\n\
         f 1//1 2//2 3//3\nf 1//1 3//3 4//4\n"
    )
}

const BACKGROUND: [f64; 3] = [0.25, 0.5, 0.75];

fn scene(objects: &[(&str, &str)]) -> String {
    let mut s = String::from(
        "[output]\nwidth = 64\nheight = 48\nbackground = [0.25, 0.5, 0.75]\n\
         [camera]\neye = [0, 0, 6]\ntarget = [0, 0, 0]\nfov_y_deg = 40\n",
    );
    for (mesh, keys) in objects {
        s += &format!("[[object]]\nmesh = \"{mesh}\"\n{keys}\n");
    }
    s + "[[light]]\ndirection = [0.3, 0.4, 1]\n"
}

fn render(d: &Path, name: &str, text: &str) -> phong::Framebuffer {
    let path = d.join(name);
    std::fs::write(&path, text).unwrap();
    let scene = load::scene(&path).unwrap_or_else(|e| panic!("{name}: {e}"));
    Renderer::default().render(&scene, &RenderOptions::default())
}

fn over(src: [u8; 3], dst: [f64; 3], alpha: f64) -> [f64; 3] {
    std::array::from_fn(|c| alpha * src[c] as f64 + (1.0 - alpha) * dst[c])
}

#[test]
fn two_half_transparent_quads_blend_back_to_front_in_either_order() {
    let d = dir("two");
    std::fs::write(d.join("near.obj"), quad(-1.5, -1.0, 0.8, 1.0, 0.0)).unwrap();
    std::fs::write(d.join("far.obj"), quad(-0.6, -1.4, 1.6, 0.6, -1.0)).unwrap();
    // opaque, in front of part of both
    std::fs::write(d.join("front.obj"), quad(-0.3, 0.3, 0.3, 1.8, 0.5)).unwrap();
    let near = ("near.obj", "diffuse = [0.9, 0.2, 0.1]\nopacity = 0.5");
    let far = ("far.obj", "diffuse = [0.1, 0.8, 0.3]\nopacity = 0.25");
    let front = ("front.obj", "diffuse = [0.8, 0.8, 0.8]");
    let a = render(&d, "a.toml", &scene(&[near, far, front]));
    let b = render(&d, "b.toml", &scene(&[far, front, near]));
    assert!(a.rgb == b.rgb, "the file's order does not change the blend");
    // each surface drawn opaque alone: its src at every pixel it covers
    let alone = |o: (&str, &str), name: &str| {
        let keys = o.1.lines().filter(|l| !l.starts_with("opacity")).collect::<Vec<_>>().join("\n");
        render(&d, name, &scene(&[(o.0, &keys)]))
    };
    let (near_src, far_src, front_src) = (alone(near, "n.toml"), alone(far, "f.toml"), alone(front, "o.toml"));
    let bg8 = BACKGROUND.map(|c| (c * 255.0).round() as u8);
    let covers = |fb: &phong::Framebuffer, x: u32, y: u32| fb.pixel(x, y) != bg8;
    let (mut both, mut hidden) = (0, 0);
    for y in 0..48 {
        for x in 0..64 {
            let got = a.pixel(x, y);
            let want = if covers(&front_src, x, y) {
                hidden += covers(&near_src, x, y) as usize;
                front_src.pixel(x, y)
            } else {
                // back to front, each step rounded as an 8-bit framebuffer holds it
                let mut c = bg8.map(f64::from);
                if covers(&far_src, x, y) {
                    c = over(far_src.pixel(x, y), c, 0.25).map(|v| v.round_ties_even());
                }
                if covers(&near_src, x, y) {
                    c = over(near_src.pixel(x, y), c, 0.5).map(|v| v.round_ties_even());
                    both += covers(&far_src, x, y) as usize;
                }
                c.map(|v| v as u8)
            };
            assert_eq!(got, want, "pixel ({x}, {y})");
        }
    }
    assert!(both > 100 && hidden > 20, "the quads overlap ({both}) and the opaque one hides some ({hidden})");
}

#[test]
fn a_transparent_background_takes_the_composed_alpha() {
    let d = dir("alpha");
    std::fs::write(d.join("near.obj"), quad(-1.5, -1.0, 0.8, 1.0, 0.0)).unwrap();
    std::fs::write(d.join("far.obj"), quad(-0.6, -1.4, 1.6, 0.6, -1.0)).unwrap();
    let text = scene(&[("near.obj", "opacity = 0.5"), ("far.obj", "opacity = 0.25")]);
    std::fs::write(d.join("s.toml"), text).unwrap();
    let scene = load::scene(&d.join("s.toml")).unwrap();
    let rgba = Renderer::default().render_rgba(&scene, &RenderOptions::default());
    let alphas: std::collections::BTreeSet<u8> = rgba.chunks_exact(4).map(|p| p[3]).collect();
    // none, 0.25, 0.5, and 1 − 0.5 · 0.75 = 0.625 where both are
    let want: std::collections::BTreeSet<u8> = [0u8, 64, 128, 159].into_iter().collect();
    assert_eq!(alphas, want);
}

#[test]
fn gltf_blend_and_an_mtl_d_are_the_scene_opacity() {
    let d = dir("files");
    let flat = "v -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\nvn 0 0 1\nf 1//1 2//1 3//1\nf 1//1 3//1 4//1\n";
    std::fs::write(d.join("q.obj"), format!("mtllib q.mtl\nusemtl glass\n{flat}")).unwrap();
    std::fs::write(d.join("q.mtl"), "newmtl glass\nKd 0.25 0.5 1\nd 0.5\n").unwrap();
    std::fs::write(d.join("plain.obj"), flat).unwrap();
    // the same quad as glTF, its base colour factor's alpha 0.5
    let positions: [f32; 12] = [-1., -1., 0., 1., -1., 0., 1., 1., 0., -1., 1., 0.];
    let normals: [f32; 12] = [0., 0., 1., 0., 0., 1., 0., 0., 1., 0., 0., 1.];
    let indices: [u16; 6] = [0, 1, 2, 0, 2, 3];
    let mut bin: Vec<u8> = positions.iter().chain(&normals).flat_map(|f| f.to_le_bytes()).collect();
    bin.extend(indices.iter().flat_map(|i| i.to_le_bytes()));
    std::fs::write(d.join("q.bin"), &bin).unwrap();
    std::fs::write(
        d.join("q.gltf"),
        r#"{"asset":{"version":"2.0"},"scene":0,"scenes":[{"nodes":[0]}],"nodes":[{"mesh":0}],
        "materials":[{"alphaMode":"BLEND","pbrMetallicRoughness":{"baseColorFactor":[0.25,0.5,1,0.5]}}],
        "meshes":[{"primitives":[{"attributes":{"POSITION":0,"NORMAL":1},"indices":2,"material":0}]}],
        "accessors":[{"bufferView":0,"componentType":5126,"count":4,"type":"VEC3","min":[-1,-1,0],"max":[1,1,0]},
                     {"bufferView":1,"componentType":5126,"count":4,"type":"VEC3"},
                     {"bufferView":2,"componentType":5123,"count":6,"type":"SCALAR"}],
        "bufferViews":[{"buffer":0,"byteLength":48},{"buffer":0,"byteOffset":48,"byteLength":48},
                       {"buffer":0,"byteOffset":96,"byteLength":12}],
        "buffers":[{"byteLength":108,"uri":"q.bin"}]}"#,
    )
    .unwrap();
    let keyed = render(&d, "keyed.toml", &scene(&[("plain.obj", "diffuse = [0.25, 0.5, 1]\nopacity = 0.5")]));
    let mtl = render(&d, "mtl.toml", &scene(&[("q.obj", "")]));
    let gltf = render(&d, "gltf.toml", &scene(&[("q.gltf", "")]));
    assert!(mtl.rgb == keyed.rgb, "an MTL's d is the opacity");
    assert!(gltf.rgb == keyed.rgb, "glTF BLEND's factor alpha is the opacity");
    let opaque = render(&d, "opaque.toml", &scene(&[("plain.obj", "diffuse = [0.25, 0.5, 1]")]));
    assert!(keyed.rgb != opaque.rgb);
}

#[test]
fn one_mesh_blends_its_own_triangles_in_their_order() {
    let d = dir("one");
    let (near, far) = (quad(-1.5, -1.0, 0.8, 1.0, 0.0), quad(-0.6, -1.4, 1.6, 0.6, -1.0));
    std::fs::write(d.join("near.obj"), &near).unwrap();
    std::fs::write(d.join("far.obj"), &far).unwrap();
    // far first: the mesh's order is back to front, as the two objects' sorted order
    let far_then_near =
        format!("{far}{}", near.replace("f 1//1 2//2 3//3\nf 1//1 3//3 4//4", "f 5//5 6//6 7//7\nf 5//5 7//7 8//8"));
    std::fs::write(d.join("both.obj"), far_then_near).unwrap();
    let keys = "diffuse = [0.9, 0.2, 0.1]\nopacity = 0.5";
    let two = render(&d, "two.toml", &scene(&[("near.obj", keys), ("far.obj", keys)]));
    let one = render(&d, "one.toml", &scene(&[("both.obj", keys)]));
    assert!(one.rgb == two.rgb);
    // multisampled: blended at the pixels' centres over the resolved colours
    let msaa =
        render(&d, "msaa.toml", &scene(&[("both.obj", keys)]).replace("height = 48\n", "height = 48\nsamples = 4\n"));
    let differ = one.rgb.iter().zip(&msaa.rgb).filter(|(a, b)| a != b).count();
    assert!(differ < one.rgb.len() / 20, "{differ} bytes differ from the single-sample image");
}
