//! Output merge: the depth test and the write of the colour to an 8-bit
//! framebuffer.
//!
//! ```text
//! depth test:  pass when z < depth[pixel]   (GL_LESS, depth cleared to 1.0;
//!              out of draw order: or z = depth[pixel] and drawn earlier)
//! colour:      round(clamp(c, 0, 1) · 255)  per channel
//! ```
//!
//! Beyond the chapter, an [`crate::options::OutputTransform`] may come first: c · exposure,
//! a tone map (Reinhard c / (1 + c), or the ACES filmic curve), and the
//! sRGB encoding, for scenes shaded in linear light.

pub use crate::colour::{to_rgb8, to_unorm8};

/// GL_LESS: a fragment replaces what is stored only when strictly nearer, so
/// of two fragments at the same depth the first drawn stays.
#[inline]
pub fn depth_test(z: f32, stored: f32) -> bool {
    z < stored
}

/// GL_LESS for fragments that may arrive out of draw order: the fragment of
/// triangle `id` replaces the stored one (of triangle `stored_id`) when
/// nearer, or as near and drawn earlier (triangle ids count in draw order).
/// Drawn in order, GL_LESS keeps, of each pixel's fragments, the nearest
/// and of those the first drawn: the least (depth, id); this keeps the
/// same in any order. (Where nothing is stored, the depth is 1.0 and the id
/// whatever was left there: a fragment at depth 1.0 may then replace it,
/// and the depth, still 1.0, still says there is no fragment.)
#[inline]
pub fn depth_test_in_any_order(z: f32, id: u32, stored: f32, stored_id: u32) -> bool {
    z < stored || (z == stored && id < stored_id)
}

/// `fb` with a transparent background: 8-bit straight (not premultiplied)
/// RGBA, `alpha` from [`super::Renderer::coverage`]. Where a pixel is partly
/// covered (multisampling's edges), the background's share is taken out of
/// its colour, c = (v − (1 − α) b) / α, so that the edge is the model's
/// colour over whatever the image is later put on; where nothing covers it,
/// it is (0, 0, 0, 0).
pub fn with_alpha(fb: &Framebuffer, alpha: &[u8], background: [u8; 3]) -> Vec<u8> {
    let mut rgba = Vec::with_capacity(alpha.len() * 4);
    for (px, &a) in fb.rgb.chunks_exact(3).zip(alpha) {
        match a {
            0 => rgba.extend_from_slice(&[0; 4]),
            255 => rgba.extend_from_slice(&[px[0], px[1], px[2], 255]),
            _ => {
                let af = a as f32 / 255.0;
                for c in 0..3 {
                    let v = (px[c] as f32 - (1.0 - af) * background[c] as f32) / af;
                    rgba.push(v.round().clamp(0.0, 255.0) as u8);
                }
                rgba.push(a);
            }
        }
    }
    rgba
}

/// The finished image: 8-bit RGB, row 0 at the top. (`Default`: 0 × 0,
/// memory for a renderer to draw into.)
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Framebuffer {
    /// Pixels across.
    pub width: u32,
    /// Pixels down.
    pub height: u32,
    /// `width · height · 3` bytes, rows top to bottom.
    pub rgb: Vec<u8>,
}

impl Framebuffer {
    /// A framebuffer filled with one colour (glClearColor + glClear).
    pub fn new(width: u32, height: u32, clear: [u8; 3]) -> Framebuffer {
        let mut fb = Framebuffer { width: 0, height: 0, rgb: Vec::new() };
        fb.clear(width, height, clear);
        fb
    }

    /// Resizes to `width` × `height` and fills with `clear`, reusing the
    /// memory already held.
    pub fn clear(&mut self, width: u32, height: u32, clear: [u8; 3]) {
        let n = width as usize * height as usize * 3;
        self.rgb.resize(n, 0);
        if clear[0] == clear[1] && clear[1] == clear[2] {
            self.rgb.fill(clear[0]);
        } else {
            for px in self.rgb.chunks_exact_mut(3) {
                px.copy_from_slice(&clear);
            }
        }
        (self.width, self.height) = (width, height);
    }

    /// Resizes to `width` × `height` without clearing, for a caller that
    /// writes every pixel (the fused pass, which writes the clear colour
    /// where no fragment is: one pass over the memory instead of two).
    pub fn resize(&mut self, width: u32, height: u32) {
        self.rgb.resize(width as usize * height as usize * 3, 0);
        (self.width, self.height) = (width, height);
    }

    /// The pixel at column x, row y (0 at the top).
    pub fn pixel(&self, x: u32, y: u32) -> [u8; 3] {
        let i = (y as usize * self.width as usize + x as usize) * 3;
        [self.rgb[i], self.rgb[i + 1], self.rgb[i + 2]]
    }

    /// Sets the pixel at column x, row y (0 at the top).
    pub fn set_pixel(&mut self, x: u32, y: u32, c: [u8; 3]) {
        let i = (y as usize * self.width as usize + x as usize) * 3;
        self.rgb[i..i + 3].copy_from_slice(&c);
    }
}

/// One tile's part of the framebuffer: the rows of its pixels, all a tile
/// task writes. Tiles do not overlap, so tasks write them in parallel.
pub struct TileRows<'a> {
    /// The tile's top-left pixel.
    first: *mut u8,
    /// Bytes from one framebuffer row to the next.
    stride: usize,
    /// Pixels of the tile inside the image.
    width: usize,
    height: usize,
    _framebuffer: std::marker::PhantomData<&'a mut [u8]>,
}

impl<'a> TileRows<'a> {
    /// A whole `width` × `height` RGB image as one tile.
    pub fn whole(rgb: &'a mut [u8], width: usize, height: usize) -> TileRows<'a> {
        assert!(rgb.len() >= width * height * 3);
        TileRows { first: rgb.as_mut_ptr(), stride: width * 3, width, height, _framebuffer: Default::default() }
    }

    /// Row `y` of the tile (from its top), 3 bytes a pixel.
    #[inline]
    pub fn row(&mut self, y: usize) -> &mut [u8] {
        assert!(y < self.height);
        // SAFETY: the row lies in the framebuffer (checked when the tile was
        // made) and in no other tile; `&mut self` keeps it unaliased here.
        unsafe { std::slice::from_raw_parts_mut(self.first.add(y * self.stride), self.width * 3) }
    }
}

impl Framebuffer {
    /// Runs `task` on every `tile` × `tile` tile (with the tile's column,
    /// row and rows), in parallel: each tile once, so no two tasks write the
    /// same pixel. `init` makes the working state a thread reuses from one
    /// tile to the next.
    pub fn par_for_each_tile<T, I, F>(&mut self, tile: usize, init: I, task: F)
    where
        I: Fn() -> T + Sync + Send,
        F: Fn(&mut T, usize, usize, TileRows) + Sync + Send,
    {
        use rayon::prelude::*;
        let (w, h) = (self.width as usize, self.height as usize);
        let (tiles_x, tiles_y) = (w.div_ceil(tile), h.div_ceil(tile));
        let base = SendPtr(self.rgb.as_mut_ptr());
        assert!(self.rgb.len() >= w * h * 3);
        // at most a few tiles per task: left to split as it likes, rayon
        // gave one thread 7.4 ms of BoxTextured's tiles and the other 5.2
        (0..tiles_x * tiles_y).into_par_iter().with_max_len(TILES_PER_TASK).for_each_init(init, |state, t| {
            let (tx, ty) = (t % tiles_x, t / tiles_x);
            let (ox, oy) = (tx * tile, ty * tile);
            let base = &base;
            let rows = TileRows {
                // SAFETY: (ox, oy) is a pixel of the image, so inside `rgb`.
                first: unsafe { base.0.add((oy * w + ox) * 3) },
                stride: w * 3,
                width: tile.min(w - ox),
                height: tile.min(h - oy),
                _framebuffer: Default::default(),
            };
            task(state, tx, ty, rows);
        });
    }
}

/// The most tiles one parallel task takes: few enough that the threads
/// finish together (tiles differ in cost by orders of magnitude), enough
/// that a task's start (a tile buffer from the pool) is paid rarely.
const TILES_PER_TASK: usize = 4;

/// The framebuffer's pixels, shared by the tile tasks (each writes only
/// its own tile's rows).
struct SendPtr(*mut u8);
// SAFETY: the tasks write disjoint tiles (`par_for_each_tile`).
unsafe impl Sync for SendPtr {}
unsafe impl Send for SendPtr {}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::colour::{srgb_decode, srgb_encode};
    use crate::options::{OutputTransform, ToneMap};
    use glam::Vec3;

    #[test]
    fn unorm8_clamps_and_rounds() {
        assert_eq!(to_unorm8(-0.5), 0);
        assert_eq!(to_unorm8(f32::NAN), 0);
        assert_eq!(to_unorm8(2.0), 255);
        assert_eq!(to_unorm8(0.5 / 255.0 - 1e-6), 0);
        assert_eq!(to_unorm8(0.5 / 255.0 + 1e-6), 1);
        assert_eq!(to_unorm8(128.0 / 255.0), 128);
        assert_eq!(to_unorm8(0.3), 76); // 76.5: the tie goes to even
        for k in 0..=255u32 {
            assert_eq!(to_unorm8(k as f32 / 255.0), k as u8);
        }
    }

    #[test]
    fn srgb_round_trips_every_8_bit_value() {
        for k in 0..=255u8 {
            let c = srgb_decode(k as f32 / 255.0);
            assert_eq!(to_unorm8(srgb_encode(c)), k);
        }
        // the curve's known points
        assert!((srgb_encode(0.5) - 0.735_357).abs() < 1e-5);
        assert!((srgb_decode(0.5) - 0.214_041).abs() < 1e-5);
    }

    #[test]
    fn tone_maps_stay_in_range_and_keep_order() {
        for tone_map in [ToneMap::Reinhard, ToneMap::Aces] {
            let t = OutputTransform { tone_map, ..OutputTransform::default() };
            let mut last = -1.0;
            for k in 0..200 {
                let c = t.apply(Vec3::splat(k as f32 * 0.25)).x;
                assert!((0.0..=1.0).contains(&c) && c >= last, "{tone_map:?} at {}: {c}", k as f32 * 0.25);
                last = c;
            }
        }
        assert_eq!(
            OutputTransform { tone_map: ToneMap::Reinhard, ..Default::default() }.apply(Vec3::ONE),
            Vec3::splat(0.5)
        );
    }

    #[test]
    fn depth_test_is_strictly_less() {
        assert!(depth_test(0.5, 1.0));
        assert!(!depth_test(0.5, 0.5));
        assert!(!depth_test(1.0, 1.0));
        // out of order: the earlier of equally near fragments wins
        assert!(depth_test_in_any_order(0.5, 3, 0.5, 7));
        assert!(!depth_test_in_any_order(0.5, 7, 0.5, 3));
        assert!(depth_test_in_any_order(0.25, 7, 0.5, 3));
        assert!(!depth_test_in_any_order(f32::NAN, 3, 0.5, 7));
    }
}
