//! Inputs the fuzzers found crashing phong (`tests/regressions/`), each kept
//! after its fix: every one must now load to a result, an error or a mesh,
//! without a panic.

use std::path::Path;

#[test]
fn every_crash_the_fuzzers_found_is_fixed() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/regressions");
    let mut n = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        n += 1;
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        let result = std::panic::catch_unwind(|| {
            if name.ends_with(".png") || name.ends_with(".jpg") {
                phong::load::texture(&path).map(|_| ()).err().map(|e| e.to_string())
            } else if name.ends_with(".toml") {
                let text = std::fs::read_to_string(&path).unwrap_or_default();
                phong::scene::file::parse(&text, &path).map(|_| ()).err().map(|e| e.to_string())
            } else {
                match phong::load::mesh_scene(&path, 32, 24) {
                    Ok(scene) => {
                        let _ = phong::render(&scene, &phong::RenderOptions::default());
                        None
                    }
                    Err(e) => Some(e.to_string()),
                }
            }
        });
        let err = result.unwrap_or_else(|_| panic!("{name} still panics"));
        if let Some(e) = err {
            assert!(!e.contains('\n'), "{name}: {e}");
        }
    }
    assert!(n >= 1);
}
