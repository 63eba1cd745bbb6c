//! `phong turntable`: the camera once around the model, azimuth 0 to
//! 360 − 360/N, its light turning with it (as if the model turned on a
//! turntable in front of a fixed camera and lamp), written as an animated
//! GIF, an animated PNG, or a folder of numbered PNGs.
//!
//! Frames are rendered in parallel a few at a time (one per core, each
//! single-threaded) and written in order as they are done, so memory holds
//! a handful of frames, not the whole animation.

use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::{anyhow, bail, Context, Result};
use rayon::prelude::*;

use crate::batch::Progress;
use crate::shard::Shard;
use crate::{CommonArgs, Picture};

/// What the frames are written as.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Sink {
    /// An animated GIF (each frame's palette by NeuQuant).
    Gif,
    /// An animated PNG (lossless).
    Apng,
    /// `frame-0000.png`… in a folder.
    Folder,
}

impl Sink {
    /// The sink `out`'s extension names: .gif, .png, else a folder.
    pub fn of(out: &Path) -> Sink {
        match out.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).as_deref() {
            Some("gif") => Sink::Gif,
            Some("png") | Some("apng") => Sink::Apng,
            _ => Sink::Folder,
        }
    }
}

/// The name of frame `i` in a folder.
pub fn frame_name(i: usize) -> String {
    format!("frame-{i:04}.png")
}

/// The azimuth of frame `i` of `n`, from `start`.
pub fn azimuth(start: f64, i: usize, n: usize) -> f64 {
    start + 360.0 * i as f64 / n as f64
}

/// A turntable's settings.
pub struct Turntable<'a> {
    pub frames: usize,
    pub seconds: f64,
    pub out: &'a Path,
    pub common: &'a CommonArgs,
}

impl Turntable<'_> {
    fn delay_ms(&self) -> u32 {
        ((self.seconds * 1000.0 / self.frames as f64).round() as u32).max(10)
    }

    /// Renders `input`'s turntable (only `shard`'s frames, into a folder,
    /// where given).
    pub fn render(&self, input: &Path, shard: Option<Shard>) -> Result<()> {
        if self.frames == 0 || self.frames > 100_000 {
            bail!("--frames {}: expected 1 ..= 100000 frames", self.frames);
        }
        if !(self.seconds.is_finite() && self.seconds > 0.0 && self.seconds <= 3600.0) {
            bail!("--seconds {}: expected a duration above 0 and at most 3600", self.seconds);
        }
        let sink = Sink::of(self.out);
        if shard.is_some() && sink != Sink::Folder {
            bail!(
                "{}: a shard renders some of the frames: expected a folder output (then `phong turntable --assemble FOLDER -o {}`)",
                self.out.display(),
                self.out.display()
            );
        }
        let look = self.common.look.look().map_err(anyhow::Error::msg)?;
        let (az0, el) = match look.direction {
            Some((az, el)) if self.common.look.view.is_some() || self.common.look.azimuth.is_some() => (az, el),
            Some((_, el)) => (0.0, el),
            None => (0.0, DEFAULT_ELEVATION),
        };
        let options = self.common.source_options()?;
        let loaded = phong::scene::source::Source::named(input).read(&options)?;
        let scene = loaded.scene(&options)?;
        for note in &scene.notes {
            eprintln!("phong: note: {note}");
        }
        let framed = !input.extension().is_some_and(|e| e.eq_ignore_ascii_case("toml"));
        // the model's up: given, or the file's (the loaded camera's up is
        // tilted by an elevation)
        let up = look.up.unwrap_or(loaded.up());
        let options = self.common.options();
        let transparent = self.common.look.transparent;
        let n = self.frames;
        let indices: Vec<usize> = match &shard {
            Some(s) => {
                let mine: Vec<usize> = s.take((0..n).collect()).into_iter().map(|(_, i)| i).collect();
                eprintln!("phong: shard {}/{} (from {}): {} of {n} frames", s.index, s.count, s.from, mine.len());
                mine
            }
            None => (0..n).collect(),
        };
        // one distance for every frame (of every shard), the largest any
        // frame needs, so that the model does not breathe as it turns
        let (w, h) = (scene.output.width, scene.output.height);
        let fov_y_deg =
            look.fov_y_deg.unwrap_or(if framed { phong::scene::look::FOV_Y_DEG } else { scene.camera.fov_y_deg });
        let framing = phong::scene::look::Framing { fov_y_deg, ..Default::default() };
        let distance = framing.turntable_distance(scene.models(), up, el, (0..n).map(|i| azimuth(az0, i, n)), w, h);
        // the scene's own lights stay; a bare mesh's light turns with the camera
        let frame = |i: usize, renderer: &mut phong::Renderer| -> Picture {
            let mut s = scene.clone();
            // (load applied the look once; again only the camera and light)
            let camera = phong::scene::look::Look {
                direction: Some((azimuth(az0, i, n), el)),
                background: None,
                colour: None,
                up: Some(up),
                distance: Some(distance),
                ..look
            };
            camera.apply(&mut s, framed);
            crate::picture(renderer, &s, &options, transparent)
        };
        let threads = self.common.threads.unwrap_or_else(crate::default_threads);
        let pool =
            rayon::ThreadPoolBuilder::new().num_threads(threads).build().context("cannot start the worker threads")?;
        let progress = Progress::new(indices.len() as u64);
        let batch = threads * 2;
        // renders the frames in groups, hands each group to `write` in order
        let each = |write: &mut dyn FnMut(usize, Picture) -> Result<()>| -> Result<()> {
            for group in indices.chunks(batch) {
                let pictures: Vec<(usize, Picture)> = pool.install(|| {
                    group
                        .par_iter()
                        .map_init(phong::Renderer::default, |r, &i| {
                            // one thread a frame: nested parallelism would
                            // only add scheduling
                            (i, frame(i, r))
                        })
                        .collect()
                });
                for (i, p) in pictures {
                    write(i, p)?;
                    progress.done(Path::new(&frame_name(i)), &format!("phong: frame {i} of {n}"));
                }
            }
            Ok(())
        };
        let delay = self.delay_ms();
        match sink {
            Sink::Folder => {
                std::fs::create_dir_all(self.out)
                    .with_context(|| format!("{}: cannot create the folder", self.out.display()))?;
                each(&mut |i, p| {
                    let bytes = crate::batch::encode(&p, phong::ImageFormat::Png)?;
                    crate::batch::write(&self.out.join(frame_name(i)), &bytes)
                })?;
            }
            Sink::Gif | Sink::Apng => {
                let _guard = crate::interrupt::Cleanup::new(&phong::temp_path(self.out));
                let mut failure = None;
                let written = phong::write_atomically(self.out, |w| {
                    let size = (scene.output.width, scene.output.height);
                    let mut encoder = Animation::new(sink, w, n as u32, delay, size)?;
                    if let Err(e) = each(&mut |_, p| encoder.frame(p)) {
                        failure = Some(e);
                        return Err(std::io::Error::other("stopped"));
                    }
                    encoder.finish()
                });
                if let Some(e) = failure {
                    return Err(e);
                }
                written.with_context(|| format!("{}: cannot write the animation", self.out.display()))?;
            }
        }
        progress.finish();
        eprintln!("phong: turntable: {} frames, {delay} ms each -> {}", indices.len(), self.out.display());
        Ok(())
    }
}

/// A turntable's elevation where none is given, in degrees: a little above
/// the model's equator, so that its top shows.
pub const DEFAULT_ELEVATION: f64 = 15.0;

/// Frames going into an animated GIF or PNG, in order.
pub enum Animation<'w, W: Write> {
    Gif(image::codecs::gif::GifEncoder<&'w mut W>, u32),
    Apng(png::Writer<&'w mut W>),
    /// Set up lazily: the PNG encoder needs the first frame's colour type.
    ApngPending(Option<&'w mut W>, u32, u32, u32, u32),
}

impl<'w, W: Write> Animation<'w, W> {
    fn new(sink: Sink, w: &'w mut W, frames: u32, delay_ms: u32, (width, height): (u32, u32)) -> std::io::Result<Self> {
        Ok(match sink {
            Sink::Gif => {
                // NeuQuant at speed 5 of 1 (best) ..= 30: good colours at a
                // fraction of speed 1's time
                let mut gif = image::codecs::gif::GifEncoder::new_with_speed(w, 5);
                gif.set_repeat(image::codecs::gif::Repeat::Infinite).map_err(std::io::Error::other)?;
                Animation::Gif(gif, delay_ms)
            }
            _ => Animation::ApngPending(Some(w), width, height, frames, delay_ms),
        })
    }

    fn frame(&mut self, p: Picture) -> Result<()> {
        if let Animation::ApngPending(w, width, height, frames, delay) = self {
            let w = w.take().ok_or_else(|| anyhow!("the animated PNG was already started"))?;
            let mut encoder = png::Encoder::new(w, *width, *height);
            let rgba = p.pixels.len() == (*width * *height * 4) as usize;
            encoder.set_color(if rgba { png::ColorType::Rgba } else { png::ColorType::Rgb });
            encoder.set_depth(png::BitDepth::Eight);
            encoder.set_animated(*frames, 0).context("cannot start the animated PNG")?;
            encoder
                .set_frame_delay((*delay).min(u16::MAX as u32) as u16, 1000)
                .context("cannot set the frame delay")?;
            let writer = encoder.write_header().context("cannot start the animated PNG")?;
            *self = Animation::Apng(writer);
        }
        match self {
            Animation::Gif(gif, delay) => {
                let rgba = if p.pixels.len() == (p.width * p.height * 4) as usize {
                    p.pixels
                } else {
                    p.pixels.chunks_exact(3).flat_map(|c| [c[0], c[1], c[2], 255]).collect()
                };
                let buffer = image::RgbaImage::from_raw(p.width, p.height, rgba)
                    .ok_or_else(|| anyhow!("a frame of the wrong size"))?;
                let delay = image::Delay::from_numer_denom_ms(*delay, 1);
                gif.encode_frame(image::Frame::from_parts(buffer, 0, 0, delay)).context("cannot encode the GIF")?;
            }
            // (each call is the next frame)
            Animation::Apng(writer) => writer.write_image_data(&p.pixels).context("cannot encode the animated PNG")?,
            Animation::ApngPending(..) => unreachable!("started above"),
        }
        Ok(())
    }

    fn finish(self) -> std::io::Result<()> {
        match self {
            Animation::Gif(..) | Animation::ApngPending(..) => Ok(()),
            Animation::Apng(writer) => writer.finish().map_err(std::io::Error::other),
        }
    }
}

/// `--assemble FOLDER`: a folder's `frame-NNNN.png` (as a sharded
/// turntable leaves them), in order, into one animation.
pub fn assemble(folder: &Path, out: &Path, seconds: f64) -> Result<()> {
    let sink = Sink::of(out);
    if sink == Sink::Folder {
        bail!("{}: expected a .gif or .png output to assemble into", out.display());
    }
    let mut frames: Vec<PathBuf> = std::fs::read_dir(folder)
        .with_context(|| format!("{}: cannot read the folder", folder.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| {
            p.file_name().and_then(|n| n.to_str()).is_some_and(|n| n.starts_with("frame-") && n.ends_with(".png"))
        })
        .collect();
    frames.sort();
    if frames.is_empty() {
        bail!("{}: no frame-NNNN.png files to assemble", folder.display());
    }
    // every frame must be there once: frame-0000 … frame-(n−1)
    for (i, f) in frames.iter().enumerate() {
        if f.file_name().and_then(|n| n.to_str()) != Some(frame_name(i).as_str()) {
            bail!("{}: expected {} here (a shard's frames missing?)", f.display(), frame_name(i));
        }
    }
    let read = |p: &Path| -> Result<Picture> {
        let image = image::open(p).with_context(|| format!("{}: cannot read the frame", p.display()))?;
        let (width, height) = (image.width(), image.height());
        let pixels =
            if image.color().has_alpha() { image.into_rgba8().into_raw() } else { image.into_rgb8().into_raw() };
        Ok(Picture { width, height, pixels })
    };
    let first = read(&frames[0])?;
    let n = frames.len();
    let delay = ((seconds * 1000.0 / n as f64).round() as u32).max(10);
    let size = (first.width, first.height);
    let _guard = crate::interrupt::Cleanup::new(&phong::temp_path(out));
    let mut failure = None;
    let written = phong::write_atomically(out, |w| {
        let mut encoder = Animation::new(sink, w, n as u32, delay, size)?;
        let run = || -> Result<()> {
            encoder.frame(first)?;
            for f in &frames[1..] {
                let p = read(f)?;
                if (p.width, p.height) != size {
                    bail!("{}: {}×{}: expected the first frame's size", f.display(), p.width, p.height);
                }
                encoder.frame(p)?;
            }
            Ok(())
        };
        if let Err(e) = run() {
            failure = Some(e);
            return Err(std::io::Error::other("stopped"));
        }
        encoder.finish()
    });
    if let Some(e) = failure {
        return Err(e);
    }
    written.with_context(|| format!("{}: cannot write the animation", out.display()))?;
    eprintln!("phong: assembled {n} frames, {delay} ms each -> {}", out.display());
    Ok(())
}
