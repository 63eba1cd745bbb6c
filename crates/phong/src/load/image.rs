//! Textures from PNG and JPEG files, decoded by the `image` crate to RGBA8.
//!
//! Values are kept as stored: no sRGB decoding, as the chapter's shader does
//! none. 16-bit images are scaled to 8 bits.

use std::path::Path;

use crate::error::{Error, Result};
use crate::texture::Texture;

/// The largest texture width or height accepted (GL_MAX_TEXTURE_SIZE of
/// common hardware).
pub const MAX_TEXTURE_SIZE: u32 = 16384;

pub fn load(path: &Path) -> Result<Texture> {
    let reader = image::ImageReader::open(path)
        .map_err(|e| Error::input(path, format!("cannot read the texture: {e}")))?
        .with_guessed_format()
        .map_err(|e| Error::input(path, format!("cannot read the texture: {e}")))?;
    match reader.format() {
        Some(image::ImageFormat::Png) | Some(image::ImageFormat::Jpeg) => {}
        _ => return Err(Error::input(path, "not a PNG or JPEG image: expected a PNG or JPEG texture")),
    }
    let (w, h) = reader.into_dimensions().map_err(|e| Error::input(path, format!("broken image header: {e}")))?;
    if w > MAX_TEXTURE_SIZE || h > MAX_TEXTURE_SIZE {
        return Err(Error::input(
            path,
            format!("texture is {w}×{h}: expected at most {MAX_TEXTURE_SIZE}×{MAX_TEXTURE_SIZE}"),
        ));
    }
    // Opened again: `into_dimensions` consumed the reader.
    let img = image::ImageReader::open(path)
        .and_then(|r| r.with_guessed_format())
        .map_err(|e| Error::input(path, format!("cannot read the texture: {e}")))?
        .decode()
        .map_err(|e| Error::input(path, format!("cannot decode the texture: {e}")))?;
    from_image(img).ok_or_else(|| Error::input(path, "the texture has no pixels"))
}

/// A decoded image as a texture (rows flipped so that row 0 is the bottom).
pub fn from_image(img: image::DynamicImage) -> Option<Texture> {
    let rgba = img.into_rgba8();
    Texture::from_rgba8_top_down(rgba.width(), rgba.height(), rgba.as_raw())
}
