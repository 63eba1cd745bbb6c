//! Many models, many frames: the camera and look options, `phong batch`,
//! `phong thumbnail` and `phong turntable`, on models written here in each
//! format (OBJ, STL, PLY, glTF with a separate buffer) and a broken one.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn phong(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_phong")).args(args).env_remove("SLURM_ARRAY_TASK_ID").output().expect("runs")
}

fn ok(r: &Output) {
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
}

fn dir(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join("many").join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

const CUBE: &str = "v -1 -1 -1\nv 1 -1 -1\nv 1 1 -1\nv -1 1 -1\nv -1 -1 1\nv 1 -1 1\nv 1 1 1\nv -1 1 1\n\
    f 1 3 2\nf 1 4 3\nf 5 6 7\nf 5 7 8\nf 1 2 6\nf 1 6 5\nf 4 8 7\nf 4 7 3\nf 1 5 8\nf 1 8 4\nf 2 3 7\nf 2 7 6\n";

/// A folder of small models in every format, in subfolders, with a broken
/// file, a file of another kind and a symbolic link loop.
fn models(name: &str) -> PathBuf {
    let d = dir(name).join("models");
    std::fs::create_dir_all(d.join("duck")).unwrap();
    std::fs::create_dir_all(d.join("scans")).unwrap();
    std::fs::write(d.join("cube.obj"), CUBE).unwrap();
    std::fs::write(
        d.join("tetra.stl"),
        "solid t\nfacet normal 0 0 -1\nouter loop\nvertex 0 0 0\nvertex 0 1 0\nvertex 1 0 0\nendloop\nendfacet\n\
         facet normal 0 -1 0\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 0 1\nendloop\nendfacet\n\
         facet normal 1 1 1\nouter loop\nvertex 1 0 0\nvertex 0 1 0\nvertex 0 0 1\nendloop\nendfacet\nendsolid t\n",
    )
    .unwrap();
    std::fs::write(
        d.join("scans/tetra.ply"),
        "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\n\
         element face 4\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n\
         3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n",
    )
    .unwrap();
    // a glTF triangle with its buffer in a file of its own
    let positions: Vec<u8> = [0f32, 0., 0., 1., 0., 0., 0., 1., 0.].iter().flat_map(|f| f.to_le_bytes()).collect();
    std::fs::write(d.join("duck/tri.bin"), &positions).unwrap();
    std::fs::write(
        d.join("duck/Tri.gltf"),
        r#"{"asset":{"version":"2.0"},"scene":0,"scenes":[{"nodes":[0]}],"nodes":[{"mesh":0}],
        "meshes":[{"primitives":[{"attributes":{"POSITION":0}}]}],
        "accessors":[{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3","min":[0,0,0],"max":[1,1,0]}],
        "bufferViews":[{"buffer":0,"byteLength":36}],"buffers":[{"byteLength":36,"uri":"tri.bin"}]}"#,
    )
    .unwrap();
    std::fs::write(d.join("broken.obj"), "v 0 0 0\nf 1 2 3\n").unwrap();
    std::fs::write(d.join("notes.txt"), "not a model").unwrap();
    #[cfg(unix)]
    std::os::unix::fs::symlink("..", d.join("scans/loop")).unwrap();
    d
}

/// Every file under `root`, by path relative to it, with its bytes.
fn tree(root: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
    fn walk(root: &Path, d: &Path, out: &mut BTreeMap<PathBuf, Vec<u8>>) {
        for e in std::fs::read_dir(d).unwrap().flatten() {
            let p = e.path();
            if p.is_dir() {
                walk(root, &p, out);
            } else {
                out.insert(p.strip_prefix(root).unwrap().to_path_buf(), std::fs::read(&p).unwrap());
            }
        }
    }
    let mut out = BTreeMap::new();
    if root.exists() {
        walk(root, root, &mut out);
    }
    out
}

fn rgba(path: &Path) -> image::RgbaImage {
    image::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display())).into_rgba8()
}

#[test]
fn batch_renders_one_image_per_model_names_the_broken_one_and_exits_1() {
    let d = models("batch");
    let out = d.parent().unwrap().join("out");
    let manifest = d.parent().unwrap().join("manifest.jsonl");
    let r = phong(&["batch", s(&d), "-o", s(&out), "--size", "80x60", "--jobs", "2", "--manifest", s(&manifest)]);
    assert_eq!(r.status.code(), Some(1), "a broken file makes the batch fail");
    let stderr = String::from_utf8_lossy(&r.stderr);
    assert!(stderr.contains("broken.obj:2: face index 2 is out of range"), "{stderr}");
    assert!(stderr.contains("batch: 4 rendered, 0 skipped, 1 failed"), "{stderr}");
    let images = tree(&out);
    let names: Vec<&str> = images.keys().map(|p| p.to_str().unwrap()).collect();
    assert_eq!(names, ["cube.obj.png", "duck/Tri.gltf.png", "scans/tetra.ply.png", "tetra.stl.png"]);
    for (name, bytes) in &images {
        let image = image::load_from_memory(bytes).unwrap();
        assert_eq!((image.width(), image.height()), (80, 60), "{}", name.display());
    }
    // each image is the one `phong render` writes
    let one = d.parent().unwrap().join("one.png");
    ok(&phong(&["render", s(&d.join("cube.obj")), "-o", s(&one), "--size", "80x60"]));
    assert_eq!(std::fs::read(&one).unwrap(), images[Path::new("cube.obj.png")]);
    // the manifest: one JSON line per input
    let lines: Vec<serde_json::Value> =
        std::fs::read_to_string(&manifest).unwrap().lines().map(|l| serde_json::from_str(l).unwrap()).collect();
    assert_eq!(lines.len(), 5);
    let failed: Vec<_> = lines.iter().filter(|l| l["status"] == "failed").collect();
    assert_eq!(failed.len(), 1);
    assert!(failed[0]["input"].as_str().unwrap().ends_with("broken.obj"));
    assert!(failed[0]["error"].as_str().unwrap().contains("face index"));
    let cube = lines.iter().find(|l| l["input"].as_str().unwrap().ends_with("cube.obj")).unwrap();
    assert_eq!((cube["status"].as_str(), cube["triangles"].as_u64()), (Some("rendered"), Some(12)));
    assert!(cube["milliseconds"].as_f64().unwrap() > 0.0);

    // --skip-existing keeps the images newer than their models
    std::fs::remove_file(d.join("broken.obj")).unwrap();
    let r = phong(&["batch", s(&d), "-o", s(&out), "--size", "80x60", "--skip-existing"]);
    ok(&r);
    assert!(String::from_utf8_lossy(&r.stderr).contains("batch: 0 rendered, 4 skipped, 0 failed"));
    assert_eq!(tree(&out), images);
}

#[test]
fn two_shards_split_a_batch_disjointly_and_completely() {
    let d = models("shards");
    std::fs::remove_file(d.join("broken.obj")).unwrap();
    let root = d.parent().unwrap();
    ok(&phong(&["batch", s(&d), "-o", s(&root.join("all")), "--size", "40x30"]));
    let all = tree(&root.join("all"));
    let mut union = BTreeMap::new();
    for k in 0..2 {
        let out = root.join(format!("s{k}"));
        let r = phong(&["batch", s(&d), "-o", s(&out), "--size", "40x30", "--shard", &format!("{k}/2")]);
        ok(&r);
        assert!(String::from_utf8_lossy(&r.stderr).contains(&format!("shard {k}/2 (from --shard)")));
        let part = tree(&out);
        assert!(!part.is_empty());
        for (name, bytes) in part {
            assert!(union.insert(name.clone(), bytes).is_none(), "{} rendered twice", name.display());
        }
    }
    assert_eq!(union, all, "the shards together are the whole batch, byte for byte");
    // a Slurm job array's index, from the environment
    let out = root.join("slurm");
    let r = Command::new(env!("CARGO_BIN_EXE_phong"))
        .args(["batch", s(&d), "-o", s(&out), "--size", "40x30"])
        .env("SLURM_ARRAY_TASK_ID", "1")
        .env("SLURM_ARRAY_TASK_COUNT", "2")
        .output()
        .unwrap();
    ok(&r);
    assert!(String::from_utf8_lossy(&r.stderr).contains("shard 1/2 (from SLURM_ARRAY_TASK_ID)"));
    assert_eq!(tree(&out), tree(&root.join("s1")));
}

#[test]
fn named_views_equal_their_angles_and_the_look_options_show() {
    let d = models("views");
    let cube = d.join("cube.obj");
    let img = |name: &str, extra: &[&str]| -> PathBuf {
        let out = d.join(name);
        let mut args = vec!["render", s(&cube), "-o", s(&out), "--size", "64x48"];
        args.extend_from_slice(extra);
        ok(&phong(&args));
        out
    };
    let right = std::fs::read(img("right.png", &["--view", "right"])).unwrap();
    let angles = std::fs::read(img("angles.png", &["--azimuth", "90", "--elevation", "0"])).unwrap();
    let top = std::fs::read(img("top.png", &["--view", "top"])).unwrap();
    assert_eq!(right, angles);
    assert_ne!(right, top);
    let red = rgba(&img("red.png", &["--background", "#ff0000"]));
    assert_eq!(red.get_pixel(0, 0).0, [255, 0, 0, 255]);
    let green = rgba(&img("green.png", &["--color", "0,1,0", "--light-dir", "0,0,1", "--view", "front"]));
    let centre = green.get_pixel(32, 24).0;
    assert!(centre[1] > 100 && centre[0] < 60 && centre[2] < 60, "m_d green: {centre:?}");
    // zoom out: the cube covers less of the image (at zoom 1 it fills 90 %
    // of it, so zooming in is cut by the image's edges)
    let covered = |i: &image::RgbaImage| i.pixels().filter(|p| p.0 != [26, 26, 26, 255]).count();
    let far = rgba(&img("far.png", &["--zoom", "0.5"]));
    let plain = rgba(&img("plain.png", &[]));
    assert!(covered(&plain) > 3 * covered(&far), "{} {}", covered(&plain), covered(&far));
    // a transparent background: alpha 0 where nothing is drawn, 255 on the model
    let clear = rgba(&img("clear.png", &["--transparent"]));
    assert_eq!(clear.get_pixel(0, 0).0, [0, 0, 0, 0]);
    assert_eq!(clear.get_pixel(32, 24).0[3], 255);
    let edges = rgba(&img("clear4.png", &["--transparent", "--samples", "4"]));
    assert!(edges.pixels().any(|p| p.0[3] > 0 && p.0[3] < 255), "multisampled edges are partly transparent");
    for bad in [
        &["--view", "sideways"][..],
        &["--view", "top", "--azimuth", "3"],
        &["--elevation", "91"],
        &["--zoom", "0"],
        &["--background", "#12"],
        &["--size", "10by10"],
        &["--up", "w"],
        &["--light-dir", "0,0,0"],
    ] {
        let mut args = vec!["render", s(&cube), "-o", "never.png"];
        args.extend_from_slice(bad);
        let r = phong(&args);
        assert_eq!(r.status.code(), Some(1), "{bad:?}");
        let e = String::from_utf8_lossy(&r.stderr);
        assert!(e.starts_with(&format!("phong: {}", bad[0])) && e.lines().count() == 1, "{bad:?}: {e}");
    }
}

#[test]
fn a_thumbnail_is_square_and_transparent() {
    let d = models("thumbnail");
    let out = d.join("t.png");
    ok(&phong(&["thumbnail", s(&d.join("duck/Tri.gltf")), s(&out), "--size", "48"]));
    let t = rgba(&out);
    assert_eq!(t.dimensions(), (48, 48));
    assert_eq!(t.get_pixel(0, 0).0[3], 0);
    assert!(t.pixels().any(|p| p.0[3] == 255));
}

#[test]
fn a_turntable_is_an_animation_of_n_frames_or_a_folder_its_shards_assemble() {
    let d = models("turntable");
    let cube = d.join("cube.obj");
    let gif = d.join("t.gif");
    ok(&phong(&["turntable", s(&cube), "-o", s(&gif), "--frames", "12", "--size", "160x120"]));
    let decoder =
        image::codecs::gif::GifDecoder::new(std::io::BufReader::new(std::fs::File::open(&gif).unwrap())).unwrap();
    let frames = image::AnimationDecoder::into_frames(decoder).collect_frames().unwrap();
    assert_eq!(frames.len(), 12);
    assert!(frames.iter().all(|f| f.buffer().dimensions() == (160, 120)));
    assert_ne!(frames[0].buffer(), frames[3].buffer(), "the camera turns");
    // an animated PNG: acTL says 12 frames
    let apng = d.join("t.png");
    ok(&phong(&["turntable", s(&cube), "-o", s(&apng), "--frames", "12", "--size", "40x30"]));
    let bytes = std::fs::read(&apng).unwrap();
    let actl = bytes.windows(4).position(|w| w == b"acTL").expect("an acTL chunk");
    assert_eq!(u32::from_be_bytes(bytes[actl + 4..actl + 8].try_into().unwrap()), 12);
    // a folder, whole or in two shards, then assembled
    let whole = d.join("whole");
    ok(&phong(&["turntable", s(&cube), "-o", s(&whole), "--frames", "6", "--size", "40x30"]));
    let parts = d.join("parts");
    for k in ["0/2", "1/2"] {
        ok(&phong(&["turntable", s(&cube), "-o", s(&parts), "--frames", "6", "--size", "40x30", "--shard", k]));
    }
    let frames = tree(&whole);
    assert_eq!(frames.len(), 6);
    assert!(frames.contains_key(Path::new("frame-0005.png")));
    assert_eq!(tree(&parts), frames);
    let assembled = d.join("a.gif");
    ok(&phong(&["turntable", "--assemble", s(&parts), "-o", s(&assembled)]));
    let decoder =
        image::codecs::gif::GifDecoder::new(std::io::BufReader::new(std::fs::File::open(&assembled).unwrap())).unwrap();
    assert_eq!(image::AnimationDecoder::into_frames(decoder).count(), 6);
    // a shard of a GIF cannot be: the frames must go to a folder
    let r = phong(&["turntable", s(&cube), "-o", s(&d.join("x.gif")), "--shard", "0/2"]);
    assert_eq!(r.status.code(), Some(1));
    assert!(!d.join("x.gif").exists());
}

/// A FIFO named like a model (in a folder, or given itself) is skipped with
/// a line naming it and counted; reading it would block for ever.
#[cfg(unix)]
#[test]
fn batch_skips_a_fifo_named_like_a_model_with_a_line() {
    let d = dir("fifo");
    std::fs::create_dir_all(d.join("in")).unwrap();
    std::fs::write(d.join("in/cube.obj"), CUBE).unwrap();
    let fifo = d.join("in/pipe.obj");
    let c = std::ffi::CString::new(s(&fifo)).unwrap();
    assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o644) }, 0);
    for input in [d.join("in"), fifo.clone()] {
        let out = d.join("out");
        let r = phong(&["batch", s(&input), s(&d.join("in/cube.obj")), "-o", s(&out), "--size", "32x32"]);
        ok(&r);
        let err = String::from_utf8_lossy(&r.stderr);
        assert!(err.contains(&format!("{}: skipped: not a regular file (a FIFO)", fifo.display())), "{err}");
        assert!(err.contains("1 rendered, 1 skipped, 0 failed"), "{err}");
        assert!(out.join("cube.obj.png").is_file() && !out.join("pipe.obj.png").exists());
    }
}
