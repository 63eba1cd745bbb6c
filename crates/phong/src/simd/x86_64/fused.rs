//! The chapter's own case in one pass, on CPUs with AVX2: for each group of
//! eight pixels of a tile, the winning fragments' varyings are interpolated,
//! the fragment shader runs and the colour goes to the framebuffer, without
//! the tile-sized varying arrays in between. This is what llvmpipe does when
//! it compiles the shader into its rasterizer's loop.
//!
//! The tile is walked eight columns of two rows at a time. Where each of
//! the two rows holds one triangle or none (inside large triangles), they
//! are two groups of eight of a row, read as they lie in the tile's arrays;
//! elsewhere two groups of four columns by two rows (lanes 0–3 of a row, 4–7
//! of the row below, each array read as two 16-byte halves), as a GPU
//! shades quads: on small triangles such a group meets fewer of them (the
//! bunny's rows of eight hold 4.45 triangles each, fours of two rows a
//! quarter fewer), and each triangle a group meets costs it every varying's
//! plane in all eight lanes.
//!
//! ```text
//! a = a₀ + λ₁·d₁ + λ₂·d₂          (1/w and the varyings over w, per pixel)
//! n = normalize(a_n / a_w)   v = normalize(a_v / a_w)   m_d = texture(s_tex0, a_uv / a_w)
//! colour = Σ_lights [ max(n·l, 0) s_d ⊗ m_d + max(r·v, 0)^sh s_s ⊗ m_s + s_a ⊗ m_a ] + m_e
//! ```
//!
//! It covers what the chapter's scenes need: Phong shading, directional
//! lights, the chapter's specular term, nearest or bilinear textures (or
//! none), linear colour, one-sided lighting, any selection of terms. Every
//! other case takes the general path ([`crate::pipeline::raster::interpolate`], then
//! [`crate::pipeline::fragment::shade_tile`]). The operations are those of
//! [`crate::pipeline::setup::Interpolants::interpolate`], [`crate::pipeline::fragment::shade_fragment`]
//! and [`crate::lighting::phong`] in the same order, so the bytes are the
//! same as the general path's (a test compares them).

use std::arch::x86_64::*;

use glam::Vec3;

mod output;
pub use output::clear_tile;
use output::{pack_rgb8, stream_row, with_background, write, write_rgb8};

use super::{Avx2, F8};
use crate::lighting::{self, Facing, Model, Surface, MAX_SHADOWED_LIGHTS};
use crate::options::Filter;
use crate::pipeline::fragment::{FragmentUniforms, Path, TileTarget};
use crate::pipeline::output::TileRows;
use crate::pipeline::raster::TileFragments;
use crate::pipeline::rays::PixelRays;
use crate::pipeline::setup::{Triangles, TILE};
use crate::pipeline::shadow::ShadowMaps;
use crate::simd::{Isa, Simd, V3};
use crate::texture::Texture;

/// What the fused pass needs of one draw call: its texture and the model's
/// constants ([`lighting::Model`], the chapter's case).
#[derive(Clone, Debug)]
pub struct Kernel<'a> {
    avx2: Avx2,
    texture: Option<(&'a Texture, Filter)>,
    /// m_d without a texture.
    diffuse: Vec3,
    model: Model,
    /// The frame's shadow maps, where the draw call's lights cast shadows,
    /// and the rays that give each fragment its world position.
    shadows: Option<(&'a ShadowMaps, PixelRays)>,
}

impl<'a> Kernel<'a> {
    /// The kernel for draw call `u`, if the fused pass computes it
    /// ([`Path::Fused`]).
    pub fn new(avx2: Avx2, u: &'a FragmentUniforms<'a>) -> Option<Kernel<'a>> {
        if u.path() != Path::Fused {
            return None;
        }
        Some(Kernel {
            avx2,
            texture: u.texture.map(|t| (t, u.filter)),
            diffuse: u.material.diffuse,
            model: u.model.clone(),
            shadows: u.shadows.filter(|_| u.model.shadowed()).map(|maps| (maps, u.rays)),
        })
    }
}

/// The kernels of every draw call, if this CPU has AVX2 and the fused
/// pass computes them all.
pub fn kernels<'a>(isa: Isa, uniforms: &'a [FragmentUniforms<'a>]) -> Option<Vec<Kernel<'a>>> {
    let avx2 = isa.avx2()?;
    uniforms.iter().map(|u| Kernel::new(avx2, u)).collect()
}

/// Interpolates, shades and writes every fragment of the tile in `f`
/// (rasterized, not interpolated), eight columns of two rows at a time,
/// `clear` where there is none, and leaves its depth cleared for the next
/// tile.
/// `in_reach`: whether a fragment of the tile may fall inside a shadow map
/// ([`crate::pipeline::shadow::Reach`]); where not, every share lit is 1
/// and the test is left out.
pub fn shade_tile(
    kernels: &[Kernel],
    triangles: &Triangles,
    f: &mut TileFragments,
    target: TileTarget,
    clear: [u8; 3],
    rows: &mut TileRows,
    in_reach: bool,
) {
    // SAFETY: a kernel holds an AVX2 token, made only on a CPU with AVX2
    // (an empty list has no tile to shade).
    // (the flat normals' path only where there are any: compiled without
    // it, the loop is as compact as it was before for smooth meshes)
    if kernels.is_empty() {
        return;
    }
    // (and the shadow test only where some light casts shadows)
    let shadowed = in_reach && kernels.iter().any(|k| k.shadows.is_some());
    unsafe {
        match (triangles.any_flat(), shadowed) {
            (true, false) => shade_tile_avx2::<true, false>(kernels, triangles, f, target, clear, rows),
            (false, false) => shade_tile_avx2::<false, false>(kernels, triangles, f, target, clear, rows),
            (true, true) => shade_tile_avx2::<true, true>(kernels, triangles, f, target, clear, rows),
            (false, true) => shade_tile_avx2::<false, true>(kernels, triangles, f, target, clear, rows),
        }
    }
}

/// A triangle's interpolants as vectors (each value in all eight lanes),
/// kept while consecutive groups of a row come from the same triangle, as
/// most do: the broadcasts then happen once per run, not once per group.
/// A flat normal is normalised here, once for the triangle, and what the
/// lights need of it found (the same bits as in every lane).
struct Broadcast {
    id: u32,
    attrs: [[__m256; 9]; 3],
    draw: usize,
    /// Whether the triangle's normal is flat (kept as it is, not over w).
    flat: bool,
    /// With a flat normal and at most [`FACES`] lights (`lit`): n,
    /// normalised, and each light's [`Facing`].
    normal: [__m256; 3],
    faces: [Facing<F8>; FACES],
    faced: bool,
    /// With `faced`, each shadowing light's bias at n, by slot, where it
    /// depends on n alone.
    biases: [Option<F8>; MAX_SHADOWED_LIGHTS],
}

/// The most lights whose [`Facing`] a flat triangle keeps.
const FACES: usize = 4;

impl Broadcast {
    /// # Safety
    /// The CPU must support AVX2.
    #[inline(always)]
    unsafe fn load<const FLAT: bool>(&mut self, kernels: &[Kernel], triangles: &Triangles, id: u32) {
        // SAFETY: AVX2 is this function's precondition (light_flat's too); these intrinsics touch no memory.
        unsafe {
            let tri = triangles.interpolants(id);
            for (v, a) in self.attrs.iter_mut().zip(&tri.attrs) {
                for j in 0..9 {
                    v[j] = _mm256_set1_ps(a[j]);
                }
            }
            self.draw = tri.draw_call() as usize;
            self.flat = FLAT && tri.flat_normal();
            self.faced = false;
            if self.flat {
                self.light_flat(&kernels[self.draw]);
            }
            self.id = id;
        }
    }

    /// A flat triangle's n, normalised, and what each light needs of it
    /// (out of line: once per run of groups, and only for flat triangles).
    #[inline(never)]
    #[target_feature(enable = "avx2")]
    fn light_flat(&mut self, kernel: &Kernel) {
        let a = &self.attrs[0];
        let t = kernel.avx2;
        self.normal = normalize(t, [a[1], a[2], a[3]]);
        self.faced = kernel.model.lights.len() <= FACES;
        if self.faced {
            for (face, light) in self.faces.iter_mut().zip(&kernel.model.lights) {
                *face = lighting::facing(t, light, lanes(t, self.normal), V3::splat(t, light.light.direction));
            }
            self.biases = [None; MAX_SHADOWED_LIGHTS];
            if let Some((maps, _)) = kernel.shadows {
                for light in &kernel.model.lights {
                    if let Some((slot, map)) = light.shadow_slot.and_then(|s| Some((s, maps.map(s)?))) {
                        self.biases[slot] = super::shadow::flat_bias(t, map, &light.light, lanes(t, self.normal));
                    }
                }
            }
        }
    }
}

/// # Safety
/// The CPU must support AVX2.
#[target_feature(enable = "avx2")]
unsafe fn shade_tile_avx2<const FLAT: bool, const SHADOWED: bool>(
    kernels: &[Kernel],
    triangles: &Triangles,
    f: &mut TileFragments,
    target: TileTarget,
    clear: [u8; 3],
    rows: &mut TileRows,
) {
    // SAFETY: AVX2 is this function's precondition; each pointer below points into `line` or `line_b` (3·x + 32 ≤ their length, x ≤ TILE − 8), and each group is within the tile's arrays: k = y·TILE + x with y even and x a multiple of 8, so eight lanes at k and at k + TILE (y + 1 < TILE, as TILE is even), and the fours at k + 4 and k + TILE + 4.
    unsafe {
        let one = _mm256_set1_ps(1.0);
        let background = _mm256_set1_epi32(u32::from_le_bytes([clear[0], clear[1], clear[2], 0]) as i32);
        // each pair of rows is shaded into `line` and `line_b`, then streamed
        // to the framebuffer; a group's bytes as one 32-byte store of 24 (a
        // row of eight) or a 16-byte store of 12 in each (four by two), the
        // next group's store, or the end of the buffer, taking the rest
        let mut line = [0u8; TILE * 3 + 16];
        let mut line_b = [0u8; TILE * 3 + 16];
        let avx2 = kernels[0].avx2;
        let ones = lanes(avx2, [one; 3]);
        let unlit = Facing { n_dot_l: avx2.f8(one), diffuse_light: ones, r: ones };
        let cached = Broadcast {
            id: u32::MAX,
            attrs: [[one; 9]; 3],
            draw: 0,
            flat: false,
            normal: [one; 3],
            faces: [unlit; FACES],
            faced: false,
            biases: [None; MAX_SHADOWED_LIGHTS],
        };
        // one draw call (most scenes): no sorting of fragments by draw call
        let one_kernel = kernels.len() == 1;
        // the varyings read: the texture coordinates (the last two) only where
        // a draw call has a texture
        let varyings = if kernels.iter().any(|k| k.texture.is_some()) { 9 } else { 7 };
        let mut g = Group::<FLAT, SHADOWED> { kernels, triangles, f, cached, background, one_kernel, varyings, avx2 };
        // (a last row alone: the row below it, in the tile's arrays but
        // outside the image, holds no fragment and is not streamed)
        for y in (0..target.tile_h).step_by(2) {
            // the rasterizer's groups of eight may leave fragments right of
            // the image's edge, up to their end: those are visited too, for
            // their depths to be left clear
            for x in (0..target.tile_w.next_multiple_of(8)).step_by(8) {
                // eight columns of two rows: as two rows of eight where each
                // row has one triangle or none (inside large triangles), else
                // as two groups of four columns by two rows
                let k = y * TILE + x;
                // the first pixel in the image (the shadow test's rays)
                let pixel = ((target.ox + x) as f32, (target.oy + y) as f32);
                // SAFETY: x ≤ TILE − 8, so 3·x + 32 ≤ line.len()
                let out = (line.as_mut_ptr().add(3 * x), line_b.as_mut_ptr().add(3 * x));
                match (g.row_of_one(k), g.row_of_one(k + TILE)) {
                    (Some(None), Some(None)) => {
                        // (no fragment: the depths are clear already)
                        write::<false>(background, (out.0, out.0));
                        write::<false>(background, (out.1, out.1));
                    }
                    (Some(a), Some(b)) => {
                        if FLAT && a.is_some() && a == b && g.flat_pair(k, pixel, out) {
                            continue;
                        }
                        g.group::<false>(k, pixel, (out.0, out.0));
                        g.group::<false>(k + TILE, (pixel.0, pixel.1 + 1.0), (out.1, out.1));
                    }
                    _ => {
                        g.group::<true>(k, pixel, out);
                        g.group::<true>(k + 4, (pixel.0 + 4.0, pixel.1), (out.0.add(12), out.1.add(12)));
                    }
                }
            }
            stream_row(rows.row(y), &line);
            if y + 1 < target.tile_h {
                // (the row below, where it is in the image)
                stream_row(rows.row(y + 1), &line_b);
            }
        }
        _mm_sfence();
        f.depth_is_clear = true;
    }
}

/// What a tile's groups share as [`shade_tile_avx2`] walks them: the draw
/// calls' kernels, the triangles, the tile's fragments, and the last
/// triangle's broadcast values.
struct Group<'g, 'k, const FLAT: bool, const SHADOWED: bool> {
    kernels: &'g [Kernel<'k>],
    triangles: &'g Triangles,
    f: &'g mut TileFragments,
    cached: Broadcast,
    background: __m256i,
    one_kernel: bool,
    /// The varyings read: the texture coordinates (the last two) only
    /// where a draw call has a texture.
    varyings: usize,
    avx2: Avx2,
}

impl<const FLAT: bool, const SHADOWED: bool> Group<'_, '_, FLAT, SHADOWED> {
    /// The eight pixels of a row from `k` (a multiple of 8): `Some(None)`
    /// where none holds a fragment, `Some(Some(id))` where triangle `id`
    /// holds all eight, `None` otherwise.
    ///
    /// # Safety
    /// The CPU must support AVX2; `k + 8 ≤ TILE²`.
    #[inline(always)]
    unsafe fn row_of_one(&self, k: usize) -> Option<Option<u32>> {
        // SAFETY: AVX2 is this function's precondition; k is a multiple of 8 with k + 8 ≤ TILE²: eight lanes of the 32-byte aligned arrays.
        unsafe {
            let depth = _mm256_load_ps(self.f.depth.as_ptr().add(k));
            let covered = _mm256_movemask_ps(_mm256_cmp_ps::<_CMP_LT_OQ>(depth, _mm256_set1_ps(1.0)));
            if covered == 0 {
                return Some(None);
            }
            let id = self.f.triangle[k];
            let ids = _mm256_load_si256(self.f.triangle.as_ptr().add(k) as *const __m256i);
            let same = _mm256_movemask_ps(_mm256_castsi256_ps(_mm256_cmpeq_epi32(ids, _mm256_set1_epi32(id as i32))));
            (covered == 0xff && same == 0xff).then_some(Some(id))
        }
    }

    /// Two rows of eight from `k` (the row at `k` and the one below) that
    /// one triangle holds wholly, where it is flat and its lights' values
    /// were found once: shaded side by side ([`shade_pair`], two chains of
    /// dependent operations the processor overlaps). False, with nothing
    /// done, where the triangle's normal is not flat or it has too many
    /// lights.
    ///
    /// # Safety
    /// The CPU must support AVX2; `k` a multiple of 8 with `k + TILE + 8 ≤
    /// TILE²`, `out` as [`write`]`::<false>`'s at both.
    #[inline(always)]
    unsafe fn flat_pair(&mut self, k: usize, pixel: (f32, f32), out: (*mut u8, *mut u8)) -> bool {
        // SAFETY: AVX2 is this function's precondition; the accesses are eight lanes at k and at k + TILE, within the tile's 32-byte aligned arrays.
        unsafe {
            let id = self.f.triangle[k];
            if self.cached.id != id {
                self.cached.load::<FLAT>(self.kernels, self.triangles, id);
            }
            if !self.cached.faced {
                return false;
            }
            let (one, avx2, varyings) = (_mm256_set1_ps(1.0), self.avx2, self.varyings);
            // the depth buffer left clear for the next tile
            _mm256_store_ps(self.f.depth.as_mut_ptr().add(k), one);
            _mm256_store_ps(self.f.depth.as_mut_ptr().add(k + TILE), one);
            let (l1, l2) = (self.f.lambda1.as_ptr(), self.f.lambda2.as_ptr());
            let (l1a, l2a) = (_mm256_load_ps(l1.add(k)), _mm256_load_ps(l2.add(k)));
            let (l1b, l2b) = (_mm256_load_ps(l1.add(k + TILE)), _mm256_load_ps(l2.add(k + TILE)));
            let (v0, w0) = flat_values(avx2, &self.cached.attrs, l1a, l2a, varyings);
            let (v1, w1) = flat_values(avx2, &self.cached.attrs, l1b, l2b, varyings);
            let kernel = &self.kernels[self.cached.draw];
            let below = (pixel.0, pixel.1 + 1.0);
            let at = [At { w: w0, pixel, quad: false }, At { w: w1, pixel: below, quad: false }];
            let [c0, c1] = shade_pair::<SHADOWED>(kernel, self.cached.normal, &self.cached, [&v0, &v1], at);
            write_rgb8::<false>(c0, (out.0, out.0));
            write_rgb8::<false>(c1, (out.1, out.1));
            true
        }
    }

    /// Interpolates, shades and writes the group at `k` (its first pixel
    /// `pixel` in the image): with `QUAD`, four pixels of the row at `k`
    /// and the four below (`k` a multiple of 4), written to `out.0` and
    /// `out.1`; else eight of the row (`k` a multiple of 8), to `out.0`.
    ///
    /// # Safety
    /// The CPU must support AVX2; `k` within the tile with its group
    /// (`k + TILE + 4 ≤ TILE²`, or `k + 8 ≤ TILE²`), `out` as [`write`]'s.
    #[inline(always)]
    unsafe fn group<const QUAD: bool>(&mut self, k: usize, pixel: (f32, f32), out: (*mut u8, *mut u8)) {
        let Group { kernels, triangles, ref mut f, ref mut cached, background, one_kernel, varyings, avx2 } = *self;
        // SAFETY: AVX2 is this function's precondition; the loads and stores are of the group's lanes at k (load8, store8), within the tile's arrays (precondition), and of local arrays.
        unsafe {
            let one = _mm256_set1_ps(1.0);
            let depth = f.depth.as_mut_ptr().add(k);
            let covered = _mm256_movemask_ps(_mm256_cmp_ps::<_CMP_LT_OQ>(load8::<QUAD>(depth), one)) as u32;
            if covered == 0 {
                write::<QUAD>(background, out);
                return;
            }
            // the depth buffer left clear for the next tile
            store8::<QUAD>(depth, one);
            let ids = _mm256_castps_si256(load8::<QUAD>(f.triangle.as_ptr().add(k) as *const f32));
            let l1 = load8::<QUAD>(f.lambda1.as_ptr().add(k));
            let l2 = load8::<QUAD>(f.lambda2.as_ptr().add(k));
            let id = f.triangle[k];
            let same_triangle = _mm256_cmpeq_epi32(ids, _mm256_set1_epi32(id as i32));
            if covered == 0xff && _mm256_movemask_ps(_mm256_castsi256_ps(same_triangle)) == 0xff {
                // the most common group inside a large triangle: all eight
                // pixels, one triangle, no bookkeeping
                if cached.id != id {
                    cached.load::<FLAT>(kernels, triangles, id);
                }
                let [base, d1, d2] = &cached.attrs;
                let kernel = &kernels[cached.draw];
                if FLAT && cached.faced {
                    // a flat normal, normalised once with what the lights
                    // need of it: the other values (flat_values)
                    let (v, w) = flat_values(avx2, &cached.attrs, l1, l2, varyings);
                    let at = At { w, pixel, quad: QUAD };
                    write_rgb8::<QUAD>(shade::<true, SHADOWED>(kernel, cached.normal, cached, &v, 0xff, at), out);
                    return;
                }
                let mut a = [one; 9];
                for j in 0..varyings {
                    a[j] = plane(avx2, base[j], d1[j], d2[j], l1, l2);
                }
                let w = _mm256_div_ps(one, a[0]);
                // (a flat normal as it is)
                let normal_w = if FLAT && cached.flat { one } else { w };
                let mut v = [one; 8];
                for j in 0..8 {
                    v[j] = _mm256_mul_ps(a[j + 1], if j < 3 { normal_w } else { w });
                }
                let n = normalize(avx2, [v[0], v[1], v[2]]);
                let at = At { w, pixel, quad: QUAD };
                let c = shade::<false, SHADOWED>(kernel, n, cached, &[v[3], v[4], v[5], v[6], v[7]], 0xff, at);
                write_rgb8::<QUAD>(c, out);
                return;
            }
            let mut id_at = [0u32; 8];
            _mm256_storeu_si256(id_at.as_mut_ptr() as *mut __m256i, ids);
            // a = base + λ1·d1 + λ2·d2 for each triangle among the eight
            let mut a = [one; 9];
            let mut draws = _mm256_setzero_si256();
            // the lanes of flat normals (kept as they are, not times w)
            let mut flat = _mm256_setzero_ps();
            let mut left = covered;
            let mut first = true;
            while left != 0 {
                let id = id_at[left.trailing_zeros() as usize];
                let mine = _mm256_cmpeq_epi32(ids, _mm256_set1_epi32(id as i32));
                let mine_bits = _mm256_movemask_ps(_mm256_castsi256_ps(mine)) as u32 & covered;
                left &= !mine_bits;
                let tri = triangles.interpolants(id);
                let [base, d1, d2] = &tri.attrs;
                let whole = first && mine_bits == covered;
                let mine_ps = _mm256_castsi256_ps(mine);
                for j in 0..varyings {
                    let (a0, d1, d2) = (_mm256_set1_ps(base[j]), _mm256_set1_ps(d1[j]), _mm256_set1_ps(d2[j]));
                    let v = plane(avx2, a0, d1, d2, l1, l2);
                    a[j] = if whole { v } else { _mm256_blendv_ps(a[j], v, mine_ps) };
                }
                first = false;
                if FLAT && tri.flat_normal() {
                    flat = _mm256_or_ps(flat, mine_ps);
                }
                if !one_kernel {
                    let draw = _mm256_set1_epi32(tri.draw_call() as i32);
                    draws = _mm256_blendv_epi8(draws, draw, mine);
                }
            }
            let w = _mm256_div_ps(one, a[0]);
            let normal_w = if FLAT { _mm256_blendv_ps(w, one, flat) } else { w };
            let mut u = [one; 8];
            for j in 0..8 {
                u[j] = _mm256_mul_ps(a[j + 1], if j < 3 { normal_w } else { w });
            }
            let n = normalize(avx2, [u[0], u[1], u[2]]);
            let v = [u[3], u[4], u[5], u[6], u[7]];
            let at = At { w, pixel, quad: QUAD };
            if one_kernel {
                let rgb = pack_rgb8(shade::<false, SHADOWED>(&kernels[0], n, cached, &v, covered, at));
                write::<QUAD>(if covered == 0xff { rgb } else { with_background(rgb, background, covered) }, out);
                return;
            }
            // usually one draw call covers all eight; otherwise each in turn
            let mut draw_at = [0u32; 8];
            _mm256_storeu_si256(draw_at.as_mut_ptr() as *mut __m256i, draws);
            let draw = draw_at[covered.trailing_zeros() as usize];
            let same = _mm256_cmpeq_epi32(draws, _mm256_set1_epi32(draw as i32));
            let mine = _mm256_movemask_ps(_mm256_castsi256_ps(same)) as u32 & covered;
            let mut rgb = pack_rgb8(shade::<false, SHADOWED>(&kernels[draw as usize], n, cached, &v, mine, at));
            let mut left = covered & !mine;
            while left != 0 {
                let draw = draw_at[left.trailing_zeros() as usize];
                let same = _mm256_cmpeq_epi32(draws, _mm256_set1_epi32(draw as i32));
                let mine = _mm256_movemask_ps(_mm256_castsi256_ps(same)) as u32 & left;
                left &= !mine;
                rgb = _mm256_blendv_epi8(
                    rgb,
                    pack_rgb8(shade::<false, SHADOWED>(&kernels[draw as usize], n, cached, &v, mine, at)),
                    same,
                );
            }
            write::<QUAD>(with_background(rgb, background, covered), out);
        }
    }
}

/// Each lane's column and row in a group of four by two, from its first
/// pixel.
const GROUP_X: [f32; 8] = [0.0, 1.0, 2.0, 3.0, 0.0, 1.0, 2.0, 3.0];
/// See [`GROUP_X`].
const GROUP_Y: [f32; 8] = [0.0, 0.0, 0.0, 0.0, 1.0, 1.0, 1.0, 1.0];

/// Where a group's eight fragments are: their clip-space w and the first
/// one's pixel (the others to its right and below: [`GROUP_X`],
/// [`GROUP_Y`]), which give their world positions (for the shadow test).
#[derive(Clone, Copy)]
struct At {
    w: __m256,
    pixel: (f32, f32),
    /// The group's shape: four of a row and four below, or eight of a row.
    quad: bool,
}

/// The fragment shader on eight fragments: `n` is the normal, normalised;
/// `v` holds v and the texture coordinates as interpolated; `mine` marks
/// the fragments that are real; with `SHADOWED`, the shadow test at `at`.
///
/// # Safety
/// The CPU must support AVX2.
#[inline(always)]
unsafe fn shade<const FACED: bool, const SHADOWED: bool>(
    kernel: &Kernel,
    n: [__m256; 3],
    flat: &Broadcast,
    v: &[__m256; 5],
    mine: u32,
    at: At,
) -> [__m256; 3] {
    // SAFETY: AVX2 is this function's precondition; these intrinsics touch no memory.
    unsafe {
        let lit = if SHADOWED { lit(kernel, n, at, mine, if FACED { Some(&flat.biases) } else { None }) } else { None };
        light::<FACED>(kernel, n, &flat.faces, prepare(kernel, v, mine), lit)
    }
}

/// Each shadowing light's share lit at eight fragments (unit normals `n`,
/// at `at`), for the lanes in `mine`: the world position p = eye + w ·
/// (origin + x·dx + y·dy) ([`PixelRays::position_at`]), then the test
/// ([`super::shadow::lit`]; with `biases`, a flat triangle's found once).
/// `None` where the draw call's lights cast none, or where every share is
/// 1.
#[inline(always)]
fn lit(
    kernel: &Kernel,
    n: [__m256; 3],
    at: At,
    mine: u32,
    biases: Option<&[Option<F8>; MAX_SHADOWED_LIGHTS]>,
) -> Option<[F8; MAX_SHADOWED_LIGHTS]> {
    let (maps, rays) = kernel.shadows?;
    let t = kernel.avx2;
    // SAFETY: the kernel's token proves AVX2; these intrinsics touch no memory.
    let (x, y, on) = unsafe {
        let (step, down) = if at.quad {
            (_mm256_loadu_ps(GROUP_X.as_ptr()), _mm256_loadu_ps(GROUP_Y.as_ptr()))
        } else {
            (_mm256_setr_ps(0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0), _mm256_setzero_ps())
        };
        let bit = _mm256_setr_epi32(1, 2, 4, 8, 16, 32, 64, 128);
        let on = _mm256_cmpeq_epi32(_mm256_and_si256(_mm256_set1_epi32(mine as i32), bit), bit);
        (
            t.f8(_mm256_add_ps(_mm256_set1_ps(at.pixel.0), step)),
            t.f8(_mm256_add_ps(_mm256_set1_ps(at.pixel.1), down)),
            _mm256_castsi256_ps(on),
        )
    };
    let p = rays.position_at(t, x, y, t.f8(at.w));
    let n = lanes(t, n);
    let mut lit = [t.splat(1.0); MAX_SHADOWED_LIGHTS];
    let mut wholly_lit = true;
    for terms in &kernel.model.lights {
        if let Some((slot, map)) = terms.shadow_slot.and_then(|s| Some((s, maps.map(s)?))) {
            let bias = match biases {
                Some(b) => b[slot],
                None => None,
            };
            let share = super::shadow::lit(t, map, &terms.light, p, n, on, bias);
            // SAFETY: the kernel's token proves AVX2; these intrinsics touch no memory.
            wholly_lit &=
                unsafe { _mm256_movemask_ps(_mm256_cmp_ps::<_CMP_EQ_OQ>(share, _mm256_set1_ps(1.0))) } == 0xff;
            lit[slot] = t.f8(share);
        }
    }
    // (every share 1, as over most of a lit surface: the model without
    // shares, the same bits, as c · 1 = c, and its terms not scaled)
    (!wholly_lit).then_some(lit)
}

/// 1/w and the varyings over w at (λ1, λ2) but the normal, then v and
/// the texture coordinates: a flat triangle's values (of the first
/// `varyings`: the texture coordinates only where they are read), and w.
///
/// # Safety
/// The CPU must support AVX2.
#[inline(always)]
unsafe fn flat_values(
    t: Avx2,
    [base, d1, d2]: &[[__m256; 9]; 3],
    l1: __m256,
    l2: __m256,
    varyings: usize,
) -> ([__m256; 5], __m256) {
    // SAFETY: AVX2 is this function's precondition; these intrinsics touch no memory.
    unsafe {
        let at = |j: usize| plane(t, base[j], d1[j], d2[j], l1, l2);
        let w = _mm256_div_ps(_mm256_set1_ps(1.0), at(0));
        let uv = |j: usize| if j < varyings { _mm256_mul_ps(at(j), w) } else { w };
        ([_mm256_mul_ps(at(4), w), _mm256_mul_ps(at(5), w), _mm256_mul_ps(at(6), w), uv(7), uv(8)], w)
    }
}

/// [`shade`]`::<true>` on two groups (side by side) of one flat triangle (all
/// their fragments real; `n` its normal), each step for both before the
/// next, so that the processor overlaps their two chains of dependent
/// operations: the same bits as two calls.
///
/// # Safety
/// The CPU must support AVX2.
#[inline(always)]
unsafe fn shade_pair<const SHADOWED: bool>(
    kernel: &Kernel,
    n: [__m256; 3],
    flat: &Broadcast,
    v: [&[__m256; 5]; 2],
    at: [At; 2],
) -> [[__m256; 3]; 2] {
    // SAFETY: AVX2 is this function's precondition; these intrinsics touch no memory.
    unsafe {
        let t = kernel.avx2;
        let e = [normalize(t, [v[0][0], v[0][1], v[0][2]]), normalize(t, [v[1][0], v[1][1], v[1][2]])];
        let m_d = match kernel.texture {
            Some((t, Filter::Bilinear)) => super::texture::bilinear_pair(t, [(v[0][3], v[0][4]), (v[1][3], v[1][4])]),
            _ => [prepare(kernel, v[0], 0xff)[1], prepare(kernel, v[1], 0xff)[1]],
        };
        let b = Some(&flat.biases);
        let lit =
            if SHADOWED { [lit(kernel, n, at[0], 0xff, b), lit(kernel, n, at[1], 0xff, b)] } else { [None, None] };
        let faces = &flat.faces;
        [
            light::<true>(kernel, n, faces, [e[0], m_d[0]], lit[0]),
            light::<true>(kernel, n, faces, [e[1], m_d[1]], lit[1]),
        ]
    }
}

/// The shader's first half: v normalised, and m_d.
///
/// # Safety
/// The CPU must support AVX2.
#[inline(always)]
unsafe fn prepare(kernel: &Kernel, v: &[__m256; 5], mine: u32) -> [[__m256; 3]; 2] {
    // SAFETY: AVX2 is this function's precondition; these intrinsics touch no memory.
    unsafe {
        let e = normalize(kernel.avx2, [v[0], v[1], v[2]]);
        let m_d = match kernel.texture {
            None => splat(kernel.diffuse),
            Some((t, Filter::Bilinear)) => super::texture::bilinear(t, v[3], v[4]),
            Some((t, _)) => nearest(t, v[3], v[4], mine),
        };
        [e, m_d]
    }
}

/// The shader's second half: the model ([`lighting::phong`], the chapter's
/// case) given n, and [`prepare`]'s v and m_d; with `FACED`, each light's
/// [`Facing`] found once for a flat triangle; `lit`, the shares lit of
/// shadowing lights. (Safe: the kernel's token proves AVX2.)
#[inline(always)]
fn light<const FACED: bool>(
    kernel: &Kernel,
    n: [__m256; 3],
    faces: &[Facing<F8>; FACES],
    [e, m_d]: [[__m256; 3]; 2],
    lit: Option<[F8; MAX_SHADOWED_LIGHTS]>,
) -> [__m256; 3] {
    let t = kernel.avx2;
    let at = Surface { n: lanes(t, n), v: lanes(t, e), p: None, m_d: lanes(t, m_d), maps: None, lit };
    let faces = if FACED { Some(&faces[..kernel.model.lights.len()]) } else { None };
    registers(lighting::phong::<Avx2, true>(t, &kernel.model, &at, faces))
}

/// [`crate::pipeline::setup::plane_at`] of registers.
#[inline(always)]
fn plane(t: Avx2, a0: __m256, d1: __m256, d2: __m256, l1: __m256, l2: __m256) -> __m256 {
    crate::pipeline::setup::plane_at(t.f8(a0), t.f8(d1), t.f8(d2), t.f8(l1), t.f8(l2)).0
}

/// Three registers as a vector of lanes.
#[inline(always)]
fn lanes(t: Avx2, v: [__m256; 3]) -> V3<F8> {
    V3 { x: t.f8(v[0]), y: t.f8(v[1]), z: t.f8(v[2]) }
}

/// A vector of lanes as three registers.
#[inline(always)]
fn registers(v: V3<F8>) -> [__m256; 3] {
    [v.x.0, v.y.0, v.z.0]
}

/// [`crate::math::normalize`] of three registers.
#[inline(always)]
fn normalize(t: Avx2, v: [__m256; 3]) -> [__m256; 3] {
    registers(crate::math::normalize(t, lanes(t, v)))
}

/// # Safety
/// The CPU must support AVX2.
#[inline(always)]
unsafe fn splat(c: Vec3) -> [__m256; 3] {
    // SAFETY: AVX2 is this function's precondition; these intrinsics touch no memory.
    unsafe { [_mm256_set1_ps(c.x), _mm256_set1_ps(c.y), _mm256_set1_ps(c.z)] }
}

/// Nearest texels, lane by lane with the scalar sampler.
///
/// # Safety
/// The CPU must support AVX2.
#[inline(always)]
unsafe fn nearest(t: &Texture, s: __m256, tt: __m256, mine: u32) -> [__m256; 3] {
    // SAFETY: AVX2 is this function's precondition; the stores and loads are of local arrays of eight floats.
    unsafe {
        let (mut ss, mut ts) = ([0f32; 8], [0f32; 8]);
        _mm256_storeu_ps(ss.as_mut_ptr(), s);
        _mm256_storeu_ps(ts.as_mut_ptr(), tt);
        let mut c = [[0f32; 8]; 3];
        for i in (0..8).filter(|i| mine & (1 << i) != 0) {
            let m = t.sample(glam::Vec2::new(ss[i], ts[i]), Filter::Nearest);
            (c[0][i], c[1][i], c[2][i]) = (m.x, m.y, m.z);
        }
        c.map(|c| _mm256_loadu_ps(c.as_ptr()))
    }
}

/// A group's eight floats from `p`: with `QUAD`, four of the row and the
/// four below ([`load2`]); else eight of the row.
///
/// # Safety
/// The CPU must support AVX2; `p` aligned and valid as the shape needs.
#[inline(always)]
unsafe fn load8<const QUAD: bool>(p: *const f32) -> __m256 {
    // SAFETY: AVX2 and the addresses are this function's preconditions.
    unsafe {
        if QUAD {
            load2(p)
        } else {
            _mm256_load_ps(p)
        }
    }
}

/// [`load8`]'s store.
///
/// # Safety
/// As [`load8`], for writes.
#[inline(always)]
unsafe fn store8<const QUAD: bool>(p: *mut f32, v: __m256) {
    // SAFETY: AVX2 and the addresses are this function's preconditions.
    unsafe {
        if QUAD {
            store2(p, v)
        } else {
            _mm256_store_ps(p, v)
        }
    }
}

/// Four floats of row `k` and the four below, as lanes 0–3 and 4–7.
///
/// # Safety
/// The CPU must support AVX2; `p` 16-byte aligned, valid for four floats
/// and four more `TILE` on.
#[inline(always)]
unsafe fn load2(p: *const f32) -> __m256 {
    // SAFETY: AVX2 and the addresses are this function's preconditions.
    unsafe { _mm256_set_m128(_mm_load_ps(p.add(TILE)), _mm_load_ps(p)) }
}

/// [`load2`]'s store.
///
/// # Safety
/// As [`load2`], for writes.
#[inline(always)]
unsafe fn store2(p: *mut f32, v: __m256) {
    // SAFETY: AVX2 and the addresses are this function's preconditions.
    unsafe {
        _mm_store_ps(p, _mm256_castps256_ps128(v));
        _mm_store_ps(p.add(TILE), _mm256_extractf128_ps::<1>(v));
    }
}
