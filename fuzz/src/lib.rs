//! Shared by the fuzz targets: the loaders read files, so each input is
//! written to a file of the right name first (in memory, under /dev/shm
//! where there is one), exactly as a user's file would reach them.

use std::path::PathBuf;

/// Writes `data` to this process's scratch file named `name` and returns
/// its path.
pub fn scratch(name: &str, data: &[u8]) -> PathBuf {
    let dir = if std::path::Path::new("/dev/shm").is_dir() { PathBuf::from("/dev/shm") } else { std::env::temp_dir() };
    let dir = dir.join(format!("phong-fuzz-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("scratch folder");
    let path = dir.join(name);
    std::fs::write(&path, data).expect("scratch file");
    path
}

/// Loads a mesh file and, when it loads, renders it small: what
/// `phong render MESH` does.
pub fn load_and_render(name: &str, data: &[u8]) {
    let path = scratch(name, data);
    if let Ok(scene) = phong::load::mesh_scene(&path, 32, 24) {
        let _ = phong::render(&scene, &phong::RenderOptions::default());
    }
}

/// Reads `data` as an OBJ file's MTL library (an OBJ that names it and
/// uses each material it defines, and one it does not) and renders it.
pub fn load_mtl(data: &[u8]) {
    let mtl = scratch("input.mtl", data);
    let names: Vec<String> = phong::load::mtl::parse(&mtl, data)
        .map(|m| m.into_iter().map(|m| m.name).take(8).collect())
        .unwrap_or_default();
    let mut obj = String::from("mtllib input.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\n");
    for name in names.iter().chain([&"not-defined".to_string()]) {
        obj += &format!("usemtl {name}\nf 1/1 2/2 3/3\n");
    }
    load_and_render("input.obj", obj.as_bytes());
}
