//! `--depth`, `--normals`, `--positions` and `--ids`: a frame's attachments
//! (`phong::pipeline::attachments`) as NumPy `.npy` files, which
//! `numpy.load` reads: depth H×W float32 (+inf where nothing is drawn),
//! normals and positions H×W×3 float32 (0 where empty), ids H×W×2 int32
//! (object, triangle; −1 where empty). Written atomically, like images.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use npyz::WriterBuilder;

/// Which files to write, where.
#[derive(clap::Args, Clone, Debug, Default)]
pub struct NpyArgs {
    /// Also write each pixel's depth along the view axis (H×W float32, +inf where empty) as .npy
    #[arg(long, value_name = "FILE.npy")]
    pub depth: Option<PathBuf>,
    /// Also write the world-space normal n each pixel was lit with (H×W×3 float32) as .npy
    #[arg(long, value_name = "FILE.npy")]
    pub normals: Option<PathBuf>,
    /// Also write each pixel's world-space position p (H×W×3 float32) as .npy
    #[arg(long, value_name = "FILE.npy")]
    pub positions: Option<PathBuf>,
    /// Also write each pixel's object and mesh triangle (H×W×2 int32, −1 where empty) as .npy
    #[arg(long, value_name = "FILE.npy")]
    pub ids: Option<PathBuf>,
}

impl NpyArgs {
    /// Whether any file is asked for.
    pub fn any(&self) -> bool {
        self.depth.is_some() || self.normals.is_some() || self.positions.is_some() || self.ids.is_some()
    }

    /// What the attachment pass must fill.
    pub fn wanted(&self) -> phong::Wanted {
        phong::Wanted { position: self.positions.is_some(), normal: self.normals.is_some(), ids: self.ids.is_some() }
    }

    /// Writes the files asked for from `a`.
    pub fn write(&self, a: &phong::Attachments) -> Result<()> {
        let (h, w) = (a.height as u64, a.width as u64);
        if let Some(p) = &self.depth {
            write(p, &[h, w], a.depth.iter().copied())?;
        }
        if let Some(p) = &self.normals {
            write(p, &[h, w, 3], a.normal.iter().flatten().copied())?;
        }
        if let Some(p) = &self.positions {
            write(p, &[h, w, 3], a.position.iter().flatten().copied())?;
        }
        if let Some(p) = &self.ids {
            write(p, &[h, w, 2], a.object.iter().zip(&a.triangle).flat_map(|(&o, &t)| [o, t]))?;
        }
        Ok(())
    }
}

/// An array of `shape`, its values in C order, as an .npy file at `path`.
pub fn write<T: npyz::AutoSerialize>(path: &Path, shape: &[u64], values: impl Iterator<Item = T>) -> Result<()> {
    let _guard = crate::interrupt::Cleanup::new(&phong::temp_path(path));
    phong::write_atomically(path, |w| encode(w, shape, values))
        .with_context(|| format!("{}: cannot write the array", path.display()))
}

/// An array of `shape`, its values in C order, as .npy bytes into `out`.
pub fn encode<T: npyz::AutoSerialize>(
    out: impl std::io::Write,
    shape: &[u64],
    values: impl Iterator<Item = T>,
) -> std::io::Result<()> {
    let mut npy = npyz::WriteOptions::new().default_dtype().shape(shape).writer(out).begin_nd()?;
    npy.extend(values)?;
    npy.finish()
}

/// The depth of `a` as .npy bytes (what `phong batch --depth` writes
/// beside each image).
pub fn depth_bytes(a: &phong::Attachments) -> Result<Vec<u8>> {
    let mut out = Vec::new();
    encode(&mut out, &[a.height as u64, a.width as u64], a.depth.iter().copied()).context("cannot encode the depth")?;
    Ok(out)
}
