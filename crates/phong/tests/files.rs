//! The loaders read through `load::Files`: files held in memory by name (a
//! web page's dropped files) load and render exactly as the same files on
//! disk, and a file that is missing among them is named.

use std::path::Path;

use phong::load::{self, Files, InMemory};
use phong::{Limits, RenderOptions};

const TETRA: &str = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nvt 0 0\nvt 1 0\nvt 0 1\n\
    f 1/1 3/3 2/2\nf 1/1 2/2 4/3\nf 1/1 4/3 3/3\nf 2/2 3/3 4/1\n";

/// A folder with a scene, an OBJ, a PNG texture and a glTF with its buffer.
fn folder(name: &str) -> std::path::PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join("files").join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    std::fs::write(d.join("t.obj"), TETRA).unwrap();
    let img = image::RgbImage::from_fn(4, 4, |x, y| image::Rgb([(x * 60) as u8, (y * 60) as u8, 200]));
    img.save(d.join("tex.png")).unwrap();
    let positions: Vec<u8> = [0f32, 0., 0., 1., 0., 0., 0., 1., 0.].iter().flat_map(|f| f.to_le_bytes()).collect();
    std::fs::write(d.join("tri.bin"), positions).unwrap();
    std::fs::write(
        d.join("tri.gltf"),
        r#"{"asset":{"version":"2.0"},"scene":0,"scenes":[{"nodes":[0]}],"nodes":[{"mesh":0}],
        "meshes":[{"primitives":[{"attributes":{"POSITION":0}}]}],
        "accessors":[{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3","min":[0,0,0],"max":[1,1,0]}],
        "bufferViews":[{"buffer":0,"byteLength":36}],"buffers":[{"byteLength":36,"uri":"tri.bin"}]}"#,
    )
    .unwrap();
    std::fs::write(
        d.join("s.toml"),
        "[output]\nwidth = 48\nheight = 32\n[camera]\neye = [2, 1.5, 2.5]\ntarget = [0.3, 0.3, 0.3]\n\
         [[object]]\nmesh = \"t.obj\"\ndiffuse_texture = \"tex.png\"\n\
         [[object]]\nmesh = \"tri.gltf\"\n[[light]]\ndirection = [1, 1, 1]\n",
    )
    .unwrap();
    d
}

/// The folder's files by name alone, as a browser hands them over.
fn in_memory(d: &Path) -> InMemory {
    let mut files = InMemory::new();
    for name in ["s.toml", "t.obj", "tex.png", "tri.gltf", "tri.bin"] {
        files.insert(name, std::fs::read(d.join(name)).unwrap());
    }
    files
}

#[test]
fn files_in_memory_render_as_the_same_files_on_disk() {
    let d = folder("disk");
    let limits = Limits::default();
    let options = RenderOptions::default();
    let disk = load::scene_from(&d.join("s.toml"), &load::FileSystem, &limits).unwrap();
    let memory = load::scene_from(Path::new("s.toml"), &in_memory(&d), &limits).unwrap();
    assert_eq!(phong::render(&disk, &options), phong::render(&memory, &options));
    for mesh in ["t.obj", "tri.gltf"] {
        let disk = load::mesh_scene_from(&d.join(mesh), &load::FileSystem, 40, 30, &limits, Default::default());
        let memory = load::mesh_scene_from(Path::new(mesh), &in_memory(&d), 40, 30, &limits, Default::default());
        assert_eq!(phong::render(&disk.unwrap(), &options), phong::render(&memory.unwrap(), &options), "{mesh}");
    }
}

#[test]
fn a_file_missing_from_memory_is_named_and_limits_hold() {
    let d = folder("missing");
    let mut files = in_memory(&d);
    files.insert("tri.bin", Vec::new());
    let mut only_gltf = InMemory::new();
    only_gltf.insert("tri.gltf", std::fs::read(d.join("tri.gltf")).unwrap());
    let e = load::mesh_from(Path::new("tri.gltf"), &only_gltf, &Limits::default()).unwrap_err().to_string();
    assert!(e.contains("buffer 0") && e.contains("tri.bin") && e.contains("not among the files given"), "{e}");
    let e = load::mesh_from(Path::new("tri.gltf"), &files, &Limits::default()).unwrap_err().to_string();
    assert!(e.contains("buffer 0 holds 0 bytes"), "{e}");
    // a file over the byte limit is refused from memory too
    let small = Limits { file_bytes: 10, ..Limits::default() };
    let e = load::mesh_from(Path::new("t.obj"), &in_memory(&d), &small).unwrap_err().to_string();
    assert!(e.contains("file-bytes"), "{e}");
    assert_eq!(in_memory(&d).len(Path::new("folder/t.obj")), Some(TETRA.len() as u64), "found by file name");
}

#[test]
fn a_gltf_file_requiring_an_unsupported_extension_is_refused_naming_it() {
    let d = folder("extension");
    let text = std::fs::read_to_string(d.join("tri.gltf")).unwrap().replacen(
        r#"{"asset":{"version":"2.0"},"#,
        r#"{"asset":{"version":"2.0"},"extensionsUsed":["KHR_draco_mesh_compression"],"extensionsRequired":["KHR_draco_mesh_compression"],"#,
        1,
    );
    let mut files = in_memory(&d);
    files.insert("tri.gltf", text.into_bytes());
    let e = load::mesh_from(Path::new("tri.gltf"), &files, &Limits::default()).unwrap_err().to_string();
    assert!(e.contains("requires the glTF extension KHR_draco_mesh_compression"), "{e}");
}

#[test]
fn gltf_points_and_lines_are_counted_not_drawn() {
    let d = folder("lines");
    let text = std::fs::read_to_string(d.join("tri.gltf")).unwrap();
    let with_lines = text.replacen(
        r#""primitives":[{"attributes":{"POSITION":0}}]"#,
        r#""primitives":[{"attributes":{"POSITION":0}},{"attributes":{"POSITION":0},"mode":1},{"attributes":{"POSITION":0},"mode":0}]"#,
        1,
    );
    let only_lines = text.replacen(
        r#""primitives":[{"attributes":{"POSITION":0}}]"#,
        r#""primitives":[{"attributes":{"POSITION":0},"mode":1}]"#,
        1,
    );
    let mut files = in_memory(&d);
    files.insert("tri.gltf", with_lines.into_bytes());
    let scene = load::mesh_scene_from(Path::new("tri.gltf"), &files, 40, 30, &Limits::default(), Default::default());
    let scene = scene.unwrap();
    assert_eq!(scene.objects.len(), 1, "the triangles drawn");
    assert_eq!(scene.notes, ["tri.gltf: 1 LINES primitive, 1 POINTS primitive not drawn (phong draws triangles only)"]);
    files.insert("tri.gltf", only_lines.into_bytes());
    let e = load::mesh_from(Path::new("tri.gltf"), &files, &Limits::default()).unwrap_err().to_string();
    assert!(e.contains("no triangles in the default scene (only 1 LINES primitive, which phong does not draw)"), "{e}");
}
