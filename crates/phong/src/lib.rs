#![warn(unsafe_op_in_unsafe_fn)]
#![warn(missing_docs)]
//! # phong
//!
//! The Phong lighting model of a textbook chapter on lighting, rendered on
//! the CPU exactly as the chapter's OpenGL ES shaders compute it:
//!
//! ```text
//! max(n·l, 0) s_d ⊗ m_d + max(r·v, 0)^sh s_s ⊗ m_s + s_a ⊗ m_a + m_e,   r = 2n(n·l) − l
//! ```
//!
//! The crate reads like the chapter:
//!
//! - [`lighting`]: the model itself, written once, generic over [`simd`]'s
//!   number types (one fragment, or many in SIMD lanes);
//! - [`pipeline`]: the stages, one file each: [`pipeline::vertex`] (the
//!   vertex shader), [`pipeline::clip`], [`pipeline::setup`],
//!   [`pipeline::bins`], [`pipeline::raster`] (coverage, depth,
//!   interpolation), [`pipeline::fragment`] (the fragment shader) and
//!   [`pipeline::output`] (depth test, 8-bit colour);
//! - [`simd`]: the lanes, and the AVX2 fast paths under `simd::x86_64`;
//! - [`texture`]: the sampler behind `texture(s_tex0, v_texCoord)`;
//! - [`scene`] and [`load`]: the scene file format and the mesh and image
//!   files, kept outside the renderer's core.
//!
//! ```no_run
//! let scene = phong::load::scene(std::path::Path::new("bunny.toml"))?;
//! let image = phong::render(&scene, &phong::RenderOptions::default());
//! phong::save_png(&image, std::path::Path::new("bunny.png"))?;
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub mod camera;
pub mod colour;
pub mod demo;
pub mod error;
pub mod explain;
pub mod lighting;
pub mod limits;
pub mod load;
pub mod math;
pub mod mesh;
pub mod options;
pub mod pipeline;
pub mod scene;
pub mod sheet;
pub mod simd;
pub mod texture;
pub mod view;

pub use error::{Error, Result};
pub use lighting::{Light, Material, Terms};
pub use limits::Limits;
pub use mesh::Mesh;
pub use options::{Cull, Filter, Shading};
pub use pipeline::attachments::{Attachments, Wanted};
pub use pipeline::output::Framebuffer;
pub use pipeline::{render, RenderOptions, Renderer};
pub use scene::Scene;
pub use texture::Texture;

use std::path::Path;

/// The temporary file [`save_png`] writes before renaming it to `path`:
/// hidden, beside it, named after it and this process.
pub fn temp_path(path: &Path) -> std::path::PathBuf {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    dir.join(format!(".{name}.{}.tmp", std::process::id()))
}

/// Writes `fb` as an 8-bit RGB PNG, atomically: into a temporary file in the
/// same folder, renamed over `path` only once complete, so a failure never
/// leaves a partial file or harms an existing one.
pub fn save_png(fb: &Framebuffer, path: &Path) -> std::io::Result<()> {
    save_image(&fb.rgb, fb.width, fb.height, ImageFormat::Png, path)
}

/// The files an image can be written as.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ImageFormat {
    /// PNG, lossless: 8-bit RGB, or RGBA for a transparent background.
    Png,
    /// JPEG at quality 90, RGB only.
    Jpeg,
}

/// Writes `pixels` (`width` × `height`, 3 bytes a pixel for RGB or 4 for
/// RGBA, rows top to bottom) atomically, as [`save_png`] does.
pub fn save_image(pixels: &[u8], width: u32, height: u32, format: ImageFormat, path: &Path) -> std::io::Result<()> {
    write_atomically(path, |w| encode_image(pixels, width, height, format, w))
}

/// Encodes `pixels` (as [`save_image`] takes them) into `out`.
pub fn encode_image(
    pixels: &[u8],
    width: u32,
    height: u32,
    format: ImageFormat,
    out: &mut impl std::io::Write,
) -> std::io::Result<()> {
    use image::ImageEncoder;
    let colour = match pixels.len() / (width as usize * height as usize).max(1) {
        4 => image::ExtendedColorType::Rgba8,
        _ => image::ExtendedColorType::Rgb8,
    };
    match format {
        ImageFormat::Png => image::codecs::png::PngEncoder::new(out).write_image(pixels, width, height, colour),
        ImageFormat::Jpeg => {
            image::codecs::jpeg::JpegEncoder::new_with_quality(out, 90).write_image(pixels, width, height, colour)
        }
    }
    .map_err(std::io::Error::other)
}

/// Runs `write` into a temporary file beside `path`, then renames it over
/// `path`; on failure the temporary file is removed and `path` untouched.
pub fn write_atomically(
    path: &Path,
    write: impl FnOnce(&mut std::io::BufWriter<std::fs::File>) -> std::io::Result<()>,
) -> std::io::Result<()> {
    let tmp = temp_path(path);
    let result = (|| {
        let mut w = std::io::BufWriter::new(std::fs::File::create(&tmp)?);
        write(&mut w)?;
        w.into_inner().map_err(|e| e.into_error())?.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}
