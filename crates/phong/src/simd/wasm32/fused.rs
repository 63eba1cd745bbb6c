//! The chapter's own case in one pass on the web page, in SIMD128: for
//! each four pixels of a tile's row, the winning fragments' varyings are
//! interpolated, the fragment shader runs and the colour goes to the
//! framebuffer, without the tile-sized varying arrays in between, as
//! `simd::x86_64::fused` does with eight pixels in AVX2.
//!
//! ```text
//! a = a₀ + λ₁·d₁ + λ₂·d₂          (1/w and the varyings over w, per pixel)
//! n = normalize(a_n / a_w)   v = normalize(a_v / a_w)   m_d = texture(s_tex0, a_uv / a_w)
//! colour = Σ_lights [ max(n·l, 0) s_d ⊗ m_d + max(r·v, 0)^sh s_s ⊗ m_s + s_a ⊗ m_a ] + m_e
//! ```
//!
//! It covers the chapter's scenes without shadows: Phong shading,
//! directional lights, the chapter's specular term, nearest or bilinear
//! textures (or none), linear colour, one-sided lighting, any selection
//! of terms. Every other case (shadows among them) takes the general path
//! ([`crate::pipeline::raster::interpolate`], then
//! [`crate::pipeline::fragment::shade_tile`]). The operations are those of
//! [`crate::pipeline::setup::Interpolants::interpolate`],
//! [`crate::pipeline::fragment::shade_fragment`] and
//! [`crate::lighting::phong`] in the same order, so the bytes are the
//! same as the general path's (tests/fused.rs compares them, run under
//! WASI by scripts/wasm-test.sh).

use core::arch::wasm32::*;

use glam::Vec3;

use super::texture::Sampler;
use super::{Simd128, F4};
use crate::lighting::{self, Model, Surface};
use crate::options::Filter;
use crate::pipeline::fragment::{FragmentUniforms, Path, TileTarget};
use crate::pipeline::output::TileRows;
use crate::pipeline::raster::TileFragments;
use crate::pipeline::setup::{Triangles, TILE};
use crate::simd::{Isa, V3};
use crate::texture::Texture;

/// What the fused pass needs of one draw call: its texture and the model's
/// constants ([`lighting::Model`], the chapter's case).
#[derive(Clone, Debug)]
pub struct Kernel<'a> {
    simd128: Simd128,
    texture: Option<(Sampler<'a>, Filter)>,
    /// m_d without a texture.
    diffuse: Vec3,
    model: Model,
}

impl<'a> Kernel<'a> {
    /// The kernel for draw call `u`, if the fused pass computes it
    /// ([`Path::Fused`], without shadows).
    pub fn new(simd128: Simd128, u: &'a FragmentUniforms<'a>) -> Option<Kernel<'a>> {
        if u.path() != Path::Fused || u.model.shadowed() {
            return None;
        }
        Some(Kernel {
            simd128,
            texture: u.texture.map(|t| (Sampler::new(t), u.filter)),
            diffuse: u.material.diffuse,
            model: u.model.clone(),
        })
    }
}

/// The kernels of every draw call, if the module has SIMD128 and the
/// fused pass computes them all.
pub fn kernels<'a>(isa: Isa, uniforms: &'a [FragmentUniforms<'a>]) -> Option<Vec<Kernel<'a>>> {
    let simd128 = isa.simd128()?;
    uniforms.iter().map(|u| Kernel::new(simd128, u)).collect()
}

/// Interpolates, shades and writes every fragment of the tile in `f`
/// (rasterized, not interpolated), four pixels at a time, `clear` where
/// there is none, and leaves its depth cleared for the next tile. (The
/// kernels cast no shadows, so `_in_reach` changes nothing here.)
pub fn shade_tile(
    kernels: &[Kernel],
    triangles: &Triangles,
    f: &mut TileFragments,
    target: TileTarget,
    clear: [u8; 3],
    rows: &mut TileRows,
    _in_reach: bool,
) {
    if kernels.is_empty() {
        return;
    }
    // the varyings read: the texture coordinates (the last two) only where
    // a draw call has a texture (a constant, so that the loops over them
    // unroll and the values stay out of memory)
    if kernels.iter().any(|k| k.texture.is_some()) {
        shade_rows::<9>(kernels, triangles, f, target, clear, rows);
    } else {
        shade_rows::<7>(kernels, triangles, f, target, clear, rows);
    }
}

/// [`shade_tile`] reading the first `VARYINGS` of each triangle's
/// interpolants.
fn shade_rows<const VARYINGS: usize>(
    kernels: &[Kernel],
    triangles: &Triangles,
    f: &mut TileFragments,
    target: TileTarget,
    clear: [u8; 3],
    rows: &mut TileRows,
) {
    let t = kernels[0].simd128;
    let one = f32x4_splat(1.0);
    let background = u32x4_splat(u32::from_le_bytes([clear[0], clear[1], clear[2], 0]));
    // each row is shaded into `line`, then copied to the framebuffer; a
    // group's 12 bytes are written as one 16-byte store (the next group's
    // store, or the end of the buffer, takes the other 4)
    let mut line = [0u8; TILE * 3 + 4];
    // one draw call (most scenes): no sorting of fragments by draw call
    let one_kernel = kernels.len() == 1;
    for y in 0..target.tile_h {
        // (the rasterizer's groups of eight may cover pixels past the
        // image's edge, up to their end: those too are visited, for their
        // depths to be left clear)
        for x in (0..target.tile_w.next_multiple_of(8)).step_by(4) {
            let k = y * TILE + x;
            let out = &mut line[3 * x..3 * x + 16];
            // SAFETY: k is a multiple of 4 and k + 4 ≤ TILE²: four lanes of
            // each tile array (x < tile_w ≤ TILE, x a multiple of 4).
            let (depth, ids, l1, l2) = unsafe {
                (
                    v128_load(f.depth.as_ptr().add(k) as *const v128),
                    v128_load(f.triangle.as_ptr().add(k) as *const v128),
                    v128_load(f.lambda1.as_ptr().add(k) as *const v128),
                    v128_load(f.lambda2.as_ptr().add(k) as *const v128),
                )
            };
            let covered_lanes = f32x4_lt(depth, one);
            let covered = i32x4_bitmask(covered_lanes) as u32;
            if covered == 0 {
                write(background, out);
                continue;
            }
            // the depth buffer left clear for the next tile
            f.depth[k..k + 4].fill(1.0);
            let id = f.triangle[k];
            if covered == 0xf && i32x4_bitmask(i32x4_eq(ids, u32x4_splat(id))) == 0xf {
                // the most common group inside a large triangle: all four
                // pixels, one triangle, no bookkeeping (its values splat as
                // they are read: V8 keeps no more of them in registers when
                // kept from group to group, and a cache of them in memory
                // cost a store of each at every new triangle)
                let tri = triangles.interpolants(id);
                let [base, d1, d2] = &tri.attrs;
                let mut a = [one; 9];
                for j in 0..VARYINGS {
                    a[j] = plane(f32x4_splat(base[j]), f32x4_splat(d1[j]), f32x4_splat(d2[j]), l1, l2);
                }
                let w = f32x4_div(one, a[0]);
                // (a flat normal as it is)
                let normal_w = if tri.flat_normal() { one } else { w };
                let v: [v128; 8] = std::array::from_fn(|j| f32x4_mul(a[j + 1], if j < 3 { normal_w } else { w }));
                let n = normalize(t, [v[0], v[1], v[2]]);
                let c = shade(&kernels[tri.draw_call() as usize], n, &[v[3], v[4], v[5], v[6], v[7]], 0xf);
                write_rgb8(c, out);
                continue;
            }
            // a = base + λ1·d1 + λ2·d2 for each triangle among the four: the
            // first's in every lane (those of no fragment are left out at
            // the end), each other's blended into its lanes
            let values = |id: u32| {
                let tri = triangles.interpolants(id);
                let [base, d1, d2] = &tri.attrs;
                let a: [v128; VARYINGS] = std::array::from_fn(|j| {
                    plane(f32x4_splat(base[j]), f32x4_splat(d1[j]), f32x4_splat(d2[j]), l1, l2)
                });
                (a, tri.flat_normal(), tri.draw_call())
            };
            let id = f.triangle[k + covered.trailing_zeros() as usize];
            let (first, flat_normal, draw) = values(id);
            let mut a = [one; 9];
            a[..VARYINGS].copy_from_slice(&first);
            let mut draws = u32x4_splat(draw);
            // the lanes of flat normals (kept as they are, not times w)
            let mut flat = u32x4_splat(if flat_normal { u32::MAX } else { 0 });
            let mut left = covered & !(i32x4_bitmask(i32x4_eq(ids, u32x4_splat(id))) as u32);
            while left != 0 {
                let id = f.triangle[k + left.trailing_zeros() as usize];
                let mine = i32x4_eq(ids, u32x4_splat(id));
                left &= !(i32x4_bitmask(mine) as u32);
                let (values, flat_normal, draw) = values(id);
                for j in 0..VARYINGS {
                    a[j] = v128_bitselect(values[j], a[j], mine);
                }
                flat = v128_bitselect(u32x4_splat(if flat_normal { u32::MAX } else { 0 }), flat, mine);
                if !one_kernel {
                    draws = v128_bitselect(u32x4_splat(draw), draws, mine);
                }
            }
            let w = f32x4_div(one, a[0]);
            let normal_w = v128_bitselect(one, w, flat);
            let u: [v128; 8] = std::array::from_fn(|j| f32x4_mul(a[j + 1], if j < 3 { normal_w } else { w }));
            let n = normalize(t, [u[0], u[1], u[2]]);
            let v = [u[3], u[4], u[5], u[6], u[7]];
            if one_kernel {
                let rgb = pack_rgb8(shade(&kernels[0], n, &v, covered));
                write(v128_bitselect(rgb, background, covered_lanes), out);
                continue;
            }
            // usually one draw call covers all four; otherwise each in turn
            // (the lanes by one vector store: an array's map of `lane` was
            // four stores, each lane found through memory, that a vector
            // load then waited on)
            let mut draw_at = [0u32; 4];
            // SAFETY: `draw_at` is 16 bytes; SIMD128 stores need no alignment.
            unsafe { v128_store(draw_at.as_mut_ptr() as *mut v128, draws) };
            // the first draw call outside the loop: inside it, LLVM hoists
            // what every texture path computes of the coordinates (the
            // nearest sampler's per-lane wrap among them) above the match
            // on the texture, so every group paid for all of them
            let draw = draw_at[covered.trailing_zeros() as usize];
            let same = v128_and(i32x4_eq(draws, u32x4_splat(draw)), covered_lanes);
            let mine = i32x4_bitmask(same) as u32;
            let mut rgb = v128_bitselect(pack_rgb8(shade(&kernels[draw as usize], n, &v, mine)), background, same);
            let mut left = covered & !mine;
            while left != 0 {
                let draw = draw_at[left.trailing_zeros() as usize];
                let same = v128_and(i32x4_eq(draws, u32x4_splat(draw)), covered_lanes);
                let mine = i32x4_bitmask(same) as u32 & left;
                left &= !mine;
                rgb = v128_bitselect(pack_rgb8(shade(&kernels[draw as usize], n, &v, mine)), rgb, same);
            }
            write(rgb, out);
        }
        copy_row(rows.row(y), &line);
    }
    f.depth_is_clear = true;
}

/// Writes `clear` to every pixel of a tile no triangle touches.
pub fn clear_tile(target: TileTarget, clear: [u8; 3], rows: &mut TileRows) {
    let mut pattern = [0u8; TILE * 3];
    for (i, byte) in pattern.iter_mut().enumerate() {
        *byte = clear[i % 3];
    }
    for y in 0..target.tile_h {
        copy_row(rows.row(y), &pattern);
    }
}

/// `row` = `bytes[..row.len()]`, by 16-byte loads and stores. (The slice
/// copy is `memory.copy`, which V8 runs as a call out of the module, to
/// the C library's `memmove`: for each row of each tile.)
#[inline(always)]
fn copy_row(row: &mut [u8], bytes: &[u8]) {
    let n = row.len();
    assert!(n <= bytes.len());
    if n < 16 {
        row.copy_from_slice(&bytes[..n]);
        return;
    }
    let (to, from) = (row.as_mut_ptr(), bytes.as_ptr());
    // each whole 16 from the start, then the last 16 (over some of those
    // written, with the same bytes)
    for o in (0..n - 16).step_by(16).chain([n - 16]) {
        // SAFETY: o + 16 ≤ n ≤ both lengths; SIMD128 loads and stores need no alignment.
        unsafe { v128_store(to.add(o) as *mut v128, v128_load(from.add(o) as *const v128)) };
    }
}

/// The fragment shader on four fragments: `n` is the normal, normalised;
/// `v` holds v and the texture coordinates as interpolated; `mine` marks
/// the fragments that are real (the nearest sampler reads only those).
#[inline(always)]
fn shade(kernel: &Kernel, n: [v128; 3], v: &[v128; 5], mine: u32) -> [v128; 3] {
    let t = kernel.simd128;
    let e = normalize(t, [v[0], v[1], v[2]]);
    let m_d = match &kernel.texture {
        None => [f32x4_splat(kernel.diffuse.x), f32x4_splat(kernel.diffuse.y), f32x4_splat(kernel.diffuse.z)],
        Some((sampler, Filter::Bilinear)) => super::texture::bilinear(sampler, v[3], v[4]),
        Some((sampler, _)) => nearest(sampler.texture(), v[3], v[4], mine),
    };
    let at = Surface { n: lanes(n), v: lanes(e), p: None, m_d: lanes(m_d), maps: None, lit: None };
    registers(lighting::phong::<Simd128, true>(t, &kernel.model, &at, None))
}

/// [`crate::pipeline::setup::plane_at`] of vectors.
#[inline(always)]
fn plane(a0: v128, d1: v128, d2: v128, l1: v128, l2: v128) -> v128 {
    crate::pipeline::setup::plane_at(F4(a0), F4(d1), F4(d2), F4(l1), F4(l2)).0
}

/// Three vectors as a vector of lanes.
#[inline(always)]
fn lanes(v: [v128; 3]) -> V3<F4> {
    V3 { x: F4(v[0]), y: F4(v[1]), z: F4(v[2]) }
}

/// A vector of lanes as three vectors.
#[inline(always)]
fn registers(v: V3<F4>) -> [v128; 3] {
    [v.x.0, v.y.0, v.z.0]
}

/// [`crate::math::normalize`] of three vectors.
#[inline(always)]
fn normalize(t: Simd128, v: [v128; 3]) -> [v128; 3] {
    registers(crate::math::normalize(t, lanes(v)))
}

/// Lane `i` of four 32-bit integers.
#[cfg(test)]
fn lane(v: v128, i: usize) -> u32 {
    match i {
        0 => u32x4_extract_lane::<0>(v),
        1 => u32x4_extract_lane::<1>(v),
        2 => u32x4_extract_lane::<2>(v),
        _ => u32x4_extract_lane::<3>(v),
    }
}

/// Nearest texels, lane by lane with the scalar sampler.
#[inline(always)]
fn nearest(tex: &Texture, s: v128, t: v128, mine: u32) -> [v128; 3] {
    let (mut ss, mut ts) = ([0f32; 4], [0f32; 4]);
    // SAFETY: each array is 16 bytes; SIMD128 stores need no alignment.
    unsafe {
        v128_store(ss.as_mut_ptr() as *mut v128, s);
        v128_store(ts.as_mut_ptr() as *mut v128, t);
    }
    let mut c = [[0f32; 4]; 3];
    for i in (0..4).filter(|i| mine & (1 << i) != 0) {
        let m = tex.sample(glam::Vec2::new(ss[i], ts[i]), Filter::Nearest);
        (c[0][i], c[1][i], c[2][i]) = (m.x, m.y, m.z);
    }
    c.map(|c| f32x4(c[0], c[1], c[2], c[3]))
}

/// [`crate::colour::to_unorm8`] of each channel, as bytes: the four lanes'
/// red, then green, then blue (and blue again).
///
/// The clamp to 1 is the narrowing's saturation: c·255/256 + 32768 is
/// 32768 + k/256 for the scalar code's k where c ≤ 1 (its bits
/// 0x4700_0000 + k), larger for any larger c (or infinity), so k saturated
/// to 255 is the scalar code's byte; max(c, 0) first takes NaN to 0.
#[doc(hidden)]
#[inline(always)]
pub fn unorm8_bytes(c: [v128; 3]) -> v128 {
    let unorm = |v: v128| {
        // max(v, 0) with NaN → 0 (F4's max)
        let v = f32x4_pmax(f32x4_splat(0.0), v);
        let t = f32x4_add(f32x4_mul(v, f32x4_splat(255.0 / 256.0)), f32x4_splat(32768.0));
        i32x4_sub(t, i32x4_splat(0x4700_0000))
    };
    // (signed saturation to 16 bits first: values of 2¹⁵ and more stay
    // positive for the unsigned saturation to bytes)
    let rg = i16x8_narrow_i32x4(unorm(c[0]), unorm(c[1]));
    let b = unorm(c[2]);
    u8x16_narrow_i16x8(rg, i16x8_narrow_i32x4(b, b))
}

/// [`unorm8_bytes`] packed per lane as r | g << 8 | b << 16.
#[inline(always)]
fn pack_rgb8(c: [v128; 3]) -> v128 {
    let bytes = unorm8_bytes(c);
    i8x16_shuffle::<0, 4, 8, 16, 1, 5, 9, 16, 2, 6, 10, 16, 3, 7, 11, 16>(bytes, u32x4_splat(0))
}

/// [`write`] of [`pack_rgb8`]`(c)`, with one byte shuffle instead of two.
#[inline(always)]
fn write_rgb8(c: [v128; 3], out: &mut [u8]) {
    let bytes = unorm8_bytes(c);
    store12(i8x16_shuffle::<0, 4, 8, 1, 5, 9, 2, 6, 10, 3, 7, 11, 12, 13, 14, 15>(bytes, bytes), out);
}

/// The output merge of four packed pixels: their 12 bytes to `out`.
#[inline(always)]
fn write(rgb: v128, out: &mut [u8]) {
    store12(i8x16_shuffle::<0, 1, 2, 4, 5, 6, 8, 9, 10, 12, 13, 14, 3, 7, 11, 15>(rgb, rgb), out);
}

/// The first 12 bytes of `bytes` to `out`, in one 16-byte store (the 4
/// after them are overwritten later or lie past the row).
#[inline(always)]
fn store12(bytes: v128, out: &mut [u8]) {
    let out: &mut [u8; 16] = (&mut out[..16]).try_into().expect("16 bytes");
    // SAFETY: `out` is 16 bytes long; SIMD128 stores need no alignment.
    unsafe { v128_store(out.as_mut_ptr() as *mut v128, bytes) };
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The packed bytes are `to_unorm8`'s for any float, the clamp to 1
    /// being the narrowing's saturation: NaN of either sign, infinities,
    /// values just above 1 and far above, negatives, subnormals.
    #[test]
    fn packed_bytes_are_the_scalar_conversion() {
        let mut values = vec![
            f32::NAN,
            -f32::NAN,
            f32::INFINITY,
            f32::NEG_INFINITY,
            1.0,
            1.0 + f32::EPSILON,
            1.002,
            2.0,
            65536.0,
            1e30,
            f32::MAX,
            0.0,
            -0.0,
            -1.0,
            -1e30,
            f32::MIN_POSITIVE / 2.0,
            0.5 / 255.0,
            254.5 / 255.0,
        ];
        values.extend((0..=2000).map(|i| i as f32 / 1700.0));
        for chunk in values.chunks(4) {
            let mut lanes = [0.25f32; 4];
            lanes[..chunk.len()].copy_from_slice(chunk);
            let (mut rotated, mut reversed) = (lanes, lanes);
            rotated.rotate_left(1);
            reversed.reverse();
            let c = [lanes, rotated, reversed].map(|c| f32x4(c[0], c[1], c[2], c[3]));
            let packed = pack_rgb8(c);
            for i in 0..4 {
                let expected = [lanes[i], rotated[i], reversed[i]].map(crate::colour::to_unorm8);
                assert_eq!(lane(packed, i).to_le_bytes(), [expected[0], expected[1], expected[2], 0], "{:?}", lanes[i]);
            }
        }
    }
}
