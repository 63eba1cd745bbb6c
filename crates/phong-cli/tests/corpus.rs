//! The bad-input corpus (`tests/corpus/`, made by `scripts/make-corpus.py`):
//! every file is refused with a one-line error naming it and saying what is
//! wrong, exit status 1, within 10 s and 2 GiB of address space, and no
//! output file. Plus the interrupted render: SIGINT while the image is
//! being written leaves no temporary file and the old output as it was.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn corpus() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/corpus")
}

fn out_dir(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join("corpus").join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Runs `phong ARGS` in `cwd` with a 2 GiB address-space limit; kills it
/// after `timeout`. Returns (exit code, stderr), or `None` on a timeout.
fn run_limited(cwd: &Path, args: &[&str], timeout: Duration) -> Option<(Option<i32>, String)> {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_phong"));
    cmd.current_dir(cwd).args(args).stdout(Stdio::null()).stderr(Stdio::piped());
    #[cfg(unix)]
    unsafe {
        use std::os::unix::process::CommandExt;
        cmd.pre_exec(|| {
            let limit = libc::rlimit { rlim_cur: 2 << 30, rlim_max: 2 << 30 };
            if libc::setrlimit(libc::RLIMIT_AS, &limit) != 0 {
                return Err(std::io::Error::last_os_error());
            }
            Ok(())
        });
    }
    let mut child = cmd.spawn().expect("phong starts");
    let start = Instant::now();
    loop {
        if let Some(status) = child.try_wait().expect("wait") {
            let mut err = String::new();
            use std::io::Read;
            child.stderr.take().unwrap().read_to_string(&mut err).unwrap();
            return Some((status.code(), err));
        }
        if start.elapsed() > timeout {
            let _ = child.kill();
            let _ = child.wait();
            return None;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
}

#[test]
fn every_corpus_file_is_refused_with_a_one_line_error() {
    let dir = corpus();
    let out = out_dir("refused");
    let table = std::fs::read_to_string(dir.join("expected.tsv")).unwrap();
    let mut failures = Vec::new();
    let mut cases = 0;
    for line in table.lines().filter(|l| !l.starts_with('#') && !l.trim().is_empty()) {
        let mut cols = line.split('\t');
        let (file, says) = (cols.next().unwrap(), cols.next().unwrap_or(""));
        let extra: Vec<&str> = cols.next().unwrap_or("").split_whitespace().collect();
        cases += 1;
        let png = out.join(format!("{file}.png"));
        let mut args = vec!["render", file, "-o", png.to_str().unwrap()];
        args.extend(&extra);
        let Some((code, err)) = run_limited(&dir, &args, Duration::from_secs(10)) else {
            failures.push(format!("{file}: still running after 10 s"));
            continue;
        };
        let err = err.trim_end();
        let problems = [
            (code != Some(1), format!("exit status {code:?}, expected 1")),
            (err.lines().count() != 1, "not one line".into()),
            // the file at fault first; a file a scene names is followed by the scene
            (!err.starts_with("phong: ") || !err.contains(file), "does not name the file".into()),
            (!err.contains(says), format!("does not say `{says}`")),
            (err.contains("panicked") || err.contains("internal error"), "a panic".into()),
            (png.exists(), "an output file was written".into()),
        ];
        for (bad, why) in problems {
            if bad {
                failures.push(format!("{file}: {why}: {err}"));
            }
        }
    }
    assert!(cases >= 50, "only {cases} corpus cases");
    assert!(failures.is_empty(), "{} of {cases} cases failed:\n{}", failures.len(), failures.join("\n"));
}

#[cfg(unix)]
#[test]
fn a_file_name_that_is_not_utf8_is_named_in_the_error() {
    use std::os::unix::ffi::OsStrExt;
    let d = out_dir("non-utf8");
    let name = std::ffi::OsStr::from_bytes(b"bad-\xff-name.obj");
    std::fs::write(d.join(name), "v 0 0 0\nf 1 2 3\n").unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_phong"))
        .current_dir(&d)
        .arg("render")
        .arg(name)
        .args(["-o", "out.png"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.starts_with("phong: bad-\u{fffd}-name.obj:"), "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    assert!(!d.join("out.png").exists());
}

#[cfg(unix)]
#[test]
fn an_interrupted_render_leaves_the_old_output_and_no_temporary_file() {
    let d = out_dir("sigint");
    std::fs::write(d.join("out.png"), b"the old image").unwrap();
    // big enough that writing the PNG takes a while
    let mut child = Command::new(env!("CARGO_BIN_EXE_phong"))
        .current_dir(&d)
        .args(["demo", "-o", "out.png", "--width", "12000", "--height", "9000"])
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let is_temp = |e: &std::fs::DirEntry| e.file_name().to_string_lossy().ends_with(".tmp");
    let start = Instant::now();
    let mut saw_temp = false;
    while start.elapsed() < Duration::from_secs(60) {
        if std::fs::read_dir(&d).unwrap().flatten().any(|e| is_temp(&e)) {
            saw_temp = true;
            break;
        }
        if child.try_wait().unwrap().is_some() {
            break;
        }
        std::thread::sleep(Duration::from_millis(1));
    }
    unsafe { libc::kill(child.id() as libc::pid_t, libc::SIGINT) };
    let status = child.wait().unwrap();
    assert!(saw_temp, "the render ended before its temporary file was seen ({status:?})");
    assert_eq!(status.code(), Some(130), "{status:?}");
    let left: Vec<_> = std::fs::read_dir(&d).unwrap().flatten().map(|e| e.file_name()).collect();
    assert_eq!(left, vec![std::ffi::OsString::from("out.png")], "left behind: {left:?}");
    assert_eq!(std::fs::read(d.join("out.png")).unwrap(), b"the old image");
}

#[cfg(unix)]
#[test]
fn a_fifo_or_a_device_as_a_mesh_is_refused_without_waiting_or_reading_forever() {
    let d = out_dir("special-files");
    let fifo = d.join("pipe.obj");
    let c = std::ffi::CString::new(fifo.to_str().unwrap()).unwrap();
    assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o644) }, 0, "mkfifo");
    std::os::unix::fs::symlink("/dev/zero", d.join("zero.obj")).unwrap();
    std::fs::write(
        d.join("z.gltf"),
        r#"{"asset":{"version":"2.0"},"buffers":[{"byteLength":4,"uri":"file:///dev/zero"}]}"#,
    )
    .unwrap();
    for name in ["pipe.obj", "zero.obj", "z.gltf"] {
        let Some((code, err)) = run_limited(&d, &["render", name, "-o", "out.png"], Duration::from_secs(10)) else {
            panic!("{name}: still running after 10 s");
        };
        assert_eq!(code, Some(1), "{name}: {err}");
        assert!(err.contains("not a regular file") && err.trim_end().lines().count() == 1, "{name}: {err}");
    }
    assert!(!d.join("out.png").exists());
}
