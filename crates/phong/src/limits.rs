//! Limits on what one render may ask for, checked before the memory is
//! allocated, so that a hostile or broken file gets a one-line error instead
//! of exhausting the machine.
//!
//! The defaults are generous enough for real models (a 20-million-triangle
//! scan renders at 4K); `phong --limit NAME=N` raises or lowers any of them.
//! What a render needs is predictable from its inputs (see [`Limits::memory_estimate`]
//! and docs/ROBUSTNESS.md).

use std::fmt;

use crate::error::{Error, Result};
use crate::scene::Scene;

/// The limits, each named as `--limit` names it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Limits {
    /// `file-bytes`: the size of any one file read (scene, mesh, glTF
    /// buffer, texture).
    pub file_bytes: u64,
    /// `triangles`: triangles drawn in one frame, over all objects (a mesh
    /// drawn twice counts twice).
    pub triangles: u64,
    /// `vertices`: vertices run through the vertex stage in one frame.
    pub vertices: u64,
    /// `texture-pixels`: width × height of any one texture (each side is
    /// also at most [`MAX_TEXTURE_SIZE`]).
    pub texture_pixels: u64,
    /// `output-pixels`: width × height of the image (each side is also at
    /// most [`MAX_OUTPUT_SIZE`], the scene format's bound).
    pub output_pixels: u64,
    /// `gltf-items`: buffers, buffer views, accessors, images, meshes or
    /// nodes in one glTF file (each kind counted on its own).
    pub gltf_items: u64,
    /// `nesting`: depth of a glTF node tree.
    pub nesting: u64,
    /// `text-bytes`: the size of a scene file, or of a glTF file's JSON:
    /// text that is parsed whole into a tree, which takes several times its
    /// size in memory.
    pub text_bytes: u64,
    /// `memory`: bytes a render may need, by [`Limits::memory_estimate`].
    pub memory: u64,
}

/// The largest texture width or height (GL_MAX_TEXTURE_SIZE of common
/// hardware); not a limit that can be raised.
pub const MAX_TEXTURE_SIZE: u32 = 16384;

/// The largest image width or height the scene format allows.
pub const MAX_OUTPUT_SIZE: u32 = 16384;

const GIB: u64 = 1 << 30;

impl Default for Limits {
    fn default() -> Limits {
        Limits {
            file_bytes: 4 * GIB,
            triangles: 50_000_000,
            vertices: 50_000_000,
            texture_pixels: 1 << 26, // 8192 × 8192
            output_pixels: 1 << 27,  // 16384 × 8192
            gltf_items: 100_000,
            nesting: 256,
            text_bytes: 64 << 20,
            memory: 16 * GIB,
        }
    }
}

/// Bytes per vertex held during a frame: the mesh's position, normal and
/// texture coordinate (32 B), the vertex stage's output (48 B) and the
/// projected vertex (64 B).
pub const BYTES_PER_VERTEX: u64 = 32 + 48 + 64;

/// Bytes per triangle: the mesh's indices (12 B), and once set up its
/// coverage and interpolation data (80 + 112 B) and its entries in the
/// tile bins (at most [`crate::pipeline::bins::MAX_BINNED_TILES`] × 4 B).
pub const BYTES_PER_TRIANGLE: u64 = 12 + 200 + 4 * crate::pipeline::bins::MAX_BINNED_TILES as u64;

/// Bytes per output pixel: the framebuffer (RGB8) and the PNG encoder's copy.
pub const BYTES_PER_PIXEL: u64 = 3 + 3;

impl Limits {
    /// Every limit at its largest: for trusted input only.
    pub const NONE: Limits = Limits {
        file_bytes: u64::MAX,
        triangles: u64::MAX,
        vertices: u64::MAX,
        texture_pixels: u64::MAX,
        output_pixels: u64::MAX,
        gltf_items: u64::MAX,
        nesting: u64::MAX,
        text_bytes: u64::MAX,
        memory: u64::MAX,
    };

    /// The names `--limit` takes, with what each bounds.
    pub const NAMES: [(&'static str, &'static str); 9] = [
        ("file-bytes", "bytes in any one file read"),
        ("triangles", "triangles drawn per frame"),
        ("vertices", "vertices shaded per frame"),
        ("texture-pixels", "width × height of a texture"),
        ("output-pixels", "width × height of the image"),
        ("gltf-items", "buffers, views, accessors, images, meshes or nodes in a glTF file"),
        ("nesting", "depth of a glTF node tree"),
        ("text-bytes", "bytes of a scene file or of a glTF file's JSON"),
        ("memory", "bytes a render may need"),
    ];

    /// Sets the limit called `name`; `Err` says which names there are.
    pub fn set(&mut self, name: &str, value: u64) -> std::result::Result<(), String> {
        let slot = match name {
            "file-bytes" => &mut self.file_bytes,
            "triangles" => &mut self.triangles,
            "vertices" => &mut self.vertices,
            "texture-pixels" => &mut self.texture_pixels,
            "output-pixels" => &mut self.output_pixels,
            "gltf-items" => &mut self.gltf_items,
            "nesting" => &mut self.nesting,
            "text-bytes" => &mut self.text_bytes,
            "memory" => &mut self.memory,
            _ => {
                let names: Vec<&str> = Self::NAMES.iter().map(|(n, _)| *n).collect();
                return Err(format!("unknown limit `{name}`: expected one of {}", names.join(", ")));
            }
        };
        *slot = value;
        Ok(())
    }

    /// What a frame of `scene` needs, in bytes, at most: per vertex, per
    /// triangle and per pixel as the constants above say, plus the tiles'
    /// working buffers. Clipping can split a triangle that crosses the near
    /// plane or the guard band into up to seven, which this does not count:
    /// such triangles are few in any scene a camera can see.
    pub fn memory_estimate(scene: &Scene) -> u64 {
        let (vertices, triangles) = counts(scene);
        estimate(scene, vertices, triangles)
    }

    /// Checks a loaded scene (output size, vertex and triangle counts,
    /// memory) before anything is drawn. `name` is the file it came from.
    pub fn check_scene(&self, scene: &Scene, name: &std::path::Path) -> Result<()> {
        let (w, h) = (scene.output.width, scene.output.height);
        if w == 0 || h == 0 || w > MAX_OUTPUT_SIZE || h > MAX_OUTPUT_SIZE {
            return Err(Error::input(
                name,
                format!("the image is {w}×{h}: expected 1 ..= {MAX_OUTPUT_SIZE} on each side"),
            ));
        }
        let (vertices, triangles) = counts(scene);
        let checks = [
            ("output-pixels", "pixels in the image", w as u64 * h as u64, self.output_pixels),
            ("vertices", "vertices to draw", vertices, self.vertices),
            ("triangles", "triangles to draw", triangles, self.triangles),
            ("memory", "bytes of memory needed", estimate(scene, vertices, triangles), self.memory),
        ];
        for (limit, what, value, max) in checks {
            over(name, limit, what, value, max)?;
        }
        Ok(())
    }
}

/// [`Limits::memory_estimate`] with the counts already made.
fn estimate(scene: &Scene, vertices: u64, triangles: u64) -> u64 {
    let pixels = scene.output.width as u64 * scene.output.height as u64;
    let tiles = rayon::current_num_threads() as u64 * crate::pipeline::raster::TILE_BUFFER_BYTES as u64;
    vertices
        .saturating_mul(BYTES_PER_VERTEX)
        .saturating_add(triangles.saturating_mul(BYTES_PER_TRIANGLE))
        .saturating_add(pixels.saturating_mul(BYTES_PER_PIXEL))
        .saturating_add(tiles)
}

/// Vertices and triangles drawn per frame.
fn counts(scene: &Scene) -> (u64, u64) {
    scene.objects.iter().fold((0u64, 0u64), |(v, t), o| {
        (v.saturating_add(o.mesh.positions.len() as u64), t.saturating_add(o.mesh.triangles.len() as u64))
    })
}

/// `Err` when `value` is over the limit `max` called `limit`.
pub fn over(path: &std::path::Path, limit: &str, what: &str, value: u64, max: u64) -> Result<()> {
    if value > max {
        return Err(Error::input(path, Exceeded { limit, what, value, max }));
    }
    Ok(())
}

/// The message of a limit error: what, how much, the limit and how to raise it.
struct Exceeded<'a> {
    limit: &'a str,
    what: &'a str,
    value: u64,
    max: u64,
}

impl fmt::Display for Exceeded<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} {}: expected at most {} (raise with --limit {}=N)", self.value, self.what, self.max, self.limit)
    }
}
