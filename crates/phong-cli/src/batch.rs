//! `phong batch INPUT... -o OUTDIR`: one image per model, from files and
//! folders walked recursively, rendered in parallel; bad files are named
//! and counted, never the end of the batch.
//!
//! Each worker thread takes the next input, loads it, renders it with its
//! own single-threaded pool (all cores for one worker) and encodes the
//! image; the main thread writes the files (atomically, one at a time, so
//! that an interrupt removes the one being written), the progress bar and
//! the manifest. A model is dropped as soon as its image is encoded, so
//! memory is bounded by the largest models in flight, not the folder.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

use anyhow::{anyhow, bail, Context, Result};

use crate::shard::Shard;
use crate::{CommonArgs, Picture};

/// The extensions a folder is searched for (case-insensitive).
pub const EXTENSIONS: [&str; 6] = ["obj", "gltf", "glb", "stl", "ply", "toml"];

/// One input and the image it gives.
#[derive(Clone, Debug, PartialEq)]
pub struct Job {
    pub input: PathBuf,
    pub output: PathBuf,
}

/// The inputs found: the jobs, sorted by input path; a one-line error for
/// each input that cannot be read (a missing path, an unreadable folder);
/// a note for each symbolic link loop left out.
pub fn jobs(inputs: &[PathBuf], outdir: &Path, extension: &str) -> (Vec<Job>, Vec<String>, Vec<String>, Vec<String>) {
    let mut jobs = Vec::new();
    let mut errors = Vec::new();
    let mut notes = Vec::new();
    // named like a model but not a file (a FIFO, socket or device): reading
    // one could block for ever, so it is skipped, with its line
    let mut skipped = Vec::new();
    let wanted = |p: &Path| {
        p.extension().and_then(|e| e.to_str()).is_some_and(|e| EXTENSIONS.iter().any(|x| e.eq_ignore_ascii_case(x)))
    };
    // OUTDIR/<path relative to the input folder>.png: `Duck.glb` → `Duck.glb.png`
    let output = |rel: &Path| {
        let mut name = rel.as_os_str().to_owned();
        name.push(".");
        name.push(extension);
        outdir.join(name)
    };
    for input in inputs {
        if input.is_dir() {
            // (walkdir follows links and reports a loop instead of entering it)
            for entry in walkdir::WalkDir::new(input).follow_links(true).sort_by_file_name() {
                match entry {
                    Ok(e) if e.file_type().is_file() && wanted(e.path()) => {
                        let rel = e.path().strip_prefix(input).unwrap_or(e.path());
                        jobs.push(Job { input: e.path().to_path_buf(), output: output(rel) });
                    }
                    Ok(e) if !e.file_type().is_dir() && wanted(e.path()) => {
                        skipped.push(format!(
                            "{}: skipped: not a regular file ({})",
                            e.path().display(),
                            kind(&e.file_type())
                        ));
                    }
                    Ok(_) => {}
                    Err(e) => {
                        let at =
                            e.path().map(|p| p.display().to_string()).unwrap_or_else(|| input.display().to_string());
                        if e.loop_ancestor().is_some() {
                            notes.push(format!("{at}: a symbolic link loop, not followed"));
                        } else {
                            let why = e.io_error().map_or_else(|| e.to_string(), |io| io.to_string());
                            errors.push(format!("{at}: {why}"));
                        }
                    }
                }
            }
        } else if input.is_file() {
            let name = input.file_name().map(Path::new).unwrap_or(input);
            jobs.push(Job { input: input.clone(), output: output(name) });
        } else if let Ok(meta) = std::fs::metadata(input) {
            skipped.push(format!("{}: skipped: not a regular file ({})", input.display(), kind(&meta.file_type())));
        } else {
            errors.push(format!("{}: no such file or folder", input.display()));
        }
    }
    jobs.sort_by(|a, b| a.input.cmp(&b.input));
    jobs.dedup_by(|a, b| a.input == b.input);
    // two inputs that would write one file: the first keeps it
    let mut seen: std::collections::HashMap<PathBuf, PathBuf> = std::collections::HashMap::new();
    jobs.retain(|j| match seen.entry(j.output.clone()) {
        std::collections::hash_map::Entry::Occupied(first) => {
            errors.push(format!(
                "{}: its image {} is already that of {}: not rendered",
                j.input.display(),
                j.output.display(),
                first.get().display()
            ));
            false
        }
        std::collections::hash_map::Entry::Vacant(v) => {
            v.insert(j.input.clone());
            true
        }
    });
    (jobs, errors, notes, skipped)
}

/// What a file that is not a regular file or a folder is, in words.
fn kind(t: &std::fs::FileType) -> &'static str {
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if t.is_fifo() {
            return "a FIFO";
        }
        if t.is_socket() {
            return "a socket";
        }
        if t.is_block_device() || t.is_char_device() {
            return "a device";
        }
    }
    let _ = t;
    "not a file or folder"
}

/// The depth file beside an image: `bunny.obj.png` → `bunny.obj.depth.npy`.
pub fn depth_path(image: &Path) -> PathBuf {
    image.with_extension("depth.npy")
}

/// What became of one input.
enum Outcome {
    /// The encoded image (and depth, where asked for), the scene's triangles.
    Rendered(Vec<u8>, Option<Vec<u8>>, usize),
    /// Its image is newer than it (`--skip-existing`).
    Skipped,
    Failed(String),
}

/// The options of one batch.
pub struct Batch<'a> {
    pub outdir: &'a Path,
    pub format: phong::ImageFormat,
    pub jobs: Option<usize>,
    pub skip_existing: bool,
    pub manifest: Option<&'a Path>,
    /// Write each image's depth beside it (`IMAGE.depth.npy`).
    pub depth: bool,
    pub common: &'a CommonArgs,
}

impl Batch<'_> {
    /// Renders `inputs`' slice `shard`; returns whether every input rendered
    /// or was skipped.
    pub fn run(&self, inputs: &[PathBuf], shard: Option<Shard>) -> Result<bool> {
        if self.format == phong::ImageFormat::Jpeg && self.common.look.transparent {
            bail!("--transparent: JPEG has no alpha: expected --format png");
        }
        // the options are checked once, before any file is read
        self.common.look.look().map_err(anyhow::Error::msg)?;
        self.common.size(1, 1)?;
        self.common.limits()?;
        let extension = if self.format == phong::ImageFormat::Jpeg { "jpg" } else { "png" };
        let (all, errors, notes, special) = jobs(inputs, self.outdir, extension);
        let total = all.len();
        let jobs: Vec<Job> = match &shard {
            Some(s) => {
                let mine: Vec<Job> = s.take(all).into_iter().map(|(_, j)| j).collect();
                eprintln!("phong: shard {}/{} (from {}): {} of {total} inputs", s.index, s.count, s.from, mine.len());
                mine
            }
            None => all,
        };
        std::fs::create_dir_all(self.outdir)
            .with_context(|| format!("{}: cannot create the output folder", self.outdir.display()))?;
        let mut manifest = match self.manifest {
            Some(p) => Some(std::io::BufWriter::new(
                std::fs::File::create(p).with_context(|| format!("{}: cannot write the manifest", p.display()))?,
            )),
            None => None,
        };
        let cores = crate::default_threads();
        let workers = self.jobs.unwrap_or(cores).clamp(1, crate::MAX_THREADS).min(jobs.len().max(1));
        if self.jobs == Some(0) {
            bail!("--jobs 0: expected at least 1");
        }
        // one worker uses every core; several, one core each
        let threads = if workers > 1 { 1 } else { self.common.threads.unwrap_or(cores) };
        let progress = Progress::new(jobs.len() as u64);
        let (mut rendered, mut skipped, mut failed) = (0, special.len(), errors.len());
        for e in &errors {
            progress.line(&format!("phong: {e}"));
        }
        for n in &notes {
            progress.line(&format!("phong: note: {n}"));
        }
        for line in &special {
            progress.line(&format!("phong: {line}"));
        }
        let mut record =
            |job: Option<&Job>, status: &str, triangles: usize, ms: f64, error: Option<&str>| -> Result<()> {
                if let Some(m) = manifest.as_mut() {
                    let line = serde_json::json!({
                        "input": job.map(|j| j.input.display().to_string()),
                        "output": job.map(|j| j.output.display().to_string()),
                        "triangles": triangles,
                        "milliseconds": (ms * 1000.0).round() / 1000.0,
                        "status": status,
                        "error": error,
                    });
                    writeln!(m, "{line}").context("cannot write the manifest")?;
                }
                Ok(())
            };
        for e in &errors {
            record(None, "failed", 0, 0.0, Some(e))?;
        }
        let next = AtomicUsize::new(0);
        let (tx, rx) = std::sync::mpsc::channel::<(usize, Outcome, f64)>();
        std::thread::scope(|scope| -> Result<()> {
            for _ in 0..workers {
                let tx = tx.clone();
                let (next, jobs) = (&next, &jobs);
                scope.spawn(move || {
                    let Ok(pool) = rayon::ThreadPoolBuilder::new().num_threads(threads).build() else { return };
                    loop {
                        let i = next.fetch_add(1, Ordering::Relaxed);
                        let Some(job) = jobs.get(i) else { break };
                        let start = Instant::now();
                        let outcome = pool.install(|| self.render(job));
                        if tx.send((i, outcome, start.elapsed().as_secs_f64() * 1e3)).is_err() {
                            break;
                        }
                    }
                });
            }
            drop(tx);
            for (i, outcome, ms) in rx {
                let job = &jobs[i];
                let outcome = match outcome {
                    Outcome::Rendered(bytes, depth, triangles) => {
                        let written = write(&job.output, &bytes)
                            .and_then(|()| depth.map_or(Ok(()), |d| write(&depth_path(&job.output), &d)));
                        match written {
                            Ok(()) => Outcome::Rendered(Vec::new(), None, triangles),
                            Err(e) => Outcome::Failed(format!("{e:#}").replace('\n', " ")),
                        }
                    }
                    other => other,
                };
                match &outcome {
                    Outcome::Rendered(_, _, triangles) => {
                        rendered += 1;
                        progress.done(
                            &job.input,
                            &format!(
                                "phong: rendered {} -> {} ({triangles} triangles, {ms:.0} ms)",
                                job.input.display(),
                                job.output.display()
                            ),
                        );
                        record(Some(job), "rendered", *triangles, ms, None)?;
                    }
                    Outcome::Skipped => {
                        skipped += 1;
                        progress.done(
                            &job.input,
                            &format!("phong: skipped {} ({} is newer)", job.input.display(), job.output.display()),
                        );
                        record(Some(job), "skipped", 0, ms, None)?;
                    }
                    Outcome::Failed(e) => {
                        failed += 1;
                        progress.failed(&job.input, &format!("phong: {e}"));
                        record(Some(job), "failed", 0, ms, Some(e))?;
                    }
                }
            }
            Ok(())
        })?;
        progress.finish();
        if let Some(mut m) = manifest {
            m.flush().context("cannot write the manifest")?;
        }
        eprintln!("phong: batch: {rendered} rendered, {skipped} skipped, {failed} failed");
        Ok(failed == 0)
    }

    /// Loads, renders and encodes one input.
    fn render(&self, job: &Job) -> Outcome {
        if self.skip_existing && newer(&job.output, &job.input) {
            return Outcome::Skipped;
        }
        let result = (|| -> Result<(Vec<u8>, Option<Vec<u8>>, usize)> {
            let scene = crate::load(&job.input, self.common)?;
            let triangles = scene.objects.iter().map(|o| o.mesh.triangles.len()).sum();
            let options = self.common.options();
            let (mut renderer, transparent) = (phong::Renderer::default(), self.common.look.transparent);
            let (picture, depth) = if self.depth {
                // one geometry pass for the image and its depth
                let (pixels, a) = renderer.render_with_attachments(&scene, &options, Default::default(), transparent);
                (crate::Picture::of(&scene, pixels), Some(crate::npy::depth_bytes(&a)?))
            } else {
                (crate::picture(&mut renderer, &scene, &options, transparent), None)
            };
            drop(scene);
            Ok((encode(&picture, self.format)?, depth, triangles))
        })();
        match result {
            Ok((bytes, depth, triangles)) => Outcome::Rendered(bytes, depth, triangles),
            Err(e) => Outcome::Failed(format!("{e:#}").replace('\n', " ")),
        }
    }
}

/// Whether `output` exists and was written after `input` last changed.
fn newer(output: &Path, input: &Path) -> bool {
    let modified = |p: &Path| std::fs::metadata(p).and_then(|m| m.modified()).ok();
    matches!((modified(output), modified(input)), (Some(o), Some(i)) if o >= i)
}

/// `picture` encoded as `format`.
pub fn encode(picture: &Picture, format: phong::ImageFormat) -> Result<Vec<u8>> {
    let mut bytes = Vec::new();
    phong::encode_image(&picture.pixels, picture.width, picture.height, format, &mut bytes)
        .map_err(|e| anyhow!("cannot encode the image: {e}"))?;
    Ok(bytes)
}

/// Writes `bytes` to `path` atomically, its folder created as needed.
pub fn write(path: &Path, bytes: &[u8]) -> Result<()> {
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir).with_context(|| format!("{}: cannot create the folder", dir.display()))?;
    }
    let _guard = crate::interrupt::Cleanup::new(&phong::temp_path(path));
    phong::write_atomically(path, |w| w.write_all(bytes))
        .with_context(|| format!("{}: cannot write the image", path.display()))
}

/// A progress bar on a terminal (count, rate, ETA, the file just done); a
/// plain line per file otherwise.
pub struct Progress {
    bar: Option<indicatif::ProgressBar>,
}

impl Progress {
    pub fn new(len: u64) -> Progress {
        let bar = std::io::IsTerminal::is_terminal(&std::io::stderr()).then(|| {
            let bar = indicatif::ProgressBar::new(len);
            if let Ok(style) = indicatif::ProgressStyle::with_template(
                "{bar:30.cyan/blue} {pos}/{len} {per_sec:.dim} ETA {eta} {wide_msg}",
            ) {
                bar.set_style(style);
            }
            bar
        });
        Progress { bar }
    }

    /// A line that is always shown (an error).
    pub fn line(&self, text: &str) {
        match &self.bar {
            Some(bar) => bar.println(text),
            None => eprintln!("{text}"),
        }
    }

    /// One item done: the bar moves on, or its line is printed.
    pub fn done(&self, item: &Path, text: &str) {
        match &self.bar {
            Some(bar) => {
                bar.set_message(item.display().to_string());
                bar.inc(1);
            }
            None => eprintln!("{text}"),
        }
    }

    /// One item failed: its error is printed either way.
    pub fn failed(&self, item: &Path, text: &str) {
        self.line(text);
        if let Some(bar) = &self.bar {
            bar.set_message(item.display().to_string());
            bar.inc(1);
        }
    }

    pub fn finish(&self) {
        if let Some(bar) = &self.bar {
            bar.finish_and_clear();
        }
    }
}
