//! Textures from PNG and JPEG files, decoded by the `image` crate to RGBA8.
//!
//! Values are kept as stored: no sRGB decoding, as the chapter's shader does
//! none. 16-bit images are scaled to 8 bits. The size an image declares is
//! checked against the limits before any pixel is decoded, so a small file
//! that declares a huge image (a decompression bomb) is refused cheaply.

use std::io::{BufRead, Cursor, Seek};
use std::path::Path;

use crate::error::{Error, Result};
use crate::limits::{over, Limits, MAX_TEXTURE_SIZE};
use crate::texture::Texture;

/// A PNG or JPEG texture read from `files`, within `limits`.
pub fn load(path: &Path, files: &dyn super::Files, limits: &Limits) -> Result<Texture> {
    let bytes = files.read(path, limits, "texture")?;
    let img = decode_bytes(&bytes, path, limits)?;
    from_image(img).ok_or_else(|| Error::input(path, "the texture has no pixels"))
}

/// An image file decoded to RGBA8 (with [`load`]'s checks), for a
/// texture that needs its alpha or a factor multiplied in.
pub fn load_rgba(path: &Path, files: &dyn super::Files, limits: &Limits) -> Result<image::RgbaImage> {
    let bytes = files.read(path, limits, "texture")?;
    Ok(decode_bytes(&bytes, path, limits)?.into_rgba8())
}

/// `factor` multiplied into each pixel's r, g and b, rounded to the
/// nearest 8-bit value (a material colour times its texture, once at load).
pub fn multiply(rgba: &mut image::RgbaImage, factor: glam::Vec3) {
    if factor == glam::Vec3::ONE {
        return;
    }
    let f = [factor.x, factor.y, factor.z, 1.0];
    for px in rgba.pixels_mut() {
        for (c, f) in px.0.iter_mut().zip(f) {
            *c = ((*c as f32 / 255.0 * f).clamp(0.0, 1.0) * 255.0 + 0.5) as u8;
        }
    }
}

/// An image's alpha as a grey texture (r = g = b = a), as an alpha mask
/// or an opacity map reads it.
pub fn alpha_texture(rgba: &image::RgbaImage) -> Option<Texture> {
    let grey: Vec<u8> = rgba.pixels().flat_map(|p| [p.0[3], p.0[3], p.0[3], 255]).collect();
    Texture::from_rgba8_top_down(rgba.width(), rgba.height(), &grey)
}

/// An opacity map: the image's alpha as a grey texture, or, for an image
/// without alpha (every pixel opaque), its grey level, as MTL's scalar
/// maps are read.
pub fn load_opacity(path: &Path, files: &dyn super::Files, limits: &Limits) -> Result<Texture> {
    let mut rgba = load_rgba(path, files, limits)?;
    if rgba.pixels().all(|p| p.0[3] == 255) {
        for p in rgba.pixels_mut() {
            p.0[3] = ((p.0[0] as u32 + p.0[1] as u32 + p.0[2] as u32 + 1) / 3) as u8;
        }
    }
    alpha_texture(&rgba).ok_or_else(|| Error::input(path, "the texture has no pixels"))
}

/// Decodes an image held in memory (a glTF buffer view or data URI);
/// `name` says where it came from.
pub fn decode_bytes(bytes: &[u8], name: &Path, limits: &Limits) -> Result<image::DynamicImage> {
    decode(|| Ok(image::ImageReader::new(Cursor::new(bytes))), name, limits)
}

/// `open` gives a fresh reader at the image's start: one reads the header,
/// the next the pixels.
fn decode<R: BufRead + Seek>(
    open: impl Fn() -> Result<image::ImageReader<R>>,
    name: &Path,
    limits: &Limits,
) -> Result<image::DynamicImage> {
    let guess = |r: image::ImageReader<R>| {
        let r = r.with_guessed_format().map_err(|e| Error::input(name, format!("cannot read the texture: {e}")))?;
        match r.format() {
            Some(image::ImageFormat::Png) | Some(image::ImageFormat::Jpeg) => Ok(r),
            _ => Err(Error::input(name, "not a PNG or JPEG image: expected a PNG or JPEG texture")),
        }
    };
    // The declared size, read from the header alone.
    let (w, h) =
        guess(open()?)?.into_dimensions().map_err(|e| Error::input(name, format!("broken texture header: {e}")))?;
    if w == 0 || h == 0 {
        return Err(Error::input(name, format!("the texture is {w}×{h}: expected at least one pixel")));
    }
    if w > MAX_TEXTURE_SIZE || h > MAX_TEXTURE_SIZE {
        return Err(Error::input(
            name,
            format!("the texture is {w}×{h}: expected at most {MAX_TEXTURE_SIZE}×{MAX_TEXTURE_SIZE}"),
        ));
    }
    over(name, "texture-pixels", &format!("texture pixels ({w}×{h})"), w as u64 * h as u64, limits.texture_pixels)?;
    // The decoder may allocate the image (up to 8 bytes a pixel, for 16-bit
    // RGBA) and no more.
    let mut reader = guess(open()?)?;
    let mut decoder_limits = image::Limits::default();
    decoder_limits.max_image_width = Some(w);
    decoder_limits.max_image_height = Some(h);
    decoder_limits.max_alloc = Some((w as u64 * h as u64 * 8).max(1 << 20));
    reader.limits(decoder_limits);
    reader.decode().map_err(|e| Error::input(name, format!("cannot decode the texture: {e}")))
}

/// A decoded image as a texture (rows flipped so that row 0 is the bottom).
pub fn from_image(img: image::DynamicImage) -> Option<Texture> {
    let rgba = img.into_rgba8();
    Texture::from_rgba8_top_down(rgba.width(), rgba.height(), rgba.as_raw())
}
