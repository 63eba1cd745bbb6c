//! The `phong` program end to end: each command, and the documented error
//! for each kind of bad input, with no output file after a failure.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn phong(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_phong")).args(args).output().expect("runs")
}

fn dir(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join("cli").join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// Width and height from a PNG's IHDR chunk.
fn png_size(path: &Path) -> (u32, u32) {
    let b = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert_eq!(&b[..8], b"\x89PNG\r\n\x1a\n", "{} is not a PNG", path.display());
    let be = |o: usize| u32::from_be_bytes([b[o], b[o + 1], b[o + 2], b[o + 3]]);
    (be(16), be(20))
}

const TETRA: &str = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n";

/// A scene file with one tetrahedron; `extra` is appended.
fn scene_dir(name: &str, extra: &str) -> PathBuf {
    let d = dir(name);
    std::fs::write(d.join("t.obj"), TETRA).unwrap();
    let scene = format!(
        "[output]\nwidth = 64\nheight = 48\n[camera]\neye = [2, 1.5, 2.5]\ntarget = [0.3, 0.3, 0.3]\n\
         [[object]]\nmesh = \"t.obj\"\n[[light]]\ndirection = [1, 1, 1]\n{extra}"
    );
    std::fs::write(d.join("s.toml"), scene).unwrap();
    d
}

#[test]
fn demo_renders_without_any_file() {
    let d = dir("demo");
    let out = d.join("demo.png");
    let r = phong(&["demo", "-o", s(&out), "--width", "160", "--height", "90"]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    assert_eq!(png_size(&out), (160, 90));
}

#[test]
fn render_a_scene_and_override_its_size() {
    let d = scene_dir("render", "");
    let out = d.join("o.png");
    let r = phong(&["render", s(&d.join("s.toml")), "-o", s(&out), "--threads", "1"]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    assert_eq!(png_size(&out), (64, 48));
    let r = phong(&["render", s(&d.join("s.toml")), "-o", s(&out), "--width", "30", "--height", "20"]);
    assert!(r.status.success());
    assert_eq!(png_size(&out), (30, 20));
    let r = phong(&["render", s(&d.join("s.toml")), "-o", s(&out), "--terms", "specular,emissive"]);
    assert!(r.status.success());
}

#[test]
fn the_output_does_not_depend_on_the_thread_count_or_the_run() {
    let d = scene_dir("threads", "");
    let runs = [("a.png", "1"), ("b.png", "2"), ("c.png", "1"), ("d.png", "3"), ("e.png", "2")];
    for (out, t) in runs {
        let r = phong(&["render", s(&d.join("s.toml")), "-o", s(&d.join(out)), "--threads", t]);
        assert!(r.status.success());
    }
    let first = std::fs::read(d.join("a.png")).unwrap();
    for (out, t) in runs {
        assert!(std::fs::read(d.join(out)).unwrap() == first, "{out} ({t} threads) differs");
    }
}

#[test]
fn render_a_mesh_alone() {
    let d = dir("mesh");
    std::fs::write(d.join("t.obj"), TETRA).unwrap();
    let out = d.join("m.png");
    let r = phong(&["render", s(&d.join("t.obj")), "-o", s(&out), "--width", "80", "--height", "60"]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    assert_eq!(png_size(&out), (80, 60));
}

#[test]
fn compare_makes_a_three_panel_sheet_and_the_extension_flags_render() {
    let d = scene_dir("compare", "");
    let out = d.join("sheet.png");
    let r = phong(&["compare", s(&d.join("s.toml")), "-o", s(&out)]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    assert_eq!(png_size(&out).0, 3 * 64);
    let plain = d.join("plain.png");
    assert!(phong(&["render", s(&d.join("s.toml")), "-o", s(&plain)]).status.success());
    for flags in [
        &["--shading", "gouraud"][..],
        &["--shading", "flat"],
        &["--samples", "4"],
        &["--filter", "trilinear", "--samples", "8"],
    ] {
        let (o, input) = (d.join("o.png"), d.join("s.toml"));
        let mut args = vec!["render", s(&input), "-o", s(&o)];
        args.extend(flags);
        let r = phong(&args);
        assert!(r.status.success(), "{flags:?}: {}", String::from_utf8_lossy(&r.stderr));
        assert_eq!(png_size(&o), (64, 48));
        if flags[0] != "--filter" {
            assert_ne!(std::fs::read(&o).unwrap(), std::fs::read(&plain).unwrap(), "{flags:?} changed nothing");
        }
    }
    let r = phong(&["render", s(&d.join("s.toml")), "-o", s(&d.join("x.png")), "--samples", "3"]);
    assert_eq!(r.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&r.stderr).contains("--samples 3: expected 1, 2, 4 or 8"));
}

#[test]
fn the_extension_keys_are_read_and_bad_values_named() {
    let d = scene_dir(
        "extension-keys",
        "[[light]]\nkind = \"point\"\nposition = [1, 2, 1]\nquadratic = 0.5\n\
         [[light]]\nkind = \"spot\"\nposition = [0, 2, 0]\ndirection = [0, -1, 0]\nouter_deg = 40\n",
    );
    let scene = std::fs::read_to_string(d.join("s.toml")).unwrap();
    let with_object_keys = scene.replace(
        "mesh = \"t.obj\"\n",
        "mesh = \"t.obj\"\nshading = \"flat\"\nspecular_model = \"blinn-phong\"\ngate_specular = true\n\
         cull = \"back\"\ntwo_sided = true\nfilter = \"trilinear\"\n",
    );
    let with_output_keys = with_object_keys
        .replace("height = 48\n", "height = 48\nsamples = 4\ncolor = \"srgb\"\nexposure = 2.0\ntone_map = \"aces\"\n");
    std::fs::write(d.join("x.toml"), &with_output_keys).unwrap();
    let r = phong(&["render", s(&d.join("x.toml")), "-o", s(&d.join("x.png"))]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    for (from, to, says) in [
        ("tone_map = \"aces\"", "tone_map = \"filmic\"", "[output] tone_map: unknown value \"filmic\""),
        ("samples = 4", "samples = 3", "[output] samples: 3 is not a sample count"),
        ("cull = \"back\"", "cull = \"both\"", "cull: unknown value \"both\""),
        ("outer_deg = 40", "outer_deg = 120", "outer_deg: 120 is out of range"),
        ("quadratic = 0.5", "quadratic = -1", "quadratic: -1 is out of range"),
        ("kind = \"point\"\n", "kind = \"point\"\ndirection = [1, 0, 0]\n", "direction: is not used by a point light"),
    ] {
        assert!(with_output_keys.contains(from), "{from}");
        std::fs::write(d.join("bad.toml"), with_output_keys.replace(from, to)).unwrap();
        let r = phong(&["render", s(&d.join("bad.toml")), "-o", s(&d.join("bad.png"))]);
        let err = String::from_utf8_lossy(&r.stderr);
        assert_eq!(r.status.code(), Some(1), "{to}: {err}");
        assert!(err.contains(says), "{to}: got {err}");
        assert!(!d.join("bad.png").exists());
    }
}

#[test]
fn terms_makes_a_five_panel_sheet() {
    let d = scene_dir("terms", "");
    let out = d.join("sheet.png");
    let r = phong(&["terms", s(&d.join("s.toml")), "-o", s(&out)]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let (w, h) = png_size(&out);
    assert_eq!(w, 5 * 64);
    assert!(h > 48, "a label strip below the panels");
}

#[test]
fn bench_prints_one_line_like_the_oracle() {
    let d = scene_dir("bench", "");
    let r = phong(&["bench", s(&d.join("s.toml")), "--frames", "3", "--threads", "2"]);
    assert!(r.status.success());
    let line = String::from_utf8(r.stdout).unwrap();
    assert_eq!(line.lines().count(), 1);
    assert!(line.starts_with("ms_per_frame median="), "{line}");
    assert!(line.trim_end().ends_with("frames=3 threads=2"), "{line}");
    assert!(r.stderr.is_empty(), "nothing on stderr without --phases");
}

#[test]
fn bench_phases_go_to_stderr() {
    let d = scene_dir("bench-phases", "");
    let r = phong(&["bench", s(&d.join("s.toml")), "--frames", "2", "--phases"]);
    assert!(r.status.success());
    assert_eq!(String::from_utf8(r.stdout).unwrap().lines().count(), 1, "stdout stays one line");
    let err = String::from_utf8(r.stderr).unwrap();
    let line = err.trim_end();
    assert!(line.starts_with("phases_ms median shadows="), "{line}");
    // four numbers, each a time in milliseconds, and a count
    let values: Vec<f64> = line.split(' ').skip(2).map(|kv| kv.split('=').nth(1).unwrap().parse().unwrap()).collect();
    assert_eq!(values.len(), 5, "{line}");
    assert!(values.iter().all(|v| v.is_finite() && *v >= 0.0), "{line}");
}

#[test]
fn bench_interactions_keep_the_geometry_only_where_nothing_it_reads_changed() {
    let d = scene_dir("bench-interaction", "");
    let scene = d.join("s.toml");
    let kept = |extra: &[&str]| -> u32 {
        let mut args = vec!["bench", s(&scene), "--frames", "3", "--phases"];
        args.extend_from_slice(extra);
        let r = phong(&args);
        assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
        let err = String::from_utf8(r.stderr).unwrap();
        let k = err.split_whitespace().find_map(|kv| kv.strip_prefix("kept_geometry=")).expect("a count");
        k.parse().unwrap()
    };
    assert_eq!(kept(&["--interaction", "light"]), 3);
    assert_eq!(kept(&["--interaction", "material"]), 3);
    assert_eq!(kept(&["--interaction", "orbit"]), 0);
    assert_eq!(kept(&[]), 0, "a plain bench times whole frames");
}

/// Runs `render` on a bad input: exit status 1, one line on stderr naming
/// `names` and saying `says`, and no output file.
fn refused(d: &Path, input: &Path, names: &str, says: &str) {
    let out = d.join("never.png");
    let r = phong(&["render", s(input), "-o", s(&out)]);
    let err = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(1), "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "one line: {err}");
    assert!(err.contains(names) && err.contains(says), "want `{names}` and `{says}` in: {err}");
    assert!(!out.exists(), "no output after a failure");
    let leftovers: Vec<_> = std::fs::read_dir(d)
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().ends_with(".tmp"))
        .collect();
    assert!(leftovers.is_empty(), "temporary files left: {leftovers:?}");
}

#[test]
fn bad_scene_files_are_refused() {
    let cases = [
        (
            "unknown_key",
            "[[light]]\ndirection = [0, 1, 0]\ncolour = [1, 1, 1]\n",
            "s.toml:13:",
            "unknown field `colour`",
        ),
        ("wrong_type", "[[light]]\ndirection = \"up\"\n", "s.toml:12:", "invalid type"),
        ("out_of_range", "[[light]]\ndirection = [0, 0, 0]\n", "[[light]] #2 direction", "is zero"),
        ("bad_kind", "[[light]]\nkind = \"area\"\ndirection = [0, 1, 0]\n", "[[light]] #2 kind", "unknown kind"),
        (
            "missing_texture",
            "[[object]]\nmesh = \"t.obj\"\ndiffuse_texture = \"nope.png\"\n",
            "nope.png",
            "cannot read the texture",
        ),
        ("missing_mesh", "[[object]]\nmesh = \"nope.obj\"\n", "nope.obj", "cannot read the mesh"),
    ];
    for (name, extra, names, says) in cases {
        let d = scene_dir(name, extra);
        refused(&d, &d.join("s.toml"), names, says);
    }
    // size out of range, via the file and via the flag
    let d = scene_dir("size", "");
    let text = std::fs::read_to_string(d.join("s.toml")).unwrap().replace("width = 64", "width = 20000");
    std::fs::write(d.join("s.toml"), text).unwrap();
    refused(&d, &d.join("s.toml"), "[output] width", "expected 1 ..= 16384");
    let d = scene_dir("flag", "");
    let out = d.join("never.png");
    let r = phong(&["render", s(&d.join("s.toml")), "-o", s(&out), "--width", "0"]);
    assert_eq!(r.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&r.stderr).contains("--width 0"));
    assert!(!out.exists());
    // not a scene at all
    let d = dir("missing_scene");
    refused(&d, &d.join("nothing.toml"), "nothing.toml", "cannot read the scene file");
}

#[test]
fn bad_meshes_are_refused() {
    let cases = [
        ("malformed.obj", "v 0 0 0\nv 1 zero 0\n", "malformed.obj:2:", "malformed `v`"),
        ("index.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n", "index.obj:4:", "out of range"),
        ("empty.obj", "# nothing\n", "empty.obj", "no triangles"),
        ("broken.ply", "ply\nformat binary_little_endian 1.0\nelement vertex 5\n", "broken.ply", "malformed PLY"),
        ("mesh.fbx", "Kaydara", "mesh.fbx", "unknown mesh format"),
    ];
    for (name, text, names, says) in cases {
        let d = dir(name);
        std::fs::write(d.join(name), text).unwrap();
        refused(&d, &d.join(name), names, says);
    }
}

#[test]
fn a_failed_render_leaves_an_existing_output_untouched() {
    let d = scene_dir("untouched", "[[light]]\ndirection = [0, 0, 0]\n");
    let out = d.join("keep.png");
    std::fs::write(&out, b"precious").unwrap();
    let r = phong(&["render", s(&d.join("s.toml")), "-o", s(&out)]);
    assert_eq!(r.status.code(), Some(1));
    assert_eq!(std::fs::read(&out).unwrap(), b"precious");
}

#[test]
fn usage_errors_exit_with_status_2() {
    let r = phong(&["render"]);
    assert_eq!(r.status.code(), Some(2));
    let d = scene_dir("terms_flag", "");
    for t in ["0", "100000"] {
        let r = phong(&["render", s(&d.join("s.toml")), "-o", s(&d.join("x.png")), "--threads", t]);
        assert_eq!(r.status.code(), Some(1));
        assert!(String::from_utf8_lossy(&r.stderr).contains("expected 1 ..= 1024 threads"));
    }
    let r = phong(&["render", s(&d.join("s.toml")), "-o", s(&d.join("x.png")), "--terms", "glow"]);
    assert_eq!(r.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&r.stderr).contains("unknown term `glow`"));
}

#[test]
fn explain_prints_a_table_or_json_and_refuses_a_pixel_outside() {
    let d = scene_dir("explain", "");
    let scene = d.join("s.toml");
    let r = phong(&["explain", s(&scene), "--pixel", "32,24", "--pixel", "0,0"]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let text = String::from_utf8_lossy(&r.stdout);
    assert!(
        text.contains("pixel (32, 24)") && text.contains("r = 2n(n·l) − l") && text.contains("background"),
        "{text}"
    );
    let r = phong(&["explain", s(&scene), "--pixel", "32,24", "--pixel", "0,0", "--json"]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let json: serde_json::Value = serde_json::from_slice(&r.stdout).expect("JSON");
    let [covered, background] = [&json[0], &json[1]];
    assert_eq!(covered["x"], 32);
    assert_eq!(covered["background"], false);
    for field in ["rgb8", "object", "triangle", "position", "normal", "view", "m_d", "emissive", "sum", "lights"] {
        assert!(!covered[field].is_null(), "{field} missing: {covered}");
    }
    assert!(covered["texcoord"].is_null());
    for field in ["l", "r", "n_dot_l", "r_dot_v", "diffuse", "specular", "ambient"] {
        assert!(!covered["lights"][0][field].is_null(), "lights[0].{field} missing");
    }
    assert_eq!(covered["rgb8"], covered["computed_rgb8"]);
    assert_eq!(background["background"], true);
    // the rendered pixel
    let out = d.join("o.png");
    assert!(phong(&["render", s(&scene), "-o", s(&out)]).status.success());
    let r = phong(&["explain", s(&scene), "--pixel", "64,10"]);
    assert_eq!(r.status.code(), Some(1));
    let err = String::from_utf8_lossy(&r.stderr);
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(err.contains("64,10") && err.contains("64×48"), "{err}");
    let r = phong(&["explain", s(&scene), "--pixel", "3"]);
    assert_eq!(r.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&r.stderr).contains("expected X,Y"));
}

#[test]
fn shadows_and_the_ground_render_and_bad_values_are_named() {
    let d = scene_dir(
        "shadows",
        "shadow = \"pcf\"\nshadow_resolution = 512\nshadow_bias = [1.0, 2.0]\n[ground]\nsize = 6.0\ndiffuse = [0.5, 0.5, 0.5]\n",
    );
    // the light from the left, so the shadow falls in view
    let text =
        std::fs::read_to_string(d.join("s.toml")).unwrap().replace("direction = [1, 1, 1]", "direction = [-1, 1, 0.3]");
    std::fs::write(d.join("s.toml"), &text).unwrap();
    let (plain, shadowed) = (d.join("plain.png"), d.join("shadowed.png"));
    let r = phong(&["render", s(&d.join("s.toml")), "-o", s(&shadowed)]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    // the same scene without shadows: another image
    std::fs::write(d.join("none.toml"), text.replace("shadow = \"pcf\"", "shadow = \"none\"")).unwrap();
    assert!(phong(&["render", s(&d.join("none.toml")), "-o", s(&plain)]).status.success());
    assert!(std::fs::read(&plain).unwrap() != std::fs::read(&shadowed).unwrap(), "the shadow shows");
    // a bare mesh with the flags
    let mesh_out = d.join("mesh.png");
    let r =
        phong(&["render", s(&d.join("t.obj")), "--shadow", "hard", "--ground", "--size", "80x60", "-o", s(&mesh_out)]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    assert_eq!(png_size(&mesh_out), (80, 60));
    let r = phong(&["render", s(&d.join("t.obj")), "--shadow", "soft", "-o", s(&d.join("never.png"))]);
    let err = String::from_utf8_lossy(&r.stderr);
    assert_ne!(r.status.code(), Some(0));
    assert!(err.contains("--shadow soft: expected none, hard or pcf"), "{err}");
    for (from, to, says) in [
        ("shadow = \"pcf\"", "shadow = \"soft\"", "[[light]] #1 shadow: unknown value \"soft\""),
        ("shadow_resolution = 512", "shadow_resolution = 100000", "shadow_resolution: 100000 is out of range"),
        ("shadow_bias = [1.0, 2.0]", "shadow_bias = [1.0, -2.0]", "shadow_bias: -2 is out of range"),
        ("size = 6.0", "size = -1.0", "[ground] size: -1 is out of range"),
        ("size = 6.0", "colour = 1", "unknown field `colour`"),
        (
            "[ground]",
            "[[light]]\ndirection = [0, 1, 0]\nshadow = \"hard\"\n[[light]]\ndirection = [0, 1, 1]\nshadow = \"hard\"\n\
             [[light]]\ndirection = [1, 1, 0]\nshadow = \"hard\"\n[[light]]\ndirection = [1, 1, 1]\nshadow = \"hard\"\n[ground]",
            "[[light]] #5 shadow: a light beyond the first 4 that cast shadows",
        ),
    ] {
        assert!(text.contains(from), "{from}");
        std::fs::write(d.join("bad.toml"), text.replace(from, to)).unwrap();
        refused(&d, &d.join("bad.toml"), "bad.toml", says);
    }
}

#[test]
fn backend_gpu_without_an_adapter_says_so_in_one_line() {
    let out = Command::new(env!("CARGO_BIN_EXE_phong"))
        .args(["render", "demo", "--backend", "gpu", "-o", "/nonexistent/never-written.png"])
        .env("PHONG_GPU", "none")
        .output()
        .expect("runs");
    assert_eq!(out.status.code(), Some(1));
    assert_eq!(String::from_utf8_lossy(&out.stderr), "phong: no GPU adapter found (Vulkan tried); use --backend cpu\n");
    // the commands that stay on the CPU say so
    let out = phong(&["explain", "demo", "--pixel", "1,1", "--backend", "gpu"]);
    assert_eq!(out.status.code(), Some(1));
    assert_eq!(
        String::from_utf8_lossy(&out.stderr),
        "phong: --backend gpu: explain runs on the CPU only for now; expected --backend cpu\n"
    );
}
