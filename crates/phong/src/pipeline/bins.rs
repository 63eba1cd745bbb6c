//! Binning: set-up triangles sorted into the 64×64 screen tiles their
//! bounding boxes touch, in draw order, so that tiles can be rasterized
//! independently (in parallel) with their buffers in cache. Front and back
//! faces are binned apart: the rasterizer takes a tile's front faces first,
//! then its back faces, most of which are then hidden
//! ([`super::raster::rasterize_tile`]); a back face is binned with its box
//! and least depth ([`BackFace`]), so that the hidden ones are found so
//! without their own data being read.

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

/// The triangles over one tile: its front faces and its back faces
/// ([`Coverage::back`]), each in draw order.
#[derive(Clone, Copy, Debug, Default)]
pub struct TileFaces<'a> {
    /// The front faces, in draw order.
    pub front: &'a [u32],
    /// The back faces, in draw order.
    pub back: &'a [BackFace],
}

/// A back face as the bins hold it: its id, and what the rasterizer's
/// hidden test asks of it (its box and its least depth), so that the
/// back faces found hidden behind a tile's front faces, most of a closed
/// mesh's, are left out without their own data being read (16 bytes in
/// the tile's list, read in order, rather than the 80 of its coverage
/// wherever it lies).
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C)]
pub struct BackFace {
    /// The triangle.
    pub id: u32,
    /// Its least window depth, [`Coverage::least_depth`].
    pub least: f32,
    /// Its pixels, as [`Coverage::bbox`].
    bbox: [u16; 4],
}

impl BackFace {
    /// Back face `id`, of coverage `t`.
    #[inline]
    pub fn of(id: u32, t: &Coverage) -> BackFace {
        BackFace { id, least: t.least_depth(), bbox: t.bbox().map(|c| c as u16) }
    }

    /// Pixels `x0..=x1`, `y0..=y1` it may cover, as [`Coverage::bbox`].
    #[inline(always)]
    pub fn bbox(&self) -> [i32; 4] {
        self.bbox.map(i32::from)
    }
}

impl<'a> TileFaces<'a> {
    /// One triangle, as a list of its own (a front face or not: a single
    /// triangle's pixels are the same in either pass).
    pub fn one(id: &'a u32) -> TileFaces<'a> {
        TileFaces { front: std::slice::from_ref(id), back: &[] }
    }

    /// How many triangles.
    pub fn len(&self) -> usize {
        self.front.len() + self.back.len()
    }

    /// Whether no triangle touches the tile.
    pub fn is_empty(&self) -> bool {
        self.front.is_empty() && self.back.is_empty()
    }

    /// The back faces' ids, in draw order.
    pub fn back_ids(&self) -> impl Iterator<Item = u32> + 'a {
        self.back.iter().map(|b| b.id)
    }

    /// Every triangle in draw order (ids grow in draw order: the two lists
    /// merged), for what must take them so (blending, multisampling).
    pub fn in_draw_order(&self) -> impl Iterator<Item = u32> + 'a {
        let (mut front, mut back) = (self.front.iter().copied().peekable(), self.back_ids().peekable());
        std::iter::from_fn(move || match (front.peek(), back.peek()) {
            (Some(f), Some(b)) if b < f => back.next(),
            (Some(_), _) => front.next(),
            (None, _) => back.next(),
        })
    }
}

/// Room for a tile's lists where [`Bins::tile`] must merge several.
#[derive(Clone, Debug, Default)]
pub struct TileScratch {
    front: Vec<u32>,
    back: Vec<BackFace>,
}

/// One setup chunk's bins (128-byte aligned, as [`Chunk`] is: chunks are
/// binned in parallel, side by side).
#[derive(Clone, Debug, Default)]
#[repr(align(128))]
struct ChunkBins {
    /// Per tile, the chunk's front faces touching it.
    front: Vec<Vec<u32>>,
    /// Per tile, the chunk's back faces touching it.
    back: Vec<Vec<BackFace>>,
    /// Triangles whose bounding box spans more than [`MAX_BINNED_TILES`]
    /// tiles (each as a [`BackFace`], whichever way it faces), with that
    /// box in tiles and whether they face away: kept once
    /// here rather than in every tile's bin, so the bins' memory is at most
    /// `MAX_BINNED_TILES` entries per triangle whatever the triangles' sizes.
    large: Vec<(BackFace, [u16; 4], bool)>,
}

/// The most tiles a triangle is binned into one by one; larger ones go on
/// the list every tile checks (there are few: each spans more than 16 tiles).
pub const MAX_BINNED_TILES: usize = 16;

impl ChunkBins {
    fn reset(&mut self, tiles: usize) {
        fn empty<T>(lists: &mut Vec<Vec<T>>, tiles: usize) {
            lists.resize_with(tiles, Vec::new);
            lists.truncate(tiles);
            lists.iter_mut().for_each(Vec::clear);
        }
        empty(&mut self.front, tiles);
        empty(&mut self.back, tiles);
        self.large.clear();
    }

    #[inline]
    fn insert(&mut self, id: u32, t: &Coverage, tiles_x: usize) {
        let [x0, y0, x1, y1] = t.bbox().map(|c| c as usize / TILE);
        if (x1 - x0 + 1) * (y1 - y0 + 1) > MAX_BINNED_TILES {
            self.large.push((BackFace::of(id, t), [x0, y0, x1, y1].map(|c| c as u16), t.back));
            return;
        }
        let back = t.back.then(|| BackFace::of(id, t));
        for ty in y0..=y1 {
            for tx in x0..=x1 {
                match back {
                    Some(b) => self.back[ty * tiles_x + tx].push(b),
                    None => self.front[ty * tiles_x + tx].push(id),
                }
            }
        }
    }

    /// The large triangles over tile (tx, ty) facing `back` or not, in draw
    /// order.
    fn large_over(&self, tx: u16, ty: u16, back: bool) -> impl Iterator<Item = BackFace> + '_ {
        self.large.iter().filter(move |(_, tiles, b)| *b == back && over(tiles, tx, ty)).map(|&(face, _, _)| face)
    }

    /// Whether some large triangle of the chunk lies over tile (tx, ty).
    fn any_large_over(&self, tx: u16, ty: u16) -> bool {
        self.large.iter().any(|(_, tiles, _)| over(tiles, tx, ty))
    }
}

/// Whether the box of tiles `[x0, y0, x1, y1]` holds tile (tx, ty).
fn over(&[x0, y0, x1, y1]: &[u16; 4], tx: u16, ty: u16) -> bool {
    (x0..=x1).contains(&tx) && (y0..=y1).contains(&ty)
}

/// `own` (in draw order) and `large` (in draw order too) merged into `out`.
fn merge<T: Copy>(own: &[T], large: impl Iterator<Item = T>, id: impl Fn(&T) -> u32, out: &mut Vec<T>) {
    let mut own = own.iter().copied().peekable();
    for l in large {
        while let Some(o) = own.next_if(|o| id(o) < id(&l)) {
            out.push(o);
        }
        out.push(l);
    }
    out.extend(own);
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

    /// The triangles touching tile (`tx`, `ty`), front and back faces apart,
    /// each in draw order: the chunks' bins one after another, each merged
    /// with its large triangles over the tile (`scratch` holds the result
    /// where there is more than one list of each).
    pub fn tile<'a>(&'a self, tx: usize, ty: usize, scratch: &'a mut TileScratch) -> TileFaces<'a> {
        let k = ty * self.tiles_x + tx;
        let (tx, ty) = (tx as u16, ty as u16);
        // usually one chunk's lists hold them all: no copy
        let mut only: Option<&ChunkBins> = None;
        let mut several = false;
        for c in &self.chunks {
            let large = c.any_large_over(tx, ty);
            if !large && c.front[k].is_empty() && c.back[k].is_empty() {
                continue;
            }
            if large || only.is_some() {
                several = true;
                break;
            }
            only = Some(c);
        }
        if !several {
            return only.map_or_else(TileFaces::default, |c| TileFaces { front: &c.front[k], back: &c.back[k] });
        }
        scratch.front.clear();
        scratch.back.clear();
        for c in &self.chunks {
            merge(&c.front[k], c.large_over(tx, ty, false).map(|f| f.id), |&id| id, &mut scratch.front);
            merge(&c.back[k], c.large_over(tx, ty, true), |b| b.id, &mut scratch.back);
        }
        TileFaces { front: &scratch.front, back: &scratch.back }
    }

    /// Entries held, for the memory estimate's check.
    pub fn len(&self) -> usize {
        let entries = |c: &ChunkBins| {
            c.front.iter().map(Vec::len).sum::<usize>() + c.back.iter().map(Vec::len).sum::<usize>() + c.large.len()
        };
        self.chunks.iter().map(entries).sum()
    }

    /// Whether no triangle is binned.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}
