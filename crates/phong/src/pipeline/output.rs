//! Output merge: the depth test and the write of the colour to an 8-bit
//! framebuffer.
//!
//! ```text
//! depth test:  pass when z < depth[pixel]   (GL_LESS, depth cleared to 1.0)
//! colour:      round(clamp(c, 0, 1) · 255)  per channel
//! ```

use glam::Vec3;

/// GL_LESS: a fragment replaces what is stored only when strictly nearer, so
/// of two fragments at the same depth the first drawn stays.
#[inline]
pub fn depth_test(z: f32, stored: f32) -> bool {
    z < stored
}

/// A float colour channel to unorm8: clamped to [0, 1], rounded to nearest.
/// NaN becomes 0, so no NaN can reach an image.
#[inline]
pub fn to_unorm8(c: f32) -> u8 {
    if c >= 1.0 {
        255
    } else if c > 0.0 {
        (c * 255.0 + 0.5) as u8
    } else {
        0
    }
}

#[inline]
pub fn to_rgb8(c: Vec3) -> [u8; 3] {
    [to_unorm8(c.x), to_unorm8(c.y), to_unorm8(c.z)]
}

/// The finished image: 8-bit RGB, row 0 at the top.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Framebuffer {
    pub width: u32,
    pub height: u32,
    /// `width · height · 3` bytes, rows top to bottom.
    pub rgb: Vec<u8>,
}

impl Framebuffer {
    /// A framebuffer filled with one colour (glClearColor + glClear).
    pub fn new(width: u32, height: u32, clear: [u8; 3]) -> Framebuffer {
        let n = width as usize * height as usize;
        let mut rgb = Vec::with_capacity(n * 3);
        for _ in 0..n {
            rgb.extend_from_slice(&clear);
        }
        Framebuffer { width, height, rgb }
    }

    pub fn pixel(&self, x: u32, y: u32) -> [u8; 3] {
        let i = (y as usize * self.width as usize + x as usize) * 3;
        [self.rgb[i], self.rgb[i + 1], self.rgb[i + 2]]
    }

    pub fn set_pixel(&mut self, x: u32, y: u32, c: [u8; 3]) {
        let i = (y as usize * self.width as usize + x as usize) * 3;
        self.rgb[i..i + 3].copy_from_slice(&c);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unorm8_clamps_and_rounds() {
        assert_eq!(to_unorm8(-0.5), 0);
        assert_eq!(to_unorm8(f32::NAN), 0);
        assert_eq!(to_unorm8(2.0), 255);
        assert_eq!(to_unorm8(0.5 / 255.0 - 1e-6), 0);
        assert_eq!(to_unorm8(0.5 / 255.0 + 1e-6), 1);
        assert_eq!(to_unorm8(128.0 / 255.0), 128);
    }

    #[test]
    fn depth_test_is_strictly_less() {
        assert!(depth_test(0.5, 1.0));
        assert!(!depth_test(0.5, 0.5));
        assert!(!depth_test(1.0, 1.0));
    }
}
