//! The ranges of a shadow map's depths that settle most points before
//! the map is read: over blocks of 8×8 texels (the least and greatest) and
//! for each texel (a lower bound of the least of the nine PCF reads
//! there), made with the map, row of blocks by row of blocks.

use rayon::prelude::*;

use super::TILE;
use crate::simd::Isa;

const _: () = assert!(TILE.is_multiple_of(Blocks::SIDE));

/// The least and greatest of a face's depths along the axis over each
/// block of [`Blocks::SIDE`]² texels, with the texels around it (PCF's
/// neighbours). Where d − bias ≤ the least, every sample a point in the
/// block compares passes (lit = 9/9 = 1); where it is beyond the greatest,
/// none does (0): the same shares as the nine reads, from two.
#[derive(Clone, Debug, Default)]
pub struct Blocks {
    /// Blocks along a row.
    pub across: usize,
    /// By block, row by row.
    pub least: Vec<f32>,
    /// See `least`.
    pub greatest: Vec<f32>,
    /// For each texel, a lower bound of the least depth of its 3×3
    /// neighbourhood (the nine texels PCF reads there): its block's
    /// least plus q · [`Blocks::step`]. Where d − bias is at most it, every
    /// sample passes, as where it is at most a block's least; that settles
    /// most of a caster's lit side (the point's own surface, whose block's
    /// range straddles d) from one byte where PCF reads nine depths.
    /// Block by block, each block's 8×8 texels row by row in 64 bytes (one
    /// cache line: a group of nearby points reads a line or two, not a
    /// line per row), and 3 bytes more for 4-byte gathers.
    pub texels: Vec<u8>,
    /// The depth a texel's step q stands for.
    pub step: f32,
}

impl Blocks {
    /// Texels on a block's side.
    pub const SIDE: usize = 8;
    /// A block's texels (and bytes in [`Blocks::texels`]).
    pub const TEXELS: usize = Self::SIDE * Self::SIDE;

    /// Where texel (u, v)'s byte lies in [`Blocks::texels`], in a map of
    /// `across` blocks a side.
    #[inline(always)]
    pub fn texel_index(across: usize, u: usize, v: usize) -> usize {
        ((v / Self::SIDE) * across + u / Self::SIDE) * Self::TEXELS + (v % Self::SIDE) * Self::SIDE + u % Self::SIDE
    }

    /// Block rows in a band of [`TILE`] rows of texels (a row of tiles).
    pub const ROWS_PER_BAND: usize = TILE / Self::SIDE;

    /// The blocks of `linear`, the border-padded depths of a map `size`
    /// texels on a side, made anew (`reuse`: a former map's buffers).
    /// (`near`, `far`: the face's depths, which give [`Blocks::step`].)
    pub(super) fn of(linear: &[f32], size: usize, (near, far): (f32, f32), reuse: Blocks) -> Blocks {
        let mut blocks = Blocks::buffers(size, (near, far), reuse);
        let made = BlockRows::new(linear, size, blocks.step);
        blocks.bands().for_each_init(
            || BlockRows::scratch(size),
            |scratch, mut band| band.fill(&made, scratch, |_| true, |_, _| true),
        );
        blocks
    }

    /// The buffers for the blocks of a map `size` texels on a side whose
    /// depths run from `near` to `far`: `reuse`'s as they are, where it
    /// was a map of the same size and step (the rows a depth pass leaves
    /// out keep its blocks); else cleared, the blocks of an empty map
    /// (every depth infinite).
    pub(super) fn buffers(size: usize, (near, far): (f32, f32), reuse: Blocks) -> Blocks {
        let step = Self::step_of(near, far);
        let across = size.div_ceil(Self::SIDE);
        let Blocks { across: was, mut least, mut greatest, mut texels, step: was_step } = reuse;
        let kept = was == across
            && least.len() == across * across
            && greatest.len() == least.len()
            && texels.len() == across * across * Self::TEXELS + 3
            && was_step == step;
        if !kept {
            least.clear();
            least.resize(across * across, f32::INFINITY);
            greatest.clear();
            greatest.resize(across * across, f32::INFINITY);
            texels.clear();
            texels.resize(across * across * Self::TEXELS + 3, 0);
        }
        Blocks { across, least, greatest, texels, step }
    }

    /// The block rows of each band of [`TILE`] rows of texels, band by
    /// band, to be filled in parallel.
    pub(super) fn bands(&mut self) -> impl IndexedParallelIterator<Item = BandBlocks<'_>> {
        let (across, step, n) = (self.across, self.step, Self::ROWS_PER_BAND * self.across);
        let texels = self.texels[..across * across * Self::TEXELS].par_chunks_mut(n * Self::TEXELS);
        let rows = self.least.par_chunks_mut(n).zip(self.greatest.par_chunks_mut(n)).zip(texels);
        rows.enumerate().map(move |(band, ((least, greatest), texels))| BandBlocks {
            first: band * Self::ROWS_PER_BAND,
            across,
            step,
            least,
            greatest,
            texels,
        })
    }

    /// A q ≤ 254 with [`Blocks::bound`]`(least, q, step)` ≤ `m`, the
    /// greatest or near it (0 where nothing is found: the bound is then
    /// `least`, at most `m`). Branch-free, so that a row of texels
    /// vectorises: an estimate through `inv_step` (≈ 1 / step), taken down
    /// while its bound is above `m`.
    #[inline(always)]
    pub(crate) fn quantize(m: f32, least: f32, step: f32, inv_step: f32) -> u8 {
        // (NaN, where both are infinite, gives 0; in 0..=254 the conversion
        // is exact, and a plain one vectorises)
        let e = (m - least) * inv_step;
        let e = if e > 0.0 {
            if e < 254.0 {
                e
            } else {
                254.0
            }
        } else {
            0.0
        };
        // SAFETY: e is in 0..=254, not NaN.
        let mut q = unsafe { e.to_int_unchecked::<i32>() } as u8;
        q -= ((q > 0) & (Self::bound(least, q, step) > m)) as u8;
        q -= ((q > 0) & (Self::bound(least, q, step) > m)) as u8;
        if Self::bound(least, q, step) > m {
            0
        } else {
            q
        }
    }

    /// The bound of a texel's `q` in a block of least `least`.
    #[inline(always)]
    pub fn bound(least: f32, q: u8, step: f32) -> f32 {
        least + q as f32 * step
    }

    /// [`Blocks::step`] for a face whose depths run from `near` to `far`.
    fn step_of(near: f32, far: f32) -> f32 {
        let step = (far - near) / 16384.0;
        if step.is_finite() && step > 0.0 {
            step
        } else {
            0.0
        }
    }
}

/// The block rows of one band of [`TILE`] rows of texels
/// ([`Blocks::ROWS_PER_BAND`] of them, fewer in the map's last band).
pub(super) struct BandBlocks<'a> {
    /// The first one's index.
    first: usize,
    across: usize,
    step: f32,
    least: &'a mut [f32],
    greatest: &'a mut [f32],
    texels: &'a mut [u8],
}

impl BandBlocks<'_> {
    /// Fills each block (`bx`, `by`) of the band for which `want(by, bx)`,
    /// in the block rows `by` for which `rows(by)` and whose rows of
    /// texels (and the rows each side) `made` holds, a run of neighbouring
    /// blocks at a time (`scratch`: [`BlockRows::scratch`]).
    pub(super) fn fill(
        &mut self,
        made: &BlockRows,
        scratch: &mut [Vec<f32>; 3],
        rows: impl Fn(usize) -> bool,
        want: impl Fn(usize, usize) -> bool,
    ) {
        debug_assert_eq!(made.step, self.step);
        let isa = Isa::detect();
        let across = self.across;
        let texels = self.texels.chunks_mut(across * Blocks::TEXELS);
        let block_rows = self.least.chunks_mut(across).zip(self.greatest.chunks_mut(across)).zip(texels);
        for (by, ((lo, hi), texels)) in (self.first..).zip(block_rows) {
            if !made.holds(by) || !rows(by) {
                continue;
            }
            let mut bx = 0;
            while bx < across {
                if !want(by, bx) {
                    bx += 1;
                    continue;
                }
                let start = bx;
                while bx < across && want(by, bx) {
                    bx += 1;
                }
                #[cfg(target_arch = "x86_64")]
                if let Some(avx2) = isa.avx2() {
                    crate::simd::x86_64::shadow::fill_block_row(avx2, made, by, start..bx, lo, hi, texels, scratch);
                    continue;
                }
                let _ = isa;
                made.fill(by, start..bx, (lo, hi), texels, scratch, BlockRows::texel_row);
            }
        }
    }
}

/// The border-padded rows (of a map `size` texels on a side) that block
/// row `by` is made from: its texels' and one each side.
fn padded_rows_of(by: usize, size: usize) -> std::ops::Range<usize> {
    let first = by * Blocks::SIDE;
    first..(first + Blocks::SIDE + 2).min(size + 2)
}

/// The rows (or columns) of [`TILE`]s whose texels block row (or column)
/// `b` is made from, in a map `size` texels on a side: where a depth pass
/// drew into none of them, now or in the map the buffers held before, the
/// block keeps what it held, the range of an empty window.
pub(super) fn tiles_seen(b: usize, size: usize) -> std::ops::RangeInclusive<usize> {
    let first = b * Blocks::SIDE;
    first.saturating_sub(1) / TILE..=(first + Blocks::SIDE).min(size - 1) / TILE
}

/// What a map's [`Blocks`] are made from, a row of blocks at a time.
pub(crate) struct BlockRows<'a> {
    /// Border-padded depths: rows `first_row..` of the map's.
    linear: &'a [f32],
    /// The index of `linear`'s first row among the padded map's.
    first_row: usize,
    /// Texels on a side.
    size: usize,
    /// [`Blocks::step`], and about its inverse.
    pub(crate) step: f32,
    pub(crate) inv_step: f32,
}

impl<'a> BlockRows<'a> {
    /// The rows of `linear`, the border-padded depths of a map `size`
    /// texels on a side, with [`Blocks::step`] `step`.
    pub(crate) fn new(linear: &'a [f32], size: usize, step: f32) -> BlockRows<'a> {
        Self::rows(linear, 0, size, step)
    }

    /// [`BlockRows::new`] of rows `first_row..` of the padded map alone
    /// (`linear`: those rows), which make the block rows they hold.
    pub(crate) fn rows(linear: &'a [f32], first_row: usize, size: usize, step: f32) -> BlockRows<'a> {
        // (an estimate of 1 / step: quantize checks what it finds)
        BlockRows { linear, first_row, size, step, inv_step: 1.0 / step }
    }

    /// Whether these rows hold all that block row `by` is made from.
    pub(crate) fn holds(&self, by: usize) -> bool {
        let rows = padded_rows_of(by, self.size);
        let have = self.linear.len() / (self.size + 2);
        rows.start >= self.first_row && rows.end <= self.first_row + have && rows.start < rows.end
    }

    /// The scratch rows [`BlockRows::fill`] takes, for a map `size` texels on a side.
    pub(crate) fn scratch(size: usize) -> [Vec<f32>; 3] {
        [vec![0.0; size + 2], vec![0.0; size + 2], vec![0.0; size + 2]]
    }

    /// Block row `by`'s `blocks` (a range of its columns): each one's least
    /// and greatest (in `lo`, `hi`, the row's) and its texels' bounds (in
    /// `texels`, the row's, 64 bytes a block), in plain loops
    /// that vectorise (`scratch`: three rows of `size` + 2).
    /// (`texel_row`: [`BlockRows::texel_row`], or the same in another ISA.)
    #[inline(always)]
    pub(crate) fn fill(
        &self,
        by: usize,
        blocks: std::ops::Range<usize>,
        (lo, hi): (&mut [f32], &mut [f32]),
        texels: &mut [u8],
        scratch: &mut [Vec<f32>; 3],
        texel_row: impl Fn(&Self, &[f32], &[f32], &mut [u8], usize),
    ) {
        let (linear, size, stride) = (self.linear, self.size, self.size + 2);
        // the padded columns c0..c1 those blocks are made from, theirs and
        // one each side, and the texels c0..c0 + n that are theirs
        let (c0, c1) = (blocks.start * Blocks::SIDE, (blocks.end * Blocks::SIDE + 2).min(stride));
        let n = (blocks.end * Blocks::SIDE).min(size) - c0;
        let [low, high, least3] = scratch;
        let (low, high) = (&mut low[..c1 - c0], &mut high[..c1 - c0]);
        // (no NaN among the depths: plain compares, which vectorise)
        let min = |a: f32, b: f32| if b < a { b } else { a };
        let max = |a: f32, b: f32| if b > a { b } else { a };
        // padded rows by·SIDE ..= by·SIDE + SIDE + 1, the block's and
        // one each side: their least and greatest column by column
        // (the first two rows in one pass, no copy first: the same
        // operations in the same order)
        let (first, end) = (by * Blocks::SIDE, (by * Blocks::SIDE + Blocks::SIDE + 2).min(stride));
        let row = |r: usize| &linear[(r - self.first_row) * stride..][c0..c1];
        for (((l, h), &a), &b) in low.iter_mut().zip(high.iter_mut()).zip(row(first)).zip(row(first + 1)) {
            (*l, *h) = (min(a, b), max(a, b));
        }
        for r in first + 2..end {
            for ((l, h), &d) in low.iter_mut().zip(high.iter_mut()).zip(row(r)) {
                (*l, *h) = (min(*l, d), max(*h, d));
            }
        }
        // then across each block's columns (and one each side)
        let (lo, hi) = (&mut lo[blocks.clone()], &mut hi[blocks.clone()]);
        for (bx, (lo, hi)) in lo.iter_mut().zip(hi.iter_mut()).enumerate() {
            let cols = bx * Blocks::SIDE..(bx * Blocks::SIDE + Blocks::SIDE + 2).min(c1 - c0);
            *lo = low[cols.clone()].iter().fold(f32::INFINITY, |a, &b| min(a, b));
            *hi = high[cols].iter().fold(f32::NEG_INFINITY, |a, &b| max(a, b));
        }
        // each texel's bound: the least over its 3×3, padded rows and
        // columns t ..= t + 2 for texel t (rows of the last block row
        // beyond the map stay 0, a bound of the block's least)
        let texels = &mut texels[blocks.start * Blocks::TEXELS..blocks.end * Blocks::TEXELS];
        for j in 0..Blocks::SIDE.min(size - first) {
            let y = first + j;
            for (((l, &a), &b), &c) in low.iter_mut().zip(row(y)).zip(row(y + 1)).zip(row(y + 2)) {
                *l = min(min(a, b), c);
            }
            for (m, w) in least3.iter_mut().zip(low.windows(3)) {
                *m = min(min(w[0], w[1]), w[2]);
            }
            texel_row(self, &least3[..n], lo, texels, j);
        }
    }

    /// Row `j` of each block's texels (of `texels`, a block row's) from
    /// `least3` (the least of each texel's 3×3, `size` of them) and the
    /// blocks' least `lo`.
    #[inline(always)]
    pub(crate) fn texel_row(&self, least3: &[f32], lo: &[f32], texels: &mut [u8], j: usize) {
        let blocks = texels.chunks_mut(Blocks::TEXELS).zip(least3.chunks(Blocks::SIDE)).zip(lo);
        for ((block, least3), &least) in blocks {
            for (q, &m) in block[j * Blocks::SIDE..].iter_mut().zip(least3) {
                *q = Blocks::quantize(m, least, self.step, self.inv_step);
            }
        }
    }
}
