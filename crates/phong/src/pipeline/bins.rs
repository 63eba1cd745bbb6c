//! Binning: set-up triangles sorted into the 64×64 screen tiles their
//! bounding boxes touch, in draw order, so that tiles can be rasterized
//! independently (in parallel) with their buffers in cache. Front and back
//! faces are binned apart: the rasterizer takes a tile's front faces first,
//! then its back faces, most of which are then hidden
//! ([`super::raster::rasterize_tile`]), and so never reads a back face's
//! data while it draws the front ones.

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
pub struct TileIds<'a> {
    /// The front faces, in draw order.
    pub front: &'a [u32],
    /// The back faces, in draw order.
    pub back: &'a [u32],
}

impl<'a> TileIds<'a> {
    /// One triangle, as a list of its own (a front face or not: a single
    /// triangle's pixels are the same in either pass).
    pub fn one(id: &'a u32) -> TileIds<'a> {
        TileIds { front: std::slice::from_ref(id), back: &[] }
    }

    /// How many triangles.
    pub fn len(&self) -> usize {
        self.front.len() + self.back.len()
    }

    /// Whether no triangle touches the tile.
    pub fn is_empty(&self) -> bool {
        self.front.is_empty() && self.back.is_empty()
    }

    /// Every triangle in draw order (ids grow in draw order: the two lists
    /// merged), for what must take them so (blending, multisampling).
    pub fn in_draw_order(&self) -> impl Iterator<Item = u32> + 'a {
        let (mut front, mut back) = (self.front.iter().copied().peekable(), self.back.iter().copied().peekable());
        std::iter::from_fn(move || match (front.peek(), back.peek()) {
            (Some(f), Some(b)) if b < f => back.next(),
            (Some(_), _) => front.next(),
            (None, _) => back.next(),
        })
    }
}

/// One setup chunk's bins (128-byte aligned, as [`Chunk`] is: chunks are
/// binned in parallel, side by side).
#[derive(Clone, Debug, Default)]
#[repr(align(128))]
struct ChunkBins {
    /// Per tile, the chunk's front faces touching it.
    front: Vec<Vec<u32>>,
    /// Per tile, the chunk's back faces touching it.
    back: Vec<Vec<u32>>,
    /// Triangles whose bounding box spans more than [`MAX_BINNED_TILES`]
    /// tiles, with that box in tiles and whether they face away: kept once
    /// here rather than in every tile's bin, so the bins' memory is at most
    /// `MAX_BINNED_TILES` entries per triangle whatever the triangles' sizes.
    large: Vec<(u32, [u16; 4], bool)>,
}

/// The most tiles a triangle is binned into one by one; larger ones go on
/// the list every tile checks (there are few: each spans more than 16 tiles).
pub const MAX_BINNED_TILES: usize = 16;

impl ChunkBins {
    fn reset(&mut self, tiles: usize) {
        for lists in [&mut self.front, &mut self.back] {
            lists.resize_with(tiles, Vec::new);
            lists.truncate(tiles);
            lists.iter_mut().for_each(Vec::clear);
        }
        self.large.clear();
    }

    #[inline]
    fn insert(&mut self, id: u32, t: &Coverage, tiles_x: usize) {
        let [x0, y0, x1, y1] = t.bbox().map(|c| c as usize / TILE);
        if (x1 - x0 + 1) * (y1 - y0 + 1) > MAX_BINNED_TILES {
            self.large.push((id, [x0, y0, x1, y1].map(|c| c as u16), t.back));
            return;
        }
        let lists = if t.back { &mut self.back } else { &mut self.front };
        for ty in y0..=y1 {
            for tx in x0..=x1 {
                lists[ty * tiles_x + tx].push(id);
            }
        }
    }

    /// The large triangles over tile (tx, ty) facing `back` or not, in draw
    /// order.
    fn large_over(&self, tx: u16, ty: u16, back: bool) -> impl Iterator<Item = u32> + '_ {
        self.large
            .iter()
            .filter(move |(_, [x0, y0, x1, y1], b)| {
                *b == back && (*x0..=*x1).contains(&tx) && (*y0..=*y1).contains(&ty)
            })
            .map(|&(id, _, _)| id)
    }

    /// Whether some large triangle of the chunk lies over tile (tx, ty).
    fn any_large_over(&self, tx: u16, ty: u16) -> bool {
        self.large.iter().any(|(_, [x0, y0, x1, y1], _)| (*x0..=*x1).contains(&tx) && (*y0..=*y1).contains(&ty))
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

    /// The triangles touching tile (`tx`, `ty`), front and back faces apart,
    /// each in draw order: the chunks' bins one after another, each merged
    /// with its large triangles over the tile (`scratch` holds the result
    /// where there is more than one list of each).
    pub fn tile<'a>(&'a self, tx: usize, ty: usize, scratch: &'a mut Vec<u32>) -> TileIds<'a> {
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
            return only.map_or_else(TileIds::default, |c| TileIds { front: &c.front[k], back: &c.back[k] });
        }
        scratch.clear();
        let mut fronts = 0;
        for back in [false, true] {
            for c in &self.chunks {
                // ids grow in draw order: merge the two sorted lists
                let lists = if back { &c.back } else { &c.front };
                let mut own = lists[k].iter().copied().peekable();
                for l in c.large_over(tx, ty, back) {
                    while let Some(o) = own.next_if(|&o| o < l) {
                        scratch.push(o);
                    }
                    scratch.push(l);
                }
                scratch.extend(own);
            }
            if !back {
                fronts = scratch.len();
            }
        }
        let (front, back) = scratch.split_at(fronts);
        TileIds { front, back }
    }

    /// Entries held, for the memory estimate's check.
    pub fn len(&self) -> usize {
        self.chunks.iter().map(|c| c.front.iter().chain(&c.back).map(Vec::len).sum::<usize>() + c.large.len()).sum()
    }

    /// Whether no triangle is binned.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}
