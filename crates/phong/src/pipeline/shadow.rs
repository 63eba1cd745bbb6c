//! Shadow maps (beyond the chapter: `shadow = "hard" | "pcf"` on a light).
//!
//! ```text
//! pass 1, per shadowing light:  the casters' nearest depth seen from the light, through
//!                               vertex ─▶ clip ─▶ setup ─▶ bins ─▶ raster (no fragment stage)
//! pass 2, per fragment at p:    d   = (p − o)·a            its depth along the light camera's axis a
//!                               d_s = the depth stored at p's texel
//!                               lit = 1 if d − bias ≤ d_s, else 0      (pcf: the mean over the 3×3 texels)
//!                               bias = t · (constant + slope · tan θ)   t a texel's width at p, cos θ = |n·l|
//! colour = Σ_lights [ lit · (diffuse + specular) + ambient ] + m_e
//! ```
//!
//! The first pass is the frame's own pipeline run from the light with
//! another camera: orthographic for a directional light (fitted to the
//! bounding sphere of the objects that cast shadows), a perspective
//! frustum through a spot light's cone, six 90° faces of a cube around a
//! point light. Its depth buffer, the same fill rule and depth test as the
//! image's, is the map. Depths are compared along the light's axis in
//! world units (the stored window depth taken back through the
//! projection), so the bias is a distance: a texel's width, at the point,
//! times `constant + slope · tan θ` (the surface's slope against the
//! light: the depth a tilted surface changes by across one texel). A point
//! outside every map, or where nothing was drawn, is lit.
//!
//! The maps depend only on the lights and the casters, so a renderer keeps
//! them while only the camera moves ([`ShadowMaps::matches`]).

use std::sync::{Arc, Weak};

use glam::{DMat4, DVec3, DVec4, Mat4, Vec3};
use rayon::prelude::*;

use super::raster::{self, TileFragments};
use super::setup::TILE;
use crate::lighting::{Light, LightKind, Model, ShadowMode, MAX_SHADOWED_LIGHTS};
use crate::mesh::{KnownBounds, Mesh};
use crate::scene::Scene;
use crate::simd::{Isa, Real, Scalar, Simd, V3};

pub(crate) mod blocks;
use blocks::BlockRows;
pub use blocks::Blocks;

/// The least |n·l| the slope bias takes (tan θ at most about 10).
pub const MIN_COS_THETA: f32 = 0.1;

/// One shadow camera's depth buffer: what a directional or spot light has
/// one of, a point light six.
#[derive(Clone, Debug)]
pub struct Face {
    /// World to the light camera's clip space.
    pub view_proj: Mat4,
    /// The light camera's eye o.
    pub origin: Vec3,
    /// Its axis a, the unit direction it looks along.
    pub axis: Vec3,
    /// Orthographic (directional light) or perspective.
    pub orthographic: bool,
    /// The near and far planes' depths along the axis.
    pub near: f32,
    /// See `near`.
    pub far: f32,
    /// A texel's width: in world units (orthographic), or at unit depth
    /// (perspective: times d at depth d).
    pub texel: f32,
    /// Window depths, `size` × `size`, row 0 at the top; 1.0 where
    /// nothing was drawn: what [`ShadowMaps::from_maps`] is given, and
    /// turns into [`Face::linear`]. Empty in every map made (a map keeps
    /// only its depths along the axis: a 2048² map's 16 MiB nothing reads).
    pub depth: Vec<f32>,
    /// The same as depths along the axis, with a border of one empty
    /// (infinite) texel all round, (`size` + 2)² in all: what the test
    /// reads, PCF's neighbours without bounds checks.
    pub linear: Vec<f32>,
    /// The range of [`Face::linear`] over blocks of texels: what lets the
    /// fast test settle most points without PCF's nine reads.
    pub blocks: Blocks,
    /// Which tiles (of [`TILE`]² texels, row by row) of the map the depth
    /// pass drew into; the others hold what a clear leaves (1.0, and
    /// infinite depths). A map redrawn into these buffers writes only the
    /// tiles it draws and those drawn before. Empty where not known.
    pub drawn: Vec<bool>,
    /// The light camera's view and projection in f64, and its eye: what
    /// the depth pass draws with (`view_proj` is their product in f32).
    pub camera: (DMat4, DMat4, DVec3),
}

/// One light's shadow map.
#[derive(Clone, Debug)]
pub struct LightMap {
    /// The light's index in the scene.
    pub light: usize,
    /// Hard or PCF.
    pub mode: ShadowMode,
    /// `[constant, slope]`, in texels.
    pub bias: [f32; 2],
    /// Texels on a side.
    pub size: u32,
    /// One face, or six for a point light (+x, −x, +y, −y, +z, −z).
    pub faces: Vec<Face>,
}

/// The shadow maps of a frame, one per shadowing light in the order of
/// [`crate::lighting::LightTerms::shadow_slot`].
#[derive(Clone, Debug)]
pub struct ShadowMaps {
    /// By slot.
    pub maps: Vec<LightMap>,
    key: Key,
}

/// What the maps were made from: the lights, and each caster's mesh and
/// world matrix (a `Weak` keeps the mesh's address from being reused, so a
/// new mesh never matches an old key).
#[derive(Clone, Debug)]
struct Key {
    lights: Vec<Light>,
    casters: Vec<(Weak<Mesh>, DMat4)>,
}

impl Key {
    fn of(scene: &Scene) -> Key {
        Key {
            lights: scene.lights.clone(),
            casters: scene
                .objects
                .iter()
                .filter(|o| o.options.casts_shadows)
                .map(|o| (Arc::downgrade(&o.mesh), o.world))
                .collect(),
        }
    }

    fn matches(&self, scene: &Scene) -> bool {
        let mut casters = scene.objects.iter().filter(|o| o.options.casts_shadows);
        self.lights == scene.lights
            && self.casters.iter().all(|(mesh, world)| {
                casters.next().is_some_and(|o| Weak::ptr_eq(mesh, &Arc::downgrade(&o.mesh)) && *world == o.world)
            })
            && casters.next().is_none()
    }
}

/// What one lookup found: what `explain` reports.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Lookup {
    /// d: the point's depth along the light camera's axis.
    pub depth: f32,
    /// d_s: the depth stored at its texel (infinite where nothing was
    /// drawn or the point is outside the map).
    pub stored: f32,
    /// The bias allowed, in world units.
    pub bias: f32,
    /// The samples the point is in front of (1 for hard shadows, of 9 for PCF).
    pub lit_samples: u32,
    /// The samples compared.
    pub samples: u32,
    /// lit_samples / samples: the share of the light that reaches it.
    pub lit: f32,
}

/// The part of the image where a fragment can fall inside some map:
/// `None` where that may be anywhere, else a rectangle of window
/// coordinates (x from the left, y from the top; empty where min > max).
/// Outside it every fragment's share lit is 1, so the fused pass shades
/// those tiles without the test (the same bits: a term times 1 is itself).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Reach(pub Option<[f64; 4]>);

impl Reach {
    /// Whether the tile of pixels x0..x1, y0..y1 (exclusive ends) may hold
    /// a fragment inside some map.
    pub fn meets(&self, x0: usize, y0: usize, x1: usize, y1: usize) -> bool {
        match self.0 {
            None => true,
            Some([lx, ly, hx, hy]) => (x0 as f64) <= hx && (x1 as f64) >= lx && (y0 as f64) <= hy && (y1 as f64) >= ly,
        }
    }
}

impl ShadowMaps {
    /// Where in the image of `scene` (its objects, whose surfaces every
    /// fragment lies on; `view_proj` its camera's) a fragment can fall
    /// inside one of these maps. For an orthographic map that is inside
    /// the prism the map's square sweeps along the light, within the
    /// objects' bounding box: the corners of that intersection (the
    /// prism's edges clipped to the box, the box's edges clipped to the
    /// prism; both widened by 2 %), projected into the image (widened by 2
    /// pixels). Anywhere when a map has another projection or a corner
    /// lies behind the camera. (`bounds`: the meshes' boxes, found once.)
    pub fn reach(&self, scene: &Scene, bounds: &mut KnownBounds, view_proj: DMat4, width: u32, height: u32) -> Reach {
        let mut lo = DVec3::INFINITY;
        let mut hi = DVec3::NEG_INFINITY;
        for o in &scene.objects {
            let Some((a, b)) = bounds.of(&o.mesh) else { continue };
            for k in 0..8 {
                let p = o.world.transform_point3(corner(k, a.as_dvec3(), b.as_dvec3()));
                (lo, hi) = (lo.min(p), hi.max(p));
            }
        }
        if !(lo.is_finite() && hi.is_finite()) {
            return Reach(None);
        }
        let margin = DVec3::splat(0.02 * (hi - lo).length() + 1e-30);
        let (lo, hi) = (lo - margin, hi + margin);
        let mut rect = [f64::INFINITY, f64::INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY];
        for face in self.maps.iter().flat_map(|m| &m.faces) {
            let (view, proj, _) = face.camera;
            if !face.orthographic || proj.x_axis.x <= 0.0 || proj.y_axis.y <= 0.0 {
                return Reach(None);
            }
            // the light camera's x and y reach ±1/p00 and ±1/p11
            let r = [1.02 / proj.x_axis.x, 1.02 / proj.y_axis.y];
            let to_world = view.inverse();
            let mut points = Vec::new();
            // the prism's four edges, along the light camera's z, clipped to the box
            let along = to_world.transform_vector3(DVec3::Z);
            for k in 0..4 {
                let x = if k & 1 == 0 { -r[0] } else { r[0] };
                let y = if k & 2 == 0 { -r[1] } else { r[1] };
                let o = to_world.transform_point3(DVec3::new(x, y, 0.0));
                if let Some((t0, t1)) = clip_line_to_box(o, along, lo, hi) {
                    points.extend([o + along * t0, o + along * t1]);
                }
            }
            // the box's twelve edges, clipped to the prism (in the light's space)
            for (a, b) in BOX_EDGES {
                let (a, b) = (view.transform_point3(corner(a, lo, hi)), view.transform_point3(corner(b, lo, hi)));
                if let Some((t0, t1)) = clip_segment_to_prism(a, b - a, r) {
                    points.extend([a + (b - a) * t0, a + (b - a) * t1].map(|p| to_world.transform_point3(p)));
                }
            }
            for p in points {
                let clip = view_proj * p.extend(1.0);
                if !clip.is_finite() || clip.w <= 1e-9 * clip.length() {
                    return Reach(None);
                }
                let x = (clip.x / clip.w + 1.0) * 0.5 * width as f64;
                let y = (1.0 - clip.y / clip.w) * 0.5 * height as f64;
                rect = [rect[0].min(x), rect[1].min(y), rect[2].max(x), rect[3].max(y)];
            }
        }
        Reach(Some([rect[0] - 2.0, rect[1] - 2.0, rect[2] + 2.0, rect[3] + 2.0]))
    }
    /// Maps made elsewhere (by slot; [`Face::linear`] is found here from
    /// the window depths [`Face::depth`], which are then let go), which no
    /// scene's lights match, so a renderer never keeps them for a frame.
    pub fn from_maps(mut maps: Vec<LightMap>) -> ShadowMaps {
        for map in &mut maps {
            for face in &mut map.faces {
                let (depth, reuse) = (std::mem::take(&mut face.depth), std::mem::take(&mut face.linear));
                let blocks = std::mem::take(&mut face.blocks);
                (face.linear, face.blocks) = face.linear_depths(&depth, map.size, (reuse, blocks));
            }
        }
        ShadowMaps { maps, key: Key { lights: Vec::new(), casters: Vec::new() } }
    }

    /// Makes these maps match no scene, so that the next frame draws them
    /// anew (into their buffers, as when a light moves).
    pub(crate) fn expire(&mut self) {
        self.key = Key { lights: Vec::new(), casters: Vec::new() };
    }

    /// Whether these maps are the ones `scene` would make (the same lights
    /// and casters; the camera and the image may differ).
    pub fn matches(&self, scene: &Scene) -> bool {
        self.key.matches(scene)
    }

    /// The map of slot `slot`.
    pub fn map(&self, slot: usize) -> Option<&LightMap> {
        self.maps.get(slot)
    }

    /// Each shadowing light's share lit at world point `p` with unit normal
    /// `n`, by slot (1 for slots without a map).
    #[inline]
    pub fn lit(&self, model: &Model, p: Vec3, n: Vec3) -> [f32; MAX_SHADOWED_LIGHTS] {
        let mut lit = [1.0; MAX_SHADOWED_LIGHTS];
        for terms in &model.lights {
            // (a light has a slot only if it casts shadows)
            if let Some((slot, map)) = terms.shadow_slot.and_then(|s| Some((s, self.maps.get(s)?))) {
                lit[slot] = map.lookup(&terms.light, p, n).lit;
            }
        }
        lit
    }
}

impl LightMap {
    /// The shadow test of `light` (this map's) at world point `p` with unit
    /// normal `n`.
    #[inline]
    pub fn lookup(&self, light: &Light, p: Vec3, n: Vec3) -> Lookup {
        let face = &self.faces[self.face_for(light, p)];
        let samples = if self.mode == ShadowMode::Pcf { 9 } else { 1 };
        let at = self.prepare(face, light, p.to_array(), n.to_array());
        let Some(k) = self.texel_index(&at) else {
            return Lookup {
                depth: at.depth,
                stored: f32::INFINITY,
                bias: at.bias,
                lit_samples: samples,
                samples,
                lit: 1.0,
            };
        };
        let lit_samples = self.count(face, k, at.depth - at.bias);
        Lookup {
            depth: at.depth,
            stored: face.linear[k],
            bias: at.bias,
            lit_samples,
            samples,
            lit: lit_samples as f32 / samples as f32,
        }
    }

    /// The share lit of N points at once (`p`, `n`: x, y, z lane arrays),
    /// for the lanes in `lanes` (1 elsewhere): [`LightMap::lookup`]'s
    /// arithmetic, lane by lane in plain loops the compiler vectorises,
    /// then the map read lane by lane.
    #[inline]
    pub fn lit_lanes<const N: usize>(
        &self,
        light: &Light,
        p: [&[f32; N]; 3],
        n: [&[f32; N]; 3],
        lanes: u32,
    ) -> [f32; N] {
        let mut lit = [1.0; N];
        if self.faces.len() != 1 {
            // a point light's cube: the face may differ from lane to lane
            for i in (0..N).filter(|i| lanes & (1 << i) != 0) {
                let at = |v: [&[f32; N]; 3]| Vec3::new(v[0][i], v[1][i], v[2][i]);
                lit[i] = self.lookup(light, at(p), at(n)).lit;
            }
            return lit;
        }
        let face = &self.faces[0];
        let mut at = [Prepared::default(); N];
        for i in 0..N {
            at[i] = self.prepare(face, light, [p[0][i], p[1][i], p[2][i]], [n[0][i], n[1][i], n[2][i]]);
        }
        let samples = if self.mode == ShadowMode::Pcf { 9.0 } else { 1.0 };
        for i in (0..N).filter(|i| lanes & (1 << i) != 0) {
            if let Some(k) = self.texel_index(&at[i]) {
                lit[i] = self.count(face, k, at[i].depth - at[i].bias) as f32 / samples;
            }
        }
        lit
    }

    /// d, the bias and the texel coordinates of point `p` (normal `n`) on
    /// `face`: [`prepare_at`] with l toward the light from `p`.
    #[inline(always)]
    fn prepare(&self, face: &Face, light: &Light, p: [f32; 3], n: [f32; 3]) -> Prepared {
        // l, toward the light
        let l = match light.kind {
            LightKind::Directional => light.direction.to_array(),
            _ => {
                let d = [light.position.x - p[0], light.position.y - p[1], light.position.z - p[2]];
                let len = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
                let inv = if len > 0.0 { 1.0 / len } else { 0.0 };
                [d[0] * inv, d[1] * inv, d[2] * inv]
            }
        };
        let v = |a: [f32; 3]| V3 { x: a[0], y: a[1], z: a[2] };
        prepare_at(Scalar, self, face, v(p), v(n), v(l))
    }

    /// The index in [`Face::linear`] of the texel under `at`, `None` where
    /// the point is outside the map or behind the light camera.
    #[inline(always)]
    fn texel_index(&self, at: &Prepared) -> Option<usize> {
        let size = self.size as f32;
        if !(at.w > 0.0 && at.u >= 0.0 && at.v >= 0.0 && at.u < size && at.v < size) {
            return None;
        }
        let stride = self.size as usize + 2;
        Some((at.v as usize + 1) * stride + at.u as usize + 1)
    }

    /// How many of the samples around texel `k` lie at or beyond
    /// `threshold` (d − bias): the texel itself, or PCF's 3×3.
    #[inline(always)]
    fn count(&self, face: &Face, k: usize, threshold: f32) -> u32 {
        let d = &face.linear;
        if self.mode != ShadowMode::Pcf {
            return (threshold <= d[k]) as u32;
        }
        let stride = self.size as usize + 2;
        let mut count = 0;
        for row in [k - stride, k, k + stride] {
            for texel in &d[row - 1..=row + 1] {
                count += (threshold <= *texel) as u32;
            }
        }
        count
    }

    /// The face a point light's map reads at `p`: the cube face of the
    /// largest component of p − position; the one face otherwise.
    #[inline]
    fn face_for(&self, light: &Light, p: Vec3) -> usize {
        if self.faces.len() < 6 {
            return 0;
        }
        let d = p - light.position;
        let a = d.abs();
        if a.x >= a.y && a.x >= a.z {
            (d.x < 0.0) as usize
        } else if a.y >= a.z {
            2 + (d.y < 0.0) as usize
        } else {
            4 + (d.z < 0.0) as usize
        }
    }
}

impl Face {
    /// [`Face::linear`] of a window depth buffer `depth` (`size` × `size`),
    /// and its [`Blocks`].
    /// (`reuse`: a former map's buffers, filled anew.)
    fn linear_depths(&self, depth: &[f32], size: u32, reuse: (Vec<f32>, Blocks)) -> (Vec<f32>, Blocks) {
        let (size, stride) = (size as usize, size as usize + 2);
        let mut out = reuse.0;
        out.clear();
        out.resize(stride * stride, f32::INFINITY);
        // a row of the map per row of texels (the border rows stay empty)
        out.par_chunks_mut(stride)
            .skip(1)
            .take(size)
            .zip(depth.par_chunks(size))
            .for_each(|(out, row)| self.linear_row(row, &mut out[1..]));
        let blocks = Blocks::of(&out, size, (self.near, self.far), reuse.1);
        (out, blocks)
    }

    /// `out` = the window depths `z` as depths along the axis (infinite
    /// where nothing was drawn).
    #[inline]
    fn linear_row(&self, z: &[f32], out: &mut [f32]) {
        let (n, f) = (self.near, self.far);
        // (a loop per projection, each a select the compiler vectorises)
        if self.orthographic {
            for (o, &z) in out.iter_mut().zip(z) {
                let d = n + z * (f - n);
                *o = if z >= 1.0 { f32::INFINITY } else { d };
            }
        } else {
            for (o, &z) in out.iter_mut().zip(z) {
                // z = f (d − n) / (d (f − n)), the perspective projection's
                let d = n * f / (f - z * (f - n));
                *o = if z >= 1.0 { f32::INFINITY } else { d };
            }
        }
    }
}

/// What the shadow test finds of a point before reading the map (of
/// one point, or one per lane).
#[derive(Clone, Copy, Debug, Default)]
pub struct Prepared<T = f32> {
    /// Texel coordinates (column, row from the top).
    pub u: T,
    /// See `u`.
    pub v: T,
    /// Clip-space w (≤ 0 behind a perspective light camera).
    pub w: T,
    /// d.
    pub depth: T,
    /// The bias, world units.
    pub bias: T,
}

/// d, the bias and the texel coordinates on `face` of `map` of point `p`
/// with unit normal `n`, `l` the unit vector toward the light: the one
/// place the test's arithmetic is written, for one point or many (the
/// scalar, lane and AVX2 lookups give the same bits).
#[inline(always)]
pub fn prepare_at<S: Simd>(s: S, map: &LightMap, face: &Face, p: V3<S::F>, n: V3<S::F>, l: V3<S::F>) -> Prepared<S::F> {
    let depth = depth_at(s, face, p);
    project(s, map, face, p, depth, bias_at(s, map, face, n, l, depth))
}

/// d = (p − o)·a, the depth of `p` along the light camera's axis.
#[inline(always)]
pub fn depth_at<S: Simd>(s: S, face: &Face, p: V3<S::F>) -> S::F {
    let (o, a) = (face.origin, face.axis);
    (p.x - s.splat(o.x)) * s.splat(a.x) + (p.y - s.splat(o.y)) * s.splat(a.y) + (p.z - s.splat(o.z)) * s.splat(a.z)
}

/// bias = t · (constant + slope · tan θ), cos θ = |n·l|, at depth `depth`
/// (t, a texel's width there, is the same at every depth of an
/// orthographic face: there the bias depends on n alone, and a flat
/// triangle's is found once).
#[inline(always)]
pub fn bias_at<S: Simd>(s: S, map: &LightMap, face: &Face, n: V3<S::F>, l: V3<S::F>, depth: S::F) -> S::F {
    let n_dot_l = n.dot(l);
    // |n·l| (as max(x, −x): the same once clamped to MIN_COS_THETA)
    let cos = n_dot_l.max(-n_dot_l).max(s.splat(MIN_COS_THETA));
    let tan = (s.splat(1.0) - cos * cos).max(s.splat(0.0)).sqrt() / cos;
    let texel = if face.orthographic { s.splat(face.texel) } else { s.splat(face.texel) * depth.max(s.splat(0.0)) };
    texel * (s.splat(map.bias[0]) + s.splat(map.bias[1]) * tan)
}

/// The texel coordinates of `p` (at `depth`, with `bias`) on `face`:
/// through the light camera's matrix to clip space, over w, to texels.
#[inline(always)]
pub fn project<S: Simd>(s: S, map: &LightMap, face: &Face, p: V3<S::F>, depth: S::F, bias: S::F) -> Prepared<S::F> {
    let m = face.view_proj.to_cols_array();
    let one = s.splat(1.0);
    // clip x, y and w of p: the matrix's rows 0, 1 and 3 (a function, not
    // a closure: closures are not always inlined, and an AVX2 operation
    // outside an AVX2 function is a call)
    let (cx, cy) = (clip_row(s, &m, 0, p), clip_row(s, &m, 1, p));
    let (u, v, w) = if m[3] == 0.0 && m[7] == 0.0 && m[11] == 0.0 && m[15] == 1.0 {
        // an affine camera (orthographic): w = 0·x + 0·y + 0·z + 1 = 1 for
        // every finite p, and x/1 = x; where p is not finite, x is not
        // either, so the point is outside the map as when w is NaN
        (cx, cy, one)
    } else {
        let cw = clip_row(s, &m, 3, p);
        let inv_w = one / cw;
        (cx * inv_w, cy * inv_w, cw)
    };
    let (size, half) = (s.splat(map.size as f32), s.splat(0.5));
    Prepared { u: (u + one) * half * size, v: (one - v) * half * size, w, depth, bias }
}

/// Row `r` of the column-major matrix `m` times (p, 1).
#[inline(always)]
fn clip_row<S: Simd>(s: S, m: &[f32; 16], r: usize, p: V3<S::F>) -> S::F {
    p.x * s.splat(m[r]) + p.y * s.splat(m[4 + r]) + p.z * s.splat(m[8 + r]) + s.splat(m[12 + r])
}

/// Corner `k` (bits: x, y, z at the high end) of the box `lo`..`hi`.
fn corner(k: usize, lo: DVec3, hi: DVec3) -> DVec3 {
    DVec3::new(
        if k & 1 == 0 { lo.x } else { hi.x },
        if k & 2 == 0 { lo.y } else { hi.y },
        if k & 4 == 0 { lo.z } else { hi.z },
    )
}

/// A box's edges, as pairs of [`corner`]s differing in one bit.
const BOX_EDGES: [(usize, usize); 12] =
    [(0, 1), (2, 3), (4, 5), (6, 7), (0, 2), (1, 3), (4, 6), (5, 7), (0, 4), (1, 5), (2, 6), (3, 7)];

/// The part t0..=t1 of the line o + t·d inside the box `lo`..`hi`, if any.
fn clip_line_to_box(o: DVec3, d: DVec3, lo: DVec3, hi: DVec3) -> Option<(f64, f64)> {
    let (mut t0, mut t1) = (f64::NEG_INFINITY, f64::INFINITY);
    for i in 0..3 {
        if d[i].abs() < 1e-300 {
            if o[i] < lo[i] || o[i] > hi[i] {
                return None;
            }
            continue;
        }
        let (a, b) = ((lo[i] - o[i]) / d[i], (hi[i] - o[i]) / d[i]);
        (t0, t1) = (t0.max(a.min(b)), t1.min(a.max(b)));
    }
    (t0 <= t1).then_some((t0, t1))
}

/// The part t0..=t1 (within 0..=1) of the segment a + t·d where |x| ≤ r[0]
/// and |y| ≤ r[1], if any.
fn clip_segment_to_prism(a: DVec3, d: DVec3, r: [f64; 2]) -> Option<(f64, f64)> {
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for i in 0..2 {
        if d[i].abs() < 1e-300 {
            if a[i].abs() > r[i] {
                return None;
            }
            continue;
        }
        let (p, q) = ((-r[i] - a[i]) / d[i], (r[i] - a[i]) / d[i]);
        (t0, t1) = (t0.max(p.min(q)), t1.min(p.max(q)));
    }
    (t0 <= t1).then_some((t0, t1))
}

/// A light camera: its matrices and the face's constants.
struct LightCamera {
    view: DMat4,
    proj: DMat4,
    origin: DVec3,
    axis: DVec3,
    orthographic: bool,
    near: f64,
    far: f64,
    texel: f64,
}

/// The cameras of `light` for a map of `size` texels around the casters'
/// bounding sphere (`centre`, `radius`).
fn cameras(light: &Light, centre: DVec3, radius: f64, size: u32) -> Vec<LightCamera> {
    let r = radius * 1.01;
    let size = size as f64;
    match light.kind {
        LightKind::Directional => {
            // from outside the sphere, looking along −l, just wide enough
            let axis = -light.direction.as_dvec3();
            let origin = centre - axis * 2.0 * r;
            let (near, far) = (r, 3.0 * r);
            vec![LightCamera {
                view: crate::camera::look_at(origin, centre, axis.any_orthonormal_vector()),
                proj: orthographic(r, near, far),
                origin,
                axis,
                orthographic: true,
                near,
                far,
                texel: 2.0 * r / size,
            }]
        }
        LightKind::Spot => {
            let origin = light.position.as_dvec3();
            let axis = light.direction.as_dvec3();
            let half = (light.cos_outer as f64).clamp(-1.0, 1.0).acos().min(85f64.to_radians()) * 1.01;
            let (near, far) = depth_range((centre - origin).dot(axis), r);
            vec![perspective_camera(origin, axis, half.min(89f64.to_radians()), near, far, size)]
        }
        LightKind::Point => {
            let origin = light.position.as_dvec3();
            let (near, far) = depth_range((centre - origin).length(), r);
            // a little over 90°, so that PCF's texels across a seam are
            // in the face too
            [DVec3::X, DVec3::NEG_X, DVec3::Y, DVec3::NEG_Y, DVec3::Z, DVec3::NEG_Z]
                .into_iter()
                .map(|axis| perspective_camera(origin, axis, 46f64.to_radians(), near, far, size))
                .collect()
        }
    }
}

/// Near and far planes around a sphere of radius `r` whose centre lies at
/// depth `d` along the axis: as tight as the sphere allows, with the near
/// plane at least 1/1000 of the far one (the light may be inside it).
fn depth_range(d: f64, r: f64) -> (f64, f64) {
    let far = (d + r).max(r * 1e-3);
    let near = (d - r).max(far * 1e-3);
    (near, far)
}

fn perspective_camera(origin: DVec3, axis: DVec3, half: f64, near: f64, far: f64, size: f64) -> LightCamera {
    let t = half.tan();
    LightCamera {
        view: crate::camera::look_at(origin, origin + axis, axis.any_orthonormal_vector()),
        proj: crate::camera::perspective(2.0 * half.to_degrees(), 1.0, near, far),
        origin,
        axis,
        orthographic: false,
        near,
        far,
        texel: 2.0 * t / size,
    }
}

/// glOrtho(−r, r, −r, r, near, far).
fn orthographic(r: f64, near: f64, far: f64) -> DMat4 {
    DMat4::from_cols(
        DVec4::new(1.0 / r, 0.0, 0.0, 0.0),
        DVec4::new(0.0, 1.0 / r, 0.0, 0.0),
        DVec4::new(0.0, 0.0, -2.0 / (far - near), 0.0),
        DVec4::new(0.0, 0.0, -(far + near) / (far - near), 1.0),
    )
}

/// The shadow maps `scene` asks for, by slot, with their light cameras
/// ([`Face::view_proj`], near, far, texel) and nothing drawn yet
/// ([`Face::depth`] and [`Face::linear`] empty): what the CPU's depth pass
/// fills in, and what another backend draws its own maps from.
pub fn plan(scene: &Scene) -> Vec<LightMap> {
    plan_with(scene, &mut KnownBounds::default())
}

/// [`plan`], with the casters' boxes from `bounds`.
fn plan_with(scene: &Scene, bounds: &mut KnownBounds) -> Vec<LightMap> {
    let casters = scene.objects.iter().filter(|o| o.options.casts_shadows);
    let (centre, radius) = crate::scene::bounding_sphere_with(casters, |mesh| bounds.of(mesh));
    let mut maps = Vec::new();
    for (index, light) in scene.lights.iter().enumerate() {
        if !light.shadow.is_on() || maps.len() == MAX_SHADOWED_LIGHTS {
            continue;
        }
        let size = light.shadow.resolution.max(1);
        let faces = cameras(light, centre, radius, size)
            .into_iter()
            .map(|cam| Face {
                view_proj: (cam.proj * cam.view).as_mat4(),
                origin: cam.origin.as_vec3(),
                axis: cam.axis.as_vec3(),
                orthographic: cam.orthographic,
                near: cam.near as f32,
                far: cam.far as f32,
                texel: cam.texel as f32,
                depth: Vec::new(),
                linear: Vec::new(),
                blocks: Blocks::default(),
                drawn: Vec::new(),
                camera: (cam.view, cam.proj, cam.origin),
            })
            .collect();
        maps.push(LightMap { light: index, mode: light.shadow.mode, bias: light.shadow.bias, size, faces });
    }
    maps
}

/// The shadow maps of `scene`, each the depth pass of `pass` (a renderer
/// of its own, whose buffers the next frame reuses) from the light.
/// (`former`: the maps they replace, whose buffers are filled anew.)
pub(crate) fn render_maps(scene: &Scene, pass: &mut super::Renderer, former: Option<ShadowMaps>) -> ShadowMaps {
    let isa = Isa::detect();
    let mut former: Vec<Face> = former.into_iter().flat_map(|m| m.maps).flat_map(|m| m.faces).collect();
    // alpha-masked casters cast the shadow of what they keep
    let masks = super::alpha_masks(scene, &super::RenderOptions::default());
    let alpha_test = masks.as_deref().map(|masks| super::fragment::AlphaTest { masks });
    let mut maps = plan_with(scene, &mut pass.bounds);
    for map in &mut maps {
        let size = map.size;
        for face in &mut map.faces {
            let (view, proj, eye) = face.camera;
            let viewpoint =
                super::Viewpoint { view, proj, eye, width: size, height: size, samples: 1, depth_only: true };
            pass.geometry_from(scene, &super::RenderOptions::default(), &viewpoint, false);
            pass.bins.reset(size, size);
            pass.bins.insert_all(&pass.triangles);
            let old = former.pop();
            let (buffers, blocks) = match old {
                Some(f) => ((f.linear, f.drawn), f.blocks),
                None => Default::default(),
            };
            (face.linear, face.drawn, face.blocks) = depth_buffer(face, pass, isa, size, alpha_test, buffers, blocks);
        }
    }
    ShadowMaps { maps, key: Key::of(scene) }
}

/// The depth pass of the pass's set-up triangles: the rasterizer's depth
/// test, tile by tile, a row of tiles per task (into the memory of a
/// former map's buffers, [`Face::drawn`] and [`Blocks`]), as
/// [`Face::linear`], each tile's made while its window depths are in
/// cache; which tiles it drew; and the map's blocks, each band's made
/// while its rows are in cache, those that need the rows of the bands
/// each side after every band is drawn. Only the blocks that see a tile
/// drawn now or by the former map are made: the others hold what a clear
/// leaves.
fn depth_buffer(
    face: &Face,
    pass: &super::Renderer,
    isa: Isa,
    size: u32,
    alpha_test: Option<super::fragment::AlphaTest>,
    (mut linear, mut drawn): (Vec<f32>, Vec<bool>),
    blocks: Blocks,
) -> (Vec<f32>, Vec<bool>, Blocks) {
    let (size, stride) = (size as usize, size as usize + 2);
    let tiles = size.div_ceil(TILE);
    // A tile left empty is cleared only where the former map drew into it
    // (the rest already hold the clear values): clearing the whole of a
    // 2048² map's buffer would be 16 MiB written, most often to no end.
    // (blocks made anew where the depths' range changed, those of an empty
    // map: the rows drawn now or before are filled below, as ever)
    let mut blocks = Blocks::buffers(size, (face.near, face.far), blocks);
    let known = linear.len() == stride * stride && drawn.len() == tiles * tiles;
    if !known {
        linear.clear();
        linear.resize(stride * stride, f32::INFINITY);
        drawn = vec![false; tiles * tiles];
    }
    // the border's first and last rows (its columns with each band)
    linear[..stride].fill(f32::INFINITY);
    linear[(size + 1) * stride..].fill(f32::INFINITY);
    let (triangles, bins) = (&pass.triangles, &pass.bins);
    // (the linear depths' rows from the second: the first is the border)
    let step = blocks.step;
    // which tiles were drawn into, now or by the former map: the blocks
    // that see none of them keep what they held (an empty window's range)
    let mut touched = vec![false; tiles * tiles];
    let bands = linear[stride..].par_chunks_mut(stride * TILE).take(tiles).zip(drawn.par_chunks_mut(tiles));
    let bands = bands.zip(touched.par_chunks_mut(tiles)).zip(blocks.bands());
    bands.enumerate().for_each_init(
        || {
            let mut fragments = TileFragments::new();
            fragments.depth_only = true;
            (fragments, super::bins::TileScratch::default(), BlockRows::scratch(size))
        },
        |(fragments, scratch, block_scratch), (ty, (((linear, drawn), touched), mut band))| {
            let rows = TILE.min(size - ty * TILE);
            for y in 0..rows {
                linear[y * stride] = f32::INFINITY;
                linear[y * stride + size + 1] = f32::INFINITY;
            }
            for (tx, (drawn, touched)) in drawn.iter_mut().zip(touched.iter_mut()).enumerate() {
                let (ox, oy) = (tx * TILE, ty * TILE);
                let w = TILE.min(size - ox);
                let ids = bins.tile(tx, ty, scratch);
                let was_drawn = std::mem::replace(drawn, !ids.is_empty());
                *touched = was_drawn || *drawn;
                if ids.is_empty() {
                    if was_drawn {
                        for y in 0..rows {
                            linear[y * stride + 1 + ox..][..w].fill(f32::INFINITY);
                        }
                    }
                    continue;
                }
                fragments.clear();
                raster::rasterize_tested(isa, triangles, ids, (ox as i32, oy as i32), alpha_test, fragments);
                for y in 0..rows {
                    let z = &fragments.depth[y * TILE..][..w];
                    face.linear_row(z, &mut linear[y * stride + 1 + ox..][..w]);
                }
            }
            // the block rows within the band (its padded rows from 1 + ty·TILE)
            let touched = &*touched;
            if touched.iter().any(|&t| t) {
                let own = BlockRows::rows(linear, 1 + ty * TILE, size, step);
                let seen = |bx| touched[blocks::tiles_seen(bx, size)].iter().any(|&t| t);
                band.fill(&own, block_scratch, |_| true, |_, bx| seen(bx));
            }
        },
    );
    // then those that see the bands each side
    let all = BlockRows::new(&linear, size, step);
    blocks.bands().enumerate().for_each_init(
        || BlockRows::scratch(size),
        |rows, (ty, mut band)| {
            // (the band's own rows, as its task held them: what they hold was made there)
            let start = 1 + ty * TILE;
            let own = BlockRows::rows(&linear[start * stride..(start + TILE).min(stride) * stride], start, size, step);
            band.fill(
                &all,
                rows,
                |by| !own.holds(by),
                |by, bx| {
                    let columns = blocks::tiles_seen(bx, size);
                    blocks::tiles_seen(by, size).any(|ty| touched[ty * tiles..][columns.clone()].iter().any(|&t| t))
                },
            );
        },
    );
    (linear, drawn, blocks)
}
