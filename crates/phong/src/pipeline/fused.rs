//! The chapter's own case in one pass, on CPUs with AVX2: for each group of
//! eight pixels of a tile, the winning fragments' varyings are interpolated,
//! the fragment shader runs and the colour goes to the framebuffer, without
//! the tile-sized varying arrays in between. This is what llvmpipe does when
//! it compiles the shader into its rasterizer's loop.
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
//! other case takes the general path ([`super::raster::interpolate`], then
//! [`super::fragment::shade_tile`]). The operations are those of
//! [`super::raster::Interpolants::interpolate`], [`super::fragment::shade_fragment`]
//! and [`crate::lighting::phong`] in the same order, so the bytes are the
//! same as the general path's (a test compares them).

use std::arch::x86_64::*;

use glam::Vec3;

use super::fragment::{FragmentUniforms, Shading, TileTarget};
use super::output::TileRows;
use super::raster::{TileFragments, Triangles, BACK_FACING, TILE};
use crate::lighting::{Light, Terms};
use crate::texture::{Filter, Texture};

/// What the fused pass needs of one draw call, or `None` where the draw
/// call needs the general path.
#[derive(Clone, Debug)]
pub struct Kernel<'a> {
    texture: Option<(&'a Texture, Filter)>,
    /// m_d without a texture.
    diffuse: Vec3,
    lights: Vec<KernelLight>,
    terms: Terms,
    /// sh, and for a whole-number sh its digits and squaring floor.
    shininess: f32,
    whole: Option<(u32, f32)>,
    specular: Vec3,
    emissive: Vec3,
}

#[derive(Clone, Copy, Debug)]
struct KernelLight {
    /// l, toward the light, unit length.
    direction: Vec3,
    diffuse: Vec3,
    specular: Vec3,
    /// s_a ⊗ m_a, as [`crate::lighting::ambient`] gives it.
    ambient: Vec3,
}

impl<'a> Kernel<'a> {
    /// The kernel for draw call `u`, if the fused pass computes it.
    pub fn new(u: &FragmentUniforms<'a>) -> Option<Kernel<'a>> {
        let texture = match (u.texture, u.filter) {
            (None, _) => None,
            (Some(t), Filter::Nearest | Filter::Bilinear) => Some((t, u.filter)),
            (Some(_), Filter::Trilinear) => return None,
        };
        let fits = u.runs_in_lanes()
            && u.shading == Shading::Phong
            && !u.two_sided
            && u.output.is_identity()
            && crate::lighting::lanes_cover(u.material, u.lights);
        if !fits {
            return None;
        }
        let m = u.material;
        Some(Kernel {
            texture,
            diffuse: m.diffuse,
            lights: u
                .lights
                .iter()
                .map(|l: &Light| KernelLight {
                    direction: l.direction,
                    diffuse: l.diffuse,
                    specular: l.specular,
                    ambient: crate::lighting::ambient(l.ambient, m.ambient),
                })
                .collect(),
            terms: u.terms,
            shininess: m.shininess,
            whole: crate::math::whole_exponent(m.shininess).map(|n| (n, crate::math::squaring_floor(n))),
            specular: m.specular,
            emissive: crate::lighting::emissive(m.emissive),
        })
    }
}

/// The kernels of every draw call, if the CPU has AVX2 and the fused pass
/// computes them all.
pub fn kernels<'a>(uniforms: &[FragmentUniforms<'a>]) -> Option<Vec<Kernel<'a>>> {
    if !std::arch::is_x86_feature_detected!("avx2") {
        return None;
    }
    uniforms.iter().map(Kernel::new).collect()
}

/// Interpolates, shades and writes every fragment of the tile in `f`
/// (rasterized, not interpolated), eight pixels at a time, `clear` where
/// there is none, and leaves its depth cleared for the next tile.
pub fn shade_tile(
    kernels: &[Kernel],
    triangles: &Triangles,
    f: &mut TileFragments,
    target: TileTarget,
    clear: [u8; 3],
    rows: &mut TileRows,
) {
    // SAFETY: `kernels` only returns kernels on a CPU with AVX2.
    unsafe { shade_tile_avx2(kernels, triangles, f, target, clear, rows) }
}

/// Writes `clear` to every pixel of a tile no triangle touches.
pub fn clear_tile(target: TileTarget, clear: [u8; 3], rows: &mut TileRows) {
    let mut pattern = [0u8; TILE * 3];
    for px in pattern.chunks_exact_mut(3) {
        px.copy_from_slice(&clear);
    }
    let pattern = &pattern[..target.tile_w * 3];
    for y in 0..target.tile_h {
        rows.row(y).copy_from_slice(pattern);
    }
}

#[target_feature(enable = "avx2")]
unsafe fn shade_tile_avx2(
    kernels: &[Kernel],
    triangles: &Triangles,
    f: &mut TileFragments,
    target: TileTarget,
    clear: [u8; 3],
    rows: &mut TileRows,
) {
    let one = _mm256_set1_ps(1.0);
    let background = _mm256_set1_epi32(u32::from_le_bytes([clear[0], clear[1], clear[2], 0]) as i32);
    for y in 0..target.tile_h {
        let row = rows.row(y);
        // two groups of eight at a time: their arithmetic interleaves, and
        // each hides the other's latencies
        for x0 in (0..target.tile_w).step_by(16) {
            let mut groups: [Option<Group>; 2] = [None, None];
            for (g, group) in groups.iter_mut().enumerate() {
                let x = x0 + 8 * g;
                if x >= target.tile_w {
                    break;
                }
                let k = y * TILE + x;
                let depth = f.depth.as_mut_ptr().add(k);
                let covered = _mm256_movemask_ps(_mm256_cmp_ps::<_CMP_LT_OQ>(_mm256_load_ps(depth), one)) as u32;
                if covered != 0 {
                    // the depth buffer left clear for the next tile
                    _mm256_store_ps(depth, one);
                    *group = Some(interpolate(triangles, f, k, covered));
                }
            }
            let colours = match &groups {
                // the usual case: one draw call over all sixteen
                [Some(a), Some(b)] if a.object.is_some() && a.object == b.object => {
                    let kernel = &kernels[a.object.unwrap_or(0) as usize];
                    let [ca, cb] = shade::<2>(kernel, [&a.varyings, &b.varyings], [a.covered, b.covered]);
                    [Some(pack_rgb8(ca)), Some(pack_rgb8(cb))]
                }
                _ => [0, 1].map(|g| groups[g].as_ref().map(|group| shade_each(kernels, group))),
            };
            for (g, (group, colour)) in groups.iter().zip(colours).enumerate() {
                let x = x0 + 8 * g;
                if x >= target.tile_w {
                    break;
                }
                let out = &mut row[3 * x..3 * (x + 8.min(target.tile_w - x))];
                match (group, colour) {
                    (Some(group), Some(rgb)) => {
                        // the clear colour where no fragment is
                        let bit = _mm256_setr_epi32(1, 2, 4, 8, 16, 32, 64, 128);
                        let hit = _mm256_and_si256(_mm256_set1_epi32(group.covered as i32), bit);
                        write(_mm256_blendv_epi8(background, rgb, _mm256_cmpeq_epi32(hit, bit)), out);
                    }
                    _ => write(background, out),
                }
            }
        }
    }
    f.depth_is_clear = true;
}

/// A group of eight pixels with fragments, interpolated.
struct Group {
    covered: u32,
    /// n, v and the texture coordinates.
    varyings: [__m256; 8],
    /// The draw call of each lane, and the one of all of them if they
    /// share it.
    objects: __m256i,
    object: Option<u32>,
}

/// The varyings of the fragments at `k..k + 8` (those in `covered`):
/// a = base + λ1·d1 + λ2·d2 for each triangle among them, then each
/// varying times w = 1/a₀, as `Interpolants::interpolate` does.
#[inline(always)]
unsafe fn interpolate(triangles: &Triangles, f: &TileFragments, k: usize, covered: u32) -> Group {
    let one = _mm256_set1_ps(1.0);
    let ids = _mm256_load_si256(f.triangle.as_ptr().add(k) as *const __m256i);
    let l1 = _mm256_load_ps(f.lambda1.as_ptr().add(k));
    let l2 = _mm256_load_ps(f.lambda2.as_ptr().add(k));
    let mut id_at = [0u32; 8];
    _mm256_storeu_si256(id_at.as_mut_ptr() as *mut __m256i, ids);
    let mut a = [one; 9];
    let mut objects = _mm256_setzero_si256();
    let mut left = covered;
    let mut first = true;
    let mut object = None;
    while left != 0 {
        let id = id_at[left.trailing_zeros() as usize];
        let mine = _mm256_cmpeq_epi32(ids, _mm256_set1_epi32(id as i32));
        let mine_bits = _mm256_movemask_ps(_mm256_castsi256_ps(mine)) as u32 & covered;
        left &= !mine_bits;
        let tri = triangles.interpolants(id);
        let [base, d1, d2] = &tri.attrs;
        let whole = first && mine_bits == covered;
        let mine_ps = _mm256_castsi256_ps(mine);
        for j in 0..9 {
            let v = _mm256_add_ps(_mm256_set1_ps(base[j]), _mm256_mul_ps(l1, _mm256_set1_ps(d1[j])));
            let v = _mm256_add_ps(v, _mm256_mul_ps(l2, _mm256_set1_ps(d2[j])));
            a[j] = if whole { v } else { _mm256_blendv_ps(a[j], v, mine_ps) };
        }
        let o = tri.object & !BACK_FACING;
        object = match (first, object) {
            (true, _) => Some(o),
            (false, Some(p)) if p == o => Some(o),
            _ => None,
        };
        first = false;
        objects = _mm256_blendv_epi8(objects, _mm256_set1_epi32(o as i32), mine);
    }
    let w = _mm256_div_ps(one, a[0]);
    let mut varyings = [one; 8];
    for j in 0..8 {
        varyings[j] = _mm256_mul_ps(a[j + 1], w);
    }
    Group { covered, varyings, objects, object }
}

/// The packed colours of a group whose fragments come from more than one
/// draw call (or that has no partner): each draw call's in turn.
#[inline(always)]
unsafe fn shade_each(kernels: &[Kernel], g: &Group) -> __m256i {
    let mut object_at = [0u32; 8];
    _mm256_storeu_si256(object_at.as_mut_ptr() as *mut __m256i, g.objects);
    let mut rgb = _mm256_setzero_si256();
    let mut left = g.covered;
    while left != 0 {
        let object = object_at[left.trailing_zeros() as usize];
        let same = _mm256_cmpeq_epi32(g.objects, _mm256_set1_epi32(object as i32));
        let mine = _mm256_movemask_ps(_mm256_castsi256_ps(same)) as u32 & left;
        left &= !mine;
        let [c] = shade::<1>(&kernels[object as usize], [&g.varyings], [mine]);
        rgb = _mm256_blendv_epi8(rgb, pack_rgb8(c), same);
    }
    rgb
}

/// The fragment shader on G groups of eight fragments at once (one draw
/// call): `v` holds each group's n, v and texture coordinates as
/// interpolated; `mine` marks the fragments that are real. Each step runs
/// for all groups before the next, so their chains of arithmetic overlap.
#[inline(always)]
unsafe fn shade<const G: usize>(kernel: &Kernel, v: [&[__m256; 8]; G], mine: [u32; G]) -> [[__m256; 3]; G] {
    let zero = _mm256_setzero_ps();
    let mut n = [[zero; 3]; G];
    let mut e = [[zero; 3]; G];
    let mut m_d = [[zero; 3]; G];
    for g in 0..G {
        n[g] = normalize([v[g][0], v[g][1], v[g][2]]);
    }
    for g in 0..G {
        e[g] = normalize([v[g][3], v[g][4], v[g][5]]);
    }
    for g in 0..G {
        m_d[g] = match kernel.texture {
            None => splat(kernel.diffuse),
            Some((t, Filter::Bilinear)) => crate::texture::avx2::bilinear(t, v[g][6], v[g][7]),
            Some((t, _)) => nearest(t, v[g][6], v[g][7], mine[g]),
        };
    }
    // the terms summed in `lighting::phong`'s order (the first is the sum
    // so far: 0 + x = x)
    let mut colour = [[zero; 3]; G];
    let mut started = false;
    let terms = kernel.terms;
    let (two, unit) = (_mm256_set1_ps(2.0), _mm256_set1_ps(1.0));
    for light in &kernel.lights {
        let l = splat(light.direction);
        let mut n_dot_l = [zero; G];
        for g in 0..G {
            n_dot_l[g] = dot(n[g], l);
        }
        if terms.diffuse {
            // max(n·l, 0) s_d ⊗ m_d
            let s_d = splat(light.diffuse);
            for g in 0..G {
                let d = _mm256_max_ps(n_dot_l[g], zero);
                let mut term = [zero; 3];
                for c in 0..3 {
                    term[c] = _mm256_mul_ps(_mm256_mul_ps(d, s_d[c]), m_d[g][c]);
                }
                colour[g] = accumulate(colour[g], term, started);
            }
            started = true;
        }
        if terms.specular {
            // r = 2n(n·l) − l;  max(r·v, 0)^sh s_s ⊗ m_s
            let (s_s, m_s) = (splat(light.specular), splat(kernel.specular));
            for g in 0..G {
                let mut r = [zero; 3];
                for c in 0..3 {
                    r[c] = _mm256_sub_ps(_mm256_mul_ps(_mm256_mul_ps(n[g][c], two), n_dot_l[g]), l[c]);
                }
                let base = _mm256_min_ps(_mm256_max_ps(dot(r, e[g]), zero), unit);
                let h = pow(base, kernel);
                let mut term = [zero; 3];
                for c in 0..3 {
                    term[c] = _mm256_mul_ps(_mm256_mul_ps(h, s_s[c]), m_s[c]);
                }
                colour[g] = accumulate(colour[g], term, started);
            }
            started = true;
        }
        if terms.ambient {
            for g in 0..G {
                colour[g] = accumulate(colour[g], splat(light.ambient), started);
            }
            started = true;
        }
    }
    if terms.emissive {
        for g in 0..G {
            colour[g] = accumulate(colour[g], splat(kernel.emissive), started);
        }
    }
    colour
}

/// `sum + term`, or `term` for the first.
#[inline(always)]
unsafe fn accumulate(sum: [__m256; 3], term: [__m256; 3], started: bool) -> [__m256; 3] {
    if started {
        [_mm256_add_ps(sum[0], term[0]), _mm256_add_ps(sum[1], term[1]), _mm256_add_ps(sum[2], term[2])]
    } else {
        term
    }
}

#[inline(always)]
unsafe fn splat(c: Vec3) -> [__m256; 3] {
    [_mm256_set1_ps(c.x), _mm256_set1_ps(c.y), _mm256_set1_ps(c.z)]
}

#[inline(always)]
unsafe fn dot(a: [__m256; 3], b: [__m256; 3]) -> __m256 {
    _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(a[0], b[0]), _mm256_mul_ps(a[1], b[1])), _mm256_mul_ps(a[2], b[2]))
}

/// [`crate::math::normalize`]: a bit-level first guess at 1/√(v·v) and two
/// Newton steps; zero where v·v is not positive and finite.
#[inline(always)]
unsafe fn normalize(v: [__m256; 3]) -> [__m256; 3] {
    let d = dot(v, v);
    let half = _mm256_mul_ps(_mm256_set1_ps(0.5), d);
    let bits = _mm256_castps_si256(d);
    let mut y = _mm256_castsi256_ps(_mm256_sub_epi32(_mm256_set1_epi32(0x5f37_5a86), _mm256_srli_epi32::<1>(bits)));
    for _ in 0..2 {
        let hyy = _mm256_mul_ps(_mm256_mul_ps(half, y), y);
        y = _mm256_mul_ps(y, _mm256_sub_ps(_mm256_set1_ps(1.5), hyy));
    }
    // 0 < bits < 0x7f80_0000 as integers: positive and finite
    let ok = _mm256_and_si256(
        _mm256_cmpgt_epi32(bits, _mm256_setzero_si256()),
        _mm256_cmpgt_epi32(_mm256_set1_epi32(0x7f80_0000), bits),
    );
    let ok = _mm256_castsi256_ps(ok);
    v.map(|c| _mm256_and_ps(_mm256_mul_ps(c, y), ok))
}

/// [`crate::math::pow`]`(x, sh)` for x in [0, 1].
#[inline(always)]
unsafe fn pow(x: __m256, kernel: &Kernel) -> __m256 {
    match kernel.whole {
        Some((n, floor)) => {
            // below the floor, 0 (so no product is subnormal)
            let mut p = _mm256_andnot_ps(_mm256_cmp_ps::<_CMP_LT_OQ>(x, _mm256_set1_ps(floor)), x);
            let mut acc = _mm256_set1_ps(1.0);
            let mut k = n;
            loop {
                if k & 1 != 0 {
                    acc = _mm256_mul_ps(acc, p);
                }
                k >>= 1;
                if k == 0 {
                    return acc;
                }
                p = _mm256_mul_ps(p, p);
            }
        }
        None => {
            let mut lanes = [0f32; 8];
            _mm256_storeu_ps(lanes.as_mut_ptr(), x);
            let lanes = lanes.map(|x| crate::math::pow_exp2(x, kernel.shininess));
            _mm256_loadu_ps(lanes.as_ptr())
        }
    }
}

/// Nearest texels, lane by lane with the scalar sampler.
#[inline(always)]
unsafe fn nearest(t: &Texture, s: __m256, tt: __m256, mine: u32) -> [__m256; 3] {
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

/// [`crate::pipeline::output::to_unorm8`] of each channel, packed per lane
/// as r | g << 8 | b << 16.
#[inline(always)]
unsafe fn pack_rgb8(c: [__m256; 3]) -> __m256i {
    let unorm = |v: __m256| {
        // max(c, 0) with NaN → 0, then min(c, 1), as the scalar code
        let v = _mm256_min_ps(_mm256_max_ps(v, _mm256_setzero_ps()), _mm256_set1_ps(1.0));
        let t = _mm256_add_ps(_mm256_mul_ps(v, _mm256_set1_ps(255.0 / 256.0)), _mm256_set1_ps(32768.0));
        _mm256_and_si256(_mm256_castps_si256(t), _mm256_set1_epi32(0xff))
    };
    _mm256_or_si256(
        _mm256_or_si256(unorm(c[0]), _mm256_slli_epi32::<8>(unorm(c[1]))),
        _mm256_slli_epi32::<16>(unorm(c[2])),
    )
}

/// The output merge of eight packed pixels: to `out`, 3 bytes each, as
/// many pixels as it holds (eight but at the image's right edge).
#[inline(always)]
unsafe fn write(rgb: __m256i, out: &mut [u8]) {
    // each half's four pixels to its first twelve bytes, then the halves
    // side by side: 24 bytes
    let squeeze = _mm256_setr_epi8(
        0, 1, 2, 4, 5, 6, 8, 9, 10, 12, 13, 14, -1, -1, -1, -1, 0, 1, 2, 4, 5, 6, 8, 9, 10, 12, 13, 14, -1, -1, -1, -1,
    );
    let packed =
        _mm256_permutevar8x32_epi32(_mm256_shuffle_epi8(rgb, squeeze), _mm256_setr_epi32(0, 1, 2, 4, 5, 6, 3, 7));
    if out.len() == 24 {
        let p = out.as_mut_ptr();
        _mm_storeu_si128(p as *mut __m128i, _mm256_castsi256_si128(packed));
        _mm_storel_epi64(p.add(16) as *mut __m128i, _mm256_extracti128_si256::<1>(packed));
    } else {
        let mut bytes = [0u8; 32];
        _mm256_storeu_si256(bytes.as_mut_ptr() as *mut __m256i, packed);
        out.copy_from_slice(&bytes[..out.len()]);
    }
}
