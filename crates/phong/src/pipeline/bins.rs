//! Binning: set-up triangles sorted into the 64×64 screen tiles their
//! bounding boxes touch, in draw order, so that tiles can be rasterized
//! independently (in parallel) with their buffers in cache.

use super::setup::{Coverage, Triangles, TILE};

/// The triangles of each screen tile, in draw order, kept per setup chunk
/// (an id's high 16 bits) so that each chunk's triangles are binned by the
/// task that set them up, in parallel, and a tile reads the chunks' lists
/// one after another (chunk order is draw order).
#[derive(Clone, Debug, Default)]
pub struct Bins {
    /// Tiles across the image.
    pub tiles_x: usize,
    /// Tiles down the image.
    pub tiles_y: usize,
    chunks: Vec<ChunkBins>,
}

/// One setup chunk's bins (128-byte aligned, as [`Chunk`] is: chunks are
/// binned in parallel, side by side).
#[derive(Clone, Debug, Default)]
#[repr(align(128))]
struct ChunkBins {
    /// Per tile, the chunk's triangles touching it.
    tiles: Vec<Vec<u32>>,
    /// Triangles whose bounding box spans more than [`MAX_BINNED_TILES`]
    /// tiles, with that box in tiles: kept once here rather than in every
    /// tile's bin, so the bins' memory is at most `MAX_BINNED_TILES` entries
    /// per triangle whatever the triangles' sizes.
    large: Vec<(u32, [u16; 4])>,
}

/// The most tiles a triangle is binned into one by one; larger ones go on
/// the list every tile checks (there are few: each spans more than 16 tiles).
pub const MAX_BINNED_TILES: usize = 16;

impl ChunkBins {
    fn reset(&mut self, tiles: usize) {
        self.tiles.resize_with(tiles, Vec::new);
        self.tiles.truncate(tiles);
        self.tiles.iter_mut().for_each(Vec::clear);
        self.large.clear();
    }

    #[inline]
    fn insert(&mut self, id: u32, t: &Coverage, tiles_x: usize) {
        let [x0, y0, x1, y1] = t.bbox().map(|c| c as usize / TILE);
        if (x1 - x0 + 1) * (y1 - y0 + 1) > MAX_BINNED_TILES {
            self.large.push((id, [x0, y0, x1, y1].map(|c| c as u16)));
            return;
        }
        for ty in y0..=y1 {
            for tx in x0..=x1 {
                self.tiles[ty * tiles_x + tx].push(id);
            }
        }
    }

    /// The large triangles over tile (tx, ty), in draw order.
    fn large_over(&self, tx: u16, ty: u16) -> impl Iterator<Item = u32> + '_ {
        self.large
            .iter()
            .filter(move |(_, [x0, y0, x1, y1])| (*x0..=*x1).contains(&tx) && (*y0..=*y1).contains(&ty))
            .map(|&(id, _)| id)
    }
}

impl Bins {
    /// Empties the bins for a `width` × `height` frame, keeping their memory.
    pub fn reset(&mut self, width: u32, height: u32) {
        self.tiles_x = (width as usize).div_ceil(TILE);
        self.tiles_y = (height as usize).div_ceil(TILE);
        let tiles = self.tiles_x * self.tiles_y;
        self.chunks.iter_mut().for_each(|c| c.reset(tiles));
    }

    /// Adds triangle `id` to every tile its bounding box touches.
    #[inline]
    pub fn insert(&mut self, id: u32, t: &Coverage) {
        let c = (id >> 16) as usize;
        if self.chunks.len() <= c {
            let tiles = self.tiles_x * self.tiles_y;
            self.chunks.resize_with(c + 1, || {
                let mut b = ChunkBins::default();
                b.reset(tiles);
                b
            });
        }
        self.chunks[c].insert(id, t, self.tiles_x);
    }

    /// Adds every triangle of `triangles`: each chunk's by a task of its
    /// own, in parallel (the same bins as inserting them one by one).
    pub fn insert_all(&mut self, triangles: &Triangles) {
        self.insert_chunks(triangles, 0..triangles.chunks.len());
    }

    /// Adds the triangles of the setup chunks `chunks` only (the opaque
    /// draw calls', or the blended ones': [`super::blend`]).
    pub fn insert_chunks(&mut self, triangles: &Triangles, chunks: std::ops::Range<usize>) {
        use rayon::prelude::*;
        let (tiles, tiles_x) = (self.tiles_x * self.tiles_y, self.tiles_x);
        if self.chunks.len() < triangles.chunks.len() {
            self.chunks.resize_with(triangles.chunks.len(), Default::default);
        }
        self.chunks.par_iter_mut().zip(&triangles.chunks).enumerate().for_each(|(c, (bins, chunk))| {
            bins.reset(tiles);
            if !chunks.contains(&c) {
                return;
            }
            for (i, t) in chunk.coverage.iter().enumerate() {
                bins.insert(((c << 16) | i) as u32, t, tiles_x);
            }
        });
    }

    /// The triangles touching tile (`tx`, `ty`), in draw order: the chunks'
    /// bins one after another, each merged with its large triangles over the
    /// tile (`scratch` holds the result where there is more than one list).
    pub fn tile<'a>(&'a self, tx: usize, ty: usize, scratch: &'a mut Vec<u32>) -> &'a [u32] {
        let k = ty * self.tiles_x + tx;
        let (tx, ty) = (tx as u16, ty as u16);
        // usually one list holds them all: no copy
        let mut only: Option<&[u32]> = None;
        let mut several = false;
        for c in &self.chunks {
            let own = &c.tiles[k][..];
            if c.large_over(tx, ty).next().is_some() || (!own.is_empty() && only.is_some()) {
                several = true;
                break;
            }
            if !own.is_empty() {
                only = Some(own);
            }
        }
        if !several {
            return only.unwrap_or(&[]);
        }
        scratch.clear();
        for c in &self.chunks {
            // ids grow in draw order: merge the two sorted lists
            let mut own = c.tiles[k].iter().copied().peekable();
            for l in c.large_over(tx, ty) {
                while let Some(o) = own.next_if(|&o| o < l) {
                    scratch.push(o);
                }
                scratch.push(l);
            }
            scratch.extend(own);
        }
        scratch
    }

    /// Entries held, for the memory estimate's check.
    pub fn len(&self) -> usize {
        self.chunks.iter().map(|c| c.tiles.iter().map(Vec::len).sum::<usize>() + c.large.len()).sum()
    }

    /// Whether no triangle is binned.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}
