//! Limits on what one render may ask for, checked before the memory is
//! allocated, so that a hostile or broken file gets a one-line error instead
//! of exhausting the machine.
//!
//! The defaults are generous enough for real models (a 20-million-triangle
//! scan renders at 4K); `phong --limit NAME=N` raises or lowers any of them.
//! What a render needs is predictable from its inputs (see [`crate::pipeline::limits::memory_estimate`]
//! and docs/ROBUSTNESS.md).

use std::fmt;

use crate::error::{Error, Result};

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
    /// `memory`: bytes a render may need, by [`crate::pipeline::limits::memory_estimate`].
    pub memory: u64,
    /// `fragments`: pixels the frame's triangles cover, summed over the
    /// triangles (each counted at most as the image), by
    /// [`crate::pipeline::limits::covered_pixels`]: the rasterizer's work,
    /// which layer upon layer of hidden triangles makes unbounded.
    pub fragments: u64,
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
            // a few seconds of depth tests on two cores at worst (every
            // layer tied with the last, none found hidden a block at a time)
            fragments: 4_000_000_000,
        }
    }
}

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
        fragments: u64::MAX,
    };

    /// The names `--limit` takes, with what each bounds.
    pub const NAMES: [(&'static str, &'static str); 10] = [
        ("file-bytes", "bytes in any one file read"),
        ("triangles", "triangles drawn per frame"),
        ("vertices", "vertices shaded per frame"),
        ("texture-pixels", "width × height of a texture"),
        ("output-pixels", "width × height of the image"),
        ("gltf-items", "buffers, views, accessors, images, meshes or nodes in a glTF file"),
        ("nesting", "depth of a glTF node tree"),
        ("text-bytes", "bytes of a scene file or of a glTF file's JSON"),
        ("memory", "bytes a render may need"),
        ("fragments", "pixels the triangles of a frame cover, summed"),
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
            "fragments" => &mut self.fragments,
            _ => {
                let names: Vec<&str> = Self::NAMES.iter().map(|(n, _)| *n).collect();
                return Err(format!("unknown limit `{name}`: expected one of {}", names.join(", ")));
            }
        };
        *slot = value;
        Ok(())
    }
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
